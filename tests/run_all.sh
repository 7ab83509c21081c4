#!/usr/bin/env bash
# The project's whole test suite: Rust unit and integration tests, then the conformance tests
# against Pixar's usd-core (in a venv this script creates at .venv from tests/requirements.txt).
# Run from anywhere:  tests/run_all.sh
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"

# The default build needs no system package; check that it still builds and that the
# subdivision crate's fallbacks hold without OpenSubdiv.
echo "== cargo test (curvenet-subdiv, default features: no OpenSubdiv)"
cargo test --ignore-rust-version -p curvenet-subdiv

# Everything else with Pixar's OpenSubdiv (needs Debian cmake and libclang-dev; .ci/run
# installs them).
echo "== cargo test (workspace, with OpenSubdiv)"
cargo test --ignore-rust-version --workspace --features curvenet-subdiv/opensubdiv

echo "== build the curvenet binary (with OpenSubdiv) for the conformance tests"
cargo build --ignore-rust-version -p curvenet-cli --features opensubdiv
export CURVENET_BIN="${CARGO_TARGET_DIR:-$repo/target}/debug/curvenet"

echo "== conformance tests against usd-core"
tools/pyenv.sh -m pytest tests/conformance -q -p no:cacheprovider
