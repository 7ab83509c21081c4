"""Skinning benchmark: `curvenet bake` against usd-core's UsdSkel.BakeSkinning on the same stage.

    tools/pyenv.sh bench/skinning.py [--points 50000] [--frames 100] [--influences 4] [--joints 32]
                                     [--cases lbs,dq,blend] [--targets 20] [--profile] [--motion]

Generates a skinned tube (SkelRoot, Skeleton, SkelAnimation, Mesh with `--influences` weights per
point) as .usdc in a temporary directory, one per case:
  * lbs: linear blend skinning (UsdSkel's default);
  * dq: the same tube with `primvars:skel:skinningMethod = "dualQuaternion"`;
  * blend: linear blend skinning after `--targets` sparse blend shapes (each moves a band of a
    tenth of the points), all animated every frame;
then times, side by side on this machine:
  * usd-core: UsdSkel.BakeSkinning over the stage (skinning), then exporting the baked layer;
  * curvenet: `curvenet bake stage.usdc -o out.usdc` (release build), whose --json report splits
    open / evaluate (skinning) / write, and the in-process evaluator and kernel timings of
    crates/curvenet-eval/examples/bench_evaluate.rs (memory reused across frames, as in a
    long-running process; the bake's own evaluate also pays for first-touching every frame's
    output, which this 2-core VM charges heavily in page faults).
Prints point-skins per second (points x frames / skinning seconds) for each and the ratios.
With --profile it also bakes the same tube with a profile curvenet layered on the skinning (five
rings and a line along the top, knots skinned with the tube's weights, `restPose = preceding`)
and prints what the deformer adds per frame.
With --motion it bakes the lbs tube for motion blur, the renderers' way against the sampling way:
plain (one sample a frame), --velocities, --accelerations (velocities too), and --step 0.25
(four samples a frame), and prints each bake's time and file size.
Needs release builds:
    cargo build --ignore-rust-version --release -p curvenet-cli -p curvenet-eval --examples
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
os.environ.setdefault("PXR_PLUGINPATH_NAME", str(REPO / "usd_plugin" / "curvenet" / "resources"))

from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt  # noqa: E402


def joint_weights(x, step, joints, influences):
    nearest = sorted(range(joints), key=lambda j: abs(j * step - x))[:influences]
    w = [1.0 / (1.0 + abs(j * step - x)) for j in nearest]
    total = sum(w)
    return nearest, [v / total for v in w]


def add_profile_curvenet(stage, mesh, skel, step, joints, influences, length):
    """Rings at five stations along the tube and a line joining their top knots, drawn between the
    tube's edge loops; every control point skinned with the weights of its knot."""
    phase = 2 * math.pi * 0.37 / 64
    k = 4 / 3 * math.tan(math.pi / 8)
    at = lambda x, a: (x, math.cos(a), math.sin(a))
    pool, splines, knot_of = [], [], []
    tops = []
    for x in [length * f for f in (0.103, 0.307, 0.511, 0.713, 0.917)]:
        first = len(pool)
        for q in range(4):
            pool.append(at(x, phase + q * math.pi / 2))
            knot_of.append(len(pool) - 1)
        for q in range(4):
            a0, a1 = phase + q * math.pi / 2, phase + (q + 1) * math.pi / 2
            p0, p1 = at(x, a0), at(x, a1)
            h0 = (x, p0[1] - math.sin(a0) * k, p0[2] + math.cos(a0) * k)
            h1 = (x, p1[1] + math.sin(a1) * k, p1[2] - math.cos(a1) * k)
            i = len(pool)
            pool += [h0, h1]
            knot_of += [first + q, first + (q + 1) % 4]
            splines += [first + q, i, i + 1, first + (q + 1) % 4]
        tops.append(first)
    for a, b in zip(tops, tops[1:]):
        pa, pb = pool[a], pool[b]
        i = len(pool)
        pool += [tuple(u + (v - u) / 3 for u, v in zip(pa, pb)), tuple(u + 2 * (v - u) / 3 for u, v in zip(pa, pb))]
        knot_of += [a, b]
        splines += [a, i, i + 1, b]
    net = stage.DefinePrim("/Bench/Net", "Curvenet")
    UsdGeom.Points(net).CreatePointsAttr([Gf.Vec3f(*p) for p in pool])
    net.CreateAttribute("curvenet:splineIndices", Sdf.ValueTypeNames.IntArray).Set(splines)
    net.CreateRelationship("curvenet:surface").SetTargets([mesh.GetPath()])
    net.CreateAttribute("curvenet:restPose", Sdf.ValueTypeNames.Token, variability=Sdf.VariabilityUniform).Set(
        "preceding")
    nb = UsdSkel.BindingAPI.Apply(net)
    nb.CreateSkeletonRel().SetTargets([skel.GetPath()])
    ji, jw = [], []
    for i in range(len(pool)):
        idx, w = joint_weights(pool[knot_of[i]][0], step, joints, influences)
        ji += idx
        jw += w
    nb.CreateJointIndicesPrimvar(False, influences).Set(ji)
    nb.CreateJointWeightsPrimvar(False, influences).Set(jw)


def add_blend_shapes(stage, mesh, anim, pts, targets, frames):
    """`targets` sparse shapes, shape k pushing a band of a tenth of the points outwards; the
    animation drives them all, each with its own phase."""
    n = len(pts)
    band = max(1, n // 10)
    names = [f"shape{k}" for k in range(targets)]
    paths = [mesh.GetPath().AppendChild(f"Shape{k}") for k in range(targets)]
    for k, path in enumerate(paths):
        start = (k * (n - band)) // max(targets - 1, 1)
        chosen = range(start, start + band)
        shape = UsdSkel.BlendShape.Define(stage, path)
        shape.CreatePointIndicesAttr(list(chosen))
        shape.CreateOffsetsAttr([Gf.Vec3f(0, pts[i][1], pts[i][2]) * 0.05 for i in chosen])
    binding = UsdSkel.BindingAPI(mesh)
    binding.CreateBlendShapesAttr(names)
    binding.CreateBlendShapeTargetsRel().SetTargets(paths)
    anim.CreateBlendShapesAttr(names)
    weights = anim.CreateBlendShapeWeightsAttr()
    for f in range(1, frames + 1):
        weights.Set(Vt.FloatArray([0.5 + 0.5 * math.sin(0.2 * f + k) for k in range(targets)]), f)


def build_stage(path, points, frames, influences, joints, profile=False, method=None, targets=0):
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(frames)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    root = UsdSkel.Root.Define(stage, "/Bench")
    stage.SetDefaultPrim(root.GetPrim())
    length = 10.0
    names = ["j0"]
    for j in range(1, joints):
        names.append(names[-1] + f"/j{j}")
    step = length / joints
    skel = UsdSkel.Skeleton.Define(stage, "/Bench/Skel")
    skel.CreateJointsAttr(names)
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d().SetTranslate(Gf.Vec3d(j * step, 0, 0)) for j in range(joints)]))
    rest = [Gf.Matrix4d(1)] + [Gf.Matrix4d().SetTranslate(Gf.Vec3d(step, 0, 0))] * (joints - 1)
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    anim = UsdSkel.Animation.Define(stage, "/Bench/Anim")
    anim.CreateJointsAttr(names)
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * joints))
    tr = [Gf.Vec3f(0, 0, 0)] + [Gf.Vec3f(step, 0, 0)] * (joints - 1)
    anim.CreateTranslationsAttr(Vt.Vec3fArray(tr))
    rot = anim.CreateRotationsAttr()
    for f in range(1, frames + 1):
        qs = [Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), 30 * math.sin(0.1 * f + j) / joints * 4).GetQuat()) for j in range(joints)]
        rot.Set(Vt.QuatfArray(qs), f)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])

    sides = 64
    rings = max(2, points // sides)
    pts, counts, idx, ji, jw = [], [], [], [], []
    for r in range(rings):
        x = length * r / (rings - 1)
        for s in range(sides):
            a = 2 * math.pi * s / sides
            pts.append(Gf.Vec3f(x, math.cos(a), math.sin(a)))
            nearest, w = joint_weights(x, step, joints, influences)
            ji += nearest
            jw += w
    for r in range(rings - 1):
        for s in range(sides):
            a, b = r * sides + s, r * sides + (s + 1) % sides
            counts.append(4)
            idx += [a, b, b + sides, a + sides]
    mesh = UsdGeom.Mesh.Define(stage, "/Bench/Tube")
    mesh.CreatePointsAttr(pts)
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(idx)
    mesh.CreateSubdivisionSchemeAttr("none")
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(False, influences).Set(ji)
    binding.CreateJointWeightsPrimvar(False, influences).Set(jw)
    if method:
        binding.CreateSkinningMethodAttr(method)
    if targets:
        add_blend_shapes(stage, mesh.GetPrim(), anim, pts, targets, frames)
    if profile:
        add_profile_curvenet(stage, mesh, skel, step, joints, influences, length)
    stage.GetRootLayer().Save()
    return len(pts)


def bench_usdcore(src, out):
    stage = Usd.Stage.Open(str(src))
    stage.SetEditTarget(stage.GetSessionLayer())
    t0 = time.perf_counter()
    assert UsdSkel.BakeSkinning(stage.Traverse())
    t1 = time.perf_counter()
    stage.GetSessionLayer().Export(str(out))
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1


def bench_curvenet(binary, src, out, *flags):
    t0 = time.perf_counter()
    proc = subprocess.run([str(binary), "bake", str(src), "-o", str(out), "--json", *flags], capture_output=True,
                          text=True, check=True)
    wall = time.perf_counter() - t0
    return wall, json.loads(proc.stdout)


CASES = {
    "lbs": ("linear blend skinning", {}),
    "dq": ("dual-quaternion skinning", {"method": "dualQuaternion"}),
    "blend": ("sparse blend shapes, then linear blend skinning", {"targets": None}),
}


def run_case(case, args, tmp):
    """Bakes one case's stage both ways; prints the comparison."""
    title, opts = CASES[case]
    opts = {k: (args.targets if k == "targets" else v) for k, v in opts.items()}
    src = tmp / f"{case}.usdc"
    n = build_stage(src, args.points, args.frames, args.influences, args.joints, **opts)
    work = n * args.frames
    pix = min((bench_usdcore(src, tmp / f"{case}_pixar.usdc") for _ in range(args.repeat)), key=sum)
    wall, report = min((bench_curvenet(args.binary, src, tmp / f"{case}_ours.usdc") for _ in range(args.repeat)),
                       key=lambda r: r[0])
    inproc = None
    if Path(args.bench_evaluate).exists():
        out = subprocess.run([args.bench_evaluate, str(src), str(max(args.repeat, 3))], capture_output=True, text=True,
                             check=True)
        inproc = json.loads(out.stdout)
    s = report["seconds"]
    shapes = f", {args.targets} sparse blend shapes" if opts.get("targets") else ""
    print(f"[{case}] {title}: {n} points x {args.frames} frames, {args.influences} influences, "
          f"{args.joints} joints{shapes} ({os.cpu_count()} cores)")
    print(f"{'':28}{'seconds':>10}{'M point-skins/s':>18}")
    print(f"{'usd-core BakeSkinning':28}{pix[0]:10.3f}{work / pix[0] / 1e6:18.1f}")
    print(f"{'usd-core export':28}{pix[1]:10.3f}")
    print(f"{'usd-core bake + export':28}{sum(pix):10.3f}")
    print(f"{'curvenet evaluate (skin)':28}{s['evaluate']:10.3f}{work / s['evaluate'] / 1e6:18.1f}")
    print(f"{'curvenet open + bind':28}{s['open']:10.3f}")
    print(f"{'curvenet write usdc':28}{s['write']:10.3f}")
    print(f"{'curvenet bake (process wall)':28}{wall:10.3f}")
    if inproc:
        print(f"{'curvenet evaluate, in-process':28}{inproc['evaluateSeconds']:10.3f}{work / inproc['evaluateSeconds'] / 1e6:18.1f}")
        print(f"{'curvenet skinning kernel':28}{inproc['kernelSeconds']:10.3f}{work / inproc['kernelSeconds'] / 1e6:18.1f}")
        print(f"in-process evaluate ratio (curvenet / usd-core BakeSkinning): {pix[0] / inproc['evaluateSeconds']:.1f}x")
    print(f"skinning throughput ratio (curvenet / usd-core): {pix[0] / s['evaluate']:.1f}x")
    print(f"whole bake ratio (usd-core bake+export / curvenet process): {sum(pix) / wall:.2f}x")
    return pix, wall, report


def run_profile(args, tmp, pix, skin_report):
    """The lbs tube again with a profile curvenet on the skinning; prints what it adds."""
    psrc = tmp / "bench_profile.usdc"
    build_stage(psrc, args.points, args.frames, args.influences, args.joints, profile=True)
    pwall, preport = min((bench_curvenet(args.binary, psrc, tmp / "ours_profile.usdc") for _ in range(args.repeat)),
                         key=lambda r: r[0])
    ps, s = preport["seconds"], skin_report["seconds"]
    extra = (ps["evaluate"] - s["evaluate"]) / args.frames
    print(f"with a profile curvenet on the skinning (preceding rest pose):")
    print(f"{'  open + bind':28}{ps['open']:10.3f}")
    print(f"{'  evaluate (skin + profile)':28}{ps['evaluate']:10.3f}   {1e3 * extra:.2f} ms per frame over skinning alone")
    print(f"{'  bake (process wall)':28}{pwall:10.3f}   {pwall / sum(pix):.2f}x the time of usd-core's "
          "skinning-only bake + export")


MOTION = {  # name: bake flags
    "one sample a frame": [],
    "--velocities": ["--velocities"],
    "--accelerations": ["--accelerations"],
    "--step 0.25": ["--step", "0.25"],
}


def run_motion(args, tmp):
    """The lbs tube baked for motion blur each way; prints time and file size against the plain
    bake's."""
    src = tmp / "lbs.usdc"
    if not src.exists():
        build_stage(src, args.points, args.frames, args.influences, args.joints)
    print(f"motion blur: the lbs tube, {args.frames} frames, .usdc (best of {args.repeat})")
    print(f"{'':22}{'evaluate':>10}{'write':>8}{'bake':>8}{'x time':>8}{'MB':>8}{'x size':>8}")
    base = None
    for name, flags in MOTION.items():
        out = tmp / "motion.usdc"
        wall, report = min((bench_curvenet(args.binary, src, out, *flags) for _ in range(args.repeat)),
                           key=lambda r: r[0])
        size = out.stat().st_size
        base = base or (wall, size)
        s = report["seconds"]
        print(f"{name:22}{s['evaluate']:10.3f}{s['write']:8.3f}{wall:8.3f}{wall / base[0]:8.2f}"
              f"{size / 1e6:8.1f}{size / base[1]:8.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=50000)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--influences", type=int, default=4)
    ap.add_argument("--joints", type=int, default=32)
    ap.add_argument("--cases", default="lbs,dq,blend", help=f"comma-separated, of {', '.join(CASES)}")
    ap.add_argument("--targets", type=int, default=20, help="blend shapes in the blend case")
    ap.add_argument("--binary", default=str(REPO / "target" / "release" / "curvenet"))
    ap.add_argument("--bench-evaluate", default=str(REPO / "target" / "release" / "examples" / "bench_evaluate"))
    ap.add_argument("--repeat", type=int, default=3, help="runs of each side; the best is reported")
    ap.add_argument("--profile", action="store_true", help="also bake the lbs tube with a profile curvenet")
    ap.add_argument("--motion", action="store_true", help="also bake the lbs tube with velocities and sub-frames")
    args = ap.parse_args()
    if not Path(args.binary).exists():
        sys.exit(f"no release binary at {args.binary}: cargo build --ignore-rust-version --release -p curvenet-cli")
    cases = [c for c in args.cases.split(",") if c]
    if unknown := [c for c in cases if c not in CASES]:
        sys.exit(f"unknown case(s) {', '.join(unknown)}; choose from {', '.join(CASES)}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for i, case in enumerate(cases):
            if i:
                print()
            pix, _, report = run_case(case, args, tmp)
            if case == "lbs" and args.profile:
                run_profile(args, tmp, pix, report)
        if args.motion:
            print()
            run_motion(args, tmp)


if __name__ == "__main__":
    main()
