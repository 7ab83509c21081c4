"""Writes the arm example's layers (model, rig, anim, shot) with Pixar's usd-core.

The arm is a capped-free cylinder along +x, 3 units long, skinned to a three-joint chain
(shoulder, elbow, wrist). Its curvenet is a ring of four Bézier splines around the elbow plus two
splines along the top of the arm that meet the ring at its top knot: a 4-valent intersection.
Every knot is bound to the joints near it with the weights the mesh has there, and each tangent
handle carries its knot's binding, so that handles follow their knot: posed by the rig alone, the
curvenet moves as the skinned surface does at its knots. The curvenet runs between the mesh's edge loops (half a ring and
half a side off them), as a rigger drawing freehand would leave it. Its profile deformer layers on
skinning (`curvenet:restPose = "preceding"`).

shot.usda bakes the profile deformer on top of skinning; shot_skin.usda is the same shot with the
curvenet's envelope at 0, i.e. skinning alone (the baseline the UsdSkel parity tests use).

shot_wire.usda is the same shot deformed by the wire deformer: anim_wire.usda holds the animator's
adjustment that lifts the ring's top knot, and the shot layer switches the curvenet to `wire`.

Run from the repository root with a venv that has usd-core:
    python examples/arm/make_arm.py
The generated .usda files are checked in; rerun this only to change the example.
"""

import math
import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ.setdefault("PXR_PLUGINPATH_NAME", str(HERE.parents[1] / "usd_plugin" / "curvenet" / "resources"))

from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt  # noqa: E402

LENGTH, RADIUS = 3.0, 0.25
RINGS, SIDES = 36, 24
JOINTS = ["shoulder", "shoulder/elbow", "shoulder/elbow/wrist"]
JOINT_X = [0.0, 1.5, 3.0]
FRAMES = (1, 48)
RING_X = 1.5 + LENGTH / RINGS / 2  # midway between two edge loops
RING_ANGLE = math.pi / SIDES  # midway between two sides


def smoothstep(a, b, x):
    t = min(max((x - a) / (b - a), 0.0), 1.0)
    return t * t * (3 - 2 * t)


def joint_weights(x):
    """Shoulder → elbow blend across the elbow, elbow → wrist near the hand; two influences each."""
    e = smoothstep(1.2, 1.8, x)
    w = smoothstep(2.6, 3.0, x)
    return [(0, 1 - e), (1, e * (1 - w)), (2, e * w)]


def influences(x):
    ranked = sorted(joint_weights(x), key=lambda jw: -jw[1])[:2]
    total = sum(w for _, w in ranked)
    return [(j, w / total) for j, w in ranked]


def cylinder():
    points, counts, indices = [], [], []
    for r in range(RINGS + 1):
        x = LENGTH * r / RINGS
        for s in range(SIDES):
            a = 2 * math.pi * s / SIDES
            points.append(Gf.Vec3f(x, RADIUS * math.cos(a), RADIUS * math.sin(a)))
    for r in range(RINGS):
        for s in range(SIDES):
            a, b = r * SIDES + s, r * SIDES + (s + 1) % SIDES
            counts.append(4)
            indices += [a, a + SIDES, b + SIDES, b]
    return points, counts, indices


def write_model(path):
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 0.1)
    root = UsdSkel.Root.Define(stage, "/Arm")
    stage.SetDefaultPrim(root.GetPrim())
    skel = UsdSkel.Skeleton.Define(stage, "/Arm/Skel")
    skel.CreateJointsAttr(JOINTS)
    world = [Gf.Matrix4d().SetTranslate(Gf.Vec3d(x, 0, 0)) for x in JOINT_X]
    local = [world[0]] + [Gf.Matrix4d().SetTranslate(Gf.Vec3d(JOINT_X[i] - JOINT_X[i - 1], 0, 0)) for i in (1, 2)]
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray(world))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(local))
    mesh = UsdGeom.Mesh.Define(stage, "/Arm/Mesh")
    points, counts, indices = cylinder()
    mesh.CreatePointsAttr(points)
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(indices)
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
    stage.GetRootLayer().Save()
    return points


def ring_splines(x, first_index, top_knot=None):
    """Four quarter-circle Bézier splines around the arm at x; returns (points, splines). The pool
    holds the four knots, then eight handles; with `top_knot`, the knot at RING_ANGLE is that
    existing pool index instead and the new points are three knots and eight handles."""
    k = 4 / 3 * math.tan(math.pi / 8)  # handle length of a quarter circle, as a fraction of r
    pts, splines = [], []
    knots = [(x, RADIUS * math.cos(RING_ANGLE + q * math.pi / 2), RADIUS * math.sin(RING_ANGLE + q * math.pi / 2))
             for q in range(4)]
    for q in range(4):
        a0 = RING_ANGLE + q * math.pi / 2
        a1 = a0 + math.pi / 2
        t0 = (0, -math.sin(a0) * RADIUS * k, math.cos(a0) * RADIUS * k)
        t1 = (0, math.sin(a1) * RADIUS * k, -math.cos(a1) * RADIUS * k)
        p0, p1 = knots[q], knots[(q + 1) % 4]
        pts += [tuple(a + b for a, b in zip(p0, t0)), tuple(a + b for a, b in zip(p1, t1))]
    if top_knot is None:
        index = [first_index + q for q in range(4)]
        pool = knots + pts
        handles = first_index + 4
    else:
        index = [top_knot] + [first_index + q for q in range(3)]
        pool = knots[1:] + pts
        handles = first_index + 3
    for q in range(4):
        splines += [index[q], handles + 2 * q, handles + 1 + 2 * q, index[(q + 1) % 4]]
    return pool, splines


def write_rig(path, mesh_points):
    stage = Usd.Stage.CreateNew(str(path))
    stage.GetRootLayer().subLayerPaths.append("model.usda")
    stage.SetDefaultPrim(stage.OverridePrim("/Arm"))
    mesh = stage.OverridePrim("/Arm/Mesh")
    binding = UsdSkel.BindingAPI.Apply(mesh)
    binding.CreateSkeletonRel().SetTargets([Sdf.Path("/Arm/Skel")])
    idx, wts = [], []
    for p in mesh_points:
        for j, w in influences(p[0]):
            idx.append(j)
            wts.append(w)
    binding.CreateJointIndicesPrimvar(False, 2).Set(idx)
    binding.CreateJointWeightsPrimvar(False, 2).Set(wts)
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1))

    pool, splines = ring_splines(RING_X, 0)
    # Two splines along the top of the arm, meeting the ring's top knot (index 0).
    top = lambda x: (x, RADIUS * math.cos(RING_ANGLE), RADIUS * math.sin(RING_ANGLE))
    start, end = len(pool), len(pool) + 1
    pool += [top(0.6), top(2.4), top(0.9), top(1.2), top(1.8), top(2.1)]
    splines += [start, start + 2, start + 3, 0, 0, start + 4, start + 5, end]
    # Rings through the two ends of the top splines, where the arm is rigid (all shoulder, all
    # elbow): they hold the arm beyond the curvenet, which would otherwise follow the gradients of
    # its nearest curves, lever-arm and all.
    for anchor in (start, end):
        ring, ring_idx = ring_splines(pool[anchor][0], len(pool), top_knot=anchor)
        pool += ring
        splines += ring_idx
    net_prim = stage.DefinePrim("/Arm/ElbowNet", "Curvenet")
    net = UsdGeom.Points(net_prim)
    net.CreatePointsAttr([Gf.Vec3f(*p) for p in pool])
    net.CreateWidthsAttr([0.04] * len(pool))
    net.CreateExtentAttr(UsdGeom.Points.ComputeExtent([Gf.Vec3f(*p) for p in pool], [0.04] * len(pool)))
    net_prim.CreateAttribute("curvenet:splineIndices", Sdf.ValueTypeNames.IntArray).Set(splines)
    net_prim.CreateRelationship("curvenet:surface").SetTargets([Sdf.Path("/Arm/Mesh")])
    net_prim.CreateAttribute("curvenet:restPose", Sdf.ValueTypeNames.Token, variability=Sdf.VariabilityUniform).Set(
        "preceding")
    nb = UsdSkel.BindingAPI.Apply(net_prim)
    nb.CreateSkeletonRel().SetTargets([Sdf.Path("/Arm/Skel")])
    idx, wts = [], []
    knot_of = {}
    for s in range(0, len(splines), 4):
        a, ta, tb, b = splines[s:s + 4]
        knot_of[ta], knot_of[tb] = a, b
    for i, p in enumerate(pool):
        knot = pool[knot_of.get(i, i)]
        for j, w in influences(knot[0]):
            idx.append(j)
            wts.append(w)
    nb.CreateJointIndicesPrimvar(False, 2).Set(idx)
    nb.CreateJointWeightsPrimvar(False, 2).Set(wts)
    nb.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
    stage.GetRootLayer().Save()


def write_anim(path):
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetDefaultPrim(stage.OverridePrim("/Arm"))
    anim = UsdSkel.Animation.Define(stage, "/Arm/Anim")
    anim.CreateJointsAttr(JOINTS[:2])  # the wrist is not animated: it keeps its rest transform
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * 2))
    tr = anim.CreateTranslationsAttr()
    rot = anim.CreateRotationsAttr()
    tr.Set(Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(1.5, 0, 0)]))
    for f in range(FRAMES[0], FRAMES[1] + 1, 4):
        u = (f - FRAMES[0]) / (FRAMES[1] - FRAMES[0])
        bend = 100 * math.sin(math.pi * u)  # elbow bends up and back
        lift = 20 * u
        q = lambda deg: Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 0, 1), deg).GetQuat())
        rot.Set(Vt.QuatfArray([q(lift), q(bend)]), f)
    skel = stage.OverridePrim("/Arm/Skel")
    UsdSkel.BindingAPI.Apply(skel).CreateAnimationSourceRel().SetTargets([Sdf.Path("/Arm/Anim")])
    stage.GetRootLayer().Save()


def write_shot(path, envelope=None):
    stage = Usd.Stage.CreateNew(str(path))
    layer = stage.GetRootLayer()
    layer.subLayerPaths = ["anim.usda", "rig.usda", "model.usda"]
    stage.SetStartTimeCode(FRAMES[0])
    stage.SetEndTimeCode(FRAMES[1])
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 0.1)
    if envelope is not None:
        stage.OverridePrim("/Arm/ElbowNet").CreateAttribute("curvenet:envelope", Sdf.ValueTypeNames.Float).Set(envelope)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Arm"))
    layer.Save()


def write_wire_shot(anim_path, shot_path):
    """The animator's layer: lift the ring's top knot (knot 0) off the elbow and back."""
    stage = Usd.Stage.CreateNew(str(anim_path))
    stage.SetDefaultPrim(stage.OverridePrim("/Arm"))
    adj = stage.DefinePrim("/Arm/ElbowTopAdjust", "CurvenetAdjustment")
    adj.CreateRelationship("curvenet:adjust:curvenet").SetTargets([Sdf.Path("/Arm/ElbowNet")])
    adj.CreateAttribute("curvenet:adjust:knot", Sdf.ValueTypeNames.Int, variability=Sdf.VariabilityUniform).Set(0)
    op = UsdGeom.Xformable(adj).AddTranslateOp()
    for f, lift in ((FRAMES[0], 0.0), (24, 0.12), (FRAMES[1], 0.0)):
        op.Set(Gf.Vec3d(0, lift, 0), f)
    stage.GetRootLayer().Save()

    stage = Usd.Stage.CreateNew(str(shot_path))
    layer = stage.GetRootLayer()
    layer.subLayerPaths = [anim_path.name, "anim.usda", "rig.usda", "model.usda"]
    stage.SetStartTimeCode(FRAMES[0])
    stage.SetEndTimeCode(FRAMES[1])
    stage.SetTimeCodesPerSecond(24)
    stage.SetFramesPerSecond(24)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 0.1)
    net = stage.OverridePrim("/Arm/ElbowNet")
    net.CreateAttribute("curvenet:deformer", Sdf.ValueTypeNames.Token, variability=Sdf.VariabilityUniform).Set("wire")
    net.CreateAttribute("curvenet:wire:dropoffDistance", Sdf.ValueTypeNames.Float).Set(0.35)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Arm"))
    layer.Save()


if __name__ == "__main__":
    pts = write_model(HERE / "model.usda")
    write_rig(HERE / "rig.usda", pts)
    write_anim(HERE / "anim.usda")
    write_shot(HERE / "shot.usda")
    write_shot(HERE / "shot_skin.usda", envelope=0.0)
    write_wire_shot(HERE / "anim_wire.usda", HERE / "shot_wire.usda")
    print(f"wrote {HERE}/{{model,rig,anim,shot,shot_skin,anim_wire,shot_wire}}.usda")
