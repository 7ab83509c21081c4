"""Per-frame evaluation from Python: `curvenet.Stage.evaluate` against usd-core's UsdSkel.SkinningQuery.

    tools/pyenv.sh bench/python_evaluate.py [--points 50000] [--frames 100] [--influences 4] [--joints 32]

Builds the skinned tube of bench/skinning.py, then times, on one thread of this machine:
  * usd-core: per frame, `SkelQuery.ComputeSkinningTransforms` and
    `SkinningQuery.ComputeSkinnedPoints` on the rest points (what a Python pipeline tool that
    wants one frame's points does with Pixar's API);
  * curvenet from Python: `stage.evaluate(t)` per frame (a dict of float32 numpy arrays);
  * curvenet in Rust: the in-process evaluator of crates/curvenet-eval/examples/bench_evaluate.rs
    over the same frames, so the difference is what the Python module adds.
Prints milliseconds per frame (best of --repeat runs) and the two ratios the Python package is held
to: usd-core / curvenet-from-Python (goal ≥ 5) and the module's overhead over Rust (goal < 10 %).
Needs the package built in release mode and the Rust example:
    tools/pyenv.sh -c '' && .venv/bin/maturin build --release -m python/Cargo.toml \\
        --ignore-rust-version --out target/wheels && .venv/bin/pip install --force-reinstall \\
        --no-deps target/wheels/curvenet-*.whl
    cargo build --ignore-rust-version --release -p curvenet-eval --examples
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from skinning import REPO, build_stage  # noqa: E402  (also sets PXR_PLUGINPATH_NAME)

from pxr import Usd, UsdSkel, Vt  # noqa: E402

import curvenet  # noqa: E402


def bench_usdcore(src, frames):
    stage = Usd.Stage.Open(str(src))
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Bench"))
    cache.Populate(root, Usd.TraverseInstanceProxies())
    (binding,) = cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies())
    skel_query = cache.GetSkelQuery(binding.GetSkeleton())
    (query,) = binding.GetSkinningTargets()
    rest = query.GetPrim().GetAttribute("points").Get()
    t0 = time.perf_counter()
    for t in frames:
        xforms = skel_query.ComputeSkinningTransforms(t)
        points = Vt.Vec3fArray(rest)
        assert query.ComputeSkinnedPoints(xforms, points, t)
    return (time.perf_counter() - t0) / len(frames)


def bench_python(src, frames):
    stage = curvenet.open(str(src))
    t0 = time.perf_counter()
    for t in frames:
        out = stage.evaluate(t)
        assert out["/Bench/Tube"].shape[1] == 3
    return (time.perf_counter() - t0) / len(frames)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=50000)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--influences", type=int, default=4)
    ap.add_argument("--joints", type=int, default=32)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each side; the best is reported")
    ap.add_argument("--bench-evaluate", default=str(REPO / "target" / "release" / "examples" / "bench_evaluate"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "bench.usdc"
        n = build_stage(src, args.points, args.frames, args.influences, args.joints)
        frames = [float(f) for f in range(1, args.frames + 1)]
        pix = min(bench_usdcore(src, frames) for _ in range(args.repeat))
        py = min(bench_python(src, frames) for _ in range(args.repeat))
        rust = None
        if Path(args.bench_evaluate).exists():
            out = subprocess.run([args.bench_evaluate, str(src), str(max(args.repeat, 3))],
                                 capture_output=True, text=True, check=True)
            rust = json.loads(out.stdout)["evaluateSeconds"] / args.frames
    print(f"stage: {n} points x {args.frames} frames, {args.influences} influences, {args.joints} joints")
    print(f"{'':34}{'ms/frame':>10}")
    print(f"{'usd-core SkinningQuery':34}{1e3 * pix:10.2f}")
    print(f"{'curvenet Stage.evaluate (Python)':34}{1e3 * py:10.2f}")
    if rust is not None:
        print(f"{'curvenet Evaluator (Rust)':34}{1e3 * rust:10.2f}")
    print(f"usd-core / curvenet from Python: {pix / py:.1f}x (goal >= 5x)")
    if rust is not None:
        print(f"Python module overhead over Rust: {100 * (py - rust) / rust:+.1f} % (goal < 10 %)")
    else:
        print(f"no {args.bench_evaluate}: cargo build --ignore-rust-version --release -p curvenet-eval --examples")


if __name__ == "__main__":
    main()
