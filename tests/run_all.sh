#!/usr/bin/env bash
# The project's whole test suite: Rust unit and integration tests, then the conformance tests
# against Pixar's usd-core (in a venv this script creates at .venv from tests/requirements.txt).
# Run from anywhere:  tests/run_all.sh
#
# It installs what the tests need first: Python's venv module, chromium (the editor's browser
# tests), SLURM and munge (the farm-bake test) and the Debian packages OpenSubdiv builds with
# (cmake, libclang-dev), through apt-get
# when they are missing — as root, or through sudo; otherwise it stops and names the packages.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

missing=()
command -v python3 >/dev/null || { echo "python3 is required" >&2; exit 1; }
python3 -c 'import venv, ensurepip' 2>/dev/null || missing+=(python3-venv)
command -v cmake >/dev/null || missing+=(cmake)
dpkg -s libclang-dev >/dev/null 2>&1 || missing+=(libclang-dev)
# The editor's browser tests drive Debian's chromium through Playwright.
command -v chromium >/dev/null || missing+=(chromium)
# The farm-bake test runs examples/farm/bake.sbatch under a single-node SLURM cluster of its own
# (tools/slurm_cluster.sh, as root).
command -v slurmctld >/dev/null || missing+=(slurm-wlm)
command -v munged >/dev/null || missing+=(munge)
if ((${#missing[@]})); then
    if [[ $(id -u) -eq 0 ]]; then
        as_root=()
    elif command -v sudo >/dev/null; then
        as_root=(sudo)
    else
        echo "tests/run_all.sh: needs the Debian packages ${missing[*]}; install them as root (apt-get install ${missing[*]}) and run again" >&2
        exit 1
    fi
    echo "== installing ${missing[*]}"
    "${as_root[@]}" apt-get update
    "${as_root[@]}" apt-get install -y "${missing[@]}"
fi

# The default build needs no system package; check that it still builds and that the
# subdivision crate's fallbacks hold without OpenSubdiv.
echo "== cargo test (curvenet-subdiv, default features: no OpenSubdiv)"
cargo test --ignore-rust-version -p curvenet-subdiv

# Everything else with Pixar's OpenSubdiv (needs Debian cmake and libclang-dev, installed above).
echo "== cargo test (workspace, with OpenSubdiv)"
cargo test --ignore-rust-version --workspace --features curvenet-subdiv/opensubdiv

echo "== build the curvenet binary (with OpenSubdiv) for the conformance tests"
cargo build --ignore-rust-version -p curvenet-cli --features opensubdiv
export CURVENET_BIN="${CARGO_TARGET_DIR:-$repo/target}/debug/curvenet"

# The fuzz targets (fuzz/, a cargo workspace of its own) are only type-checked here, on the stable
# toolchain and without libFuzzer's instrumentation, so that an API change cannot break them
# unseen; fuzz/README.md says how to build and run them. The main Cargo.lock pins the same
# versions (fuzz/Cargo.lock is not committed) and the main target directory is shared, so what
# the builds above left there is reused where cargo can: about 5 minutes on 2 cores from a clean
# target directory (fuzz/README.md says what it cannot reuse).
echo "== cargo check (fuzz targets)"
cp Cargo.lock fuzz/Cargo.lock
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}" \
    cargo check --ignore-rust-version --manifest-path fuzz/Cargo.toml --bins

# The Python package, built as users' `pip install ./python` builds it (maturin, abi3) but in the
# dev profile and with OpenSubdiv, so it reuses the artifacts above; installed into the venv for
# tests/conformance/test_python.py, which also installs the wheel into a fresh venv offline (so
# numpy's wheel goes beside it).
echo "== build and install the Python package (python/)"
venv="${CURVENET_VENV:-$repo/.venv}"
tools/pyenv.sh -c '' # creates or updates the venv (maturin, numpy) from tests/requirements.txt
export CURVENET_WHEELS="${CARGO_TARGET_DIR:-$repo/target}/wheels"
rm -f "$CURVENET_WHEELS"/curvenet-*.whl
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}" "$venv/bin/maturin" build --quiet \
    -m python/Cargo.toml --profile dev --features opensubdiv --ignore-rust-version --out "$CURVENET_WHEELS"
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps "$CURVENET_WHEELS"/curvenet-*.whl
"$venv/bin/pip" download --quiet --disable-pip-version-check --no-deps -d "$CURVENET_WHEELS" \
    "$(grep '^numpy==' tests/requirements.txt)"

echo "== conformance tests against usd-core (a skipped test fails the run: tests/conformance/conftest.py)"
tools/pyenv.sh -m pytest tests/conformance -q -rs -p no:cacheprovider
