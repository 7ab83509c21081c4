"""Valid but awkward geometry bakes (issue 6): boundaries, several components, non-manifold edges,
zero-area faces, mixed triangles / quads / n-gons, and scales from 1e-3 to 1e4 units — through
skinning and each curvenet deformer (wire, and profile layered on skinning), with the results
scaling exactly with the scene."""

import math

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

import curvenet_cli as cli


def strip(nx, ny, x0=0.0, y0=0.0):
    """A flat grid of quads in z = 0 (a mesh with a boundary)."""
    pts = [Gf.Vec3f(x0 + i / nx, y0 + j / ny, 0) for j in range(ny + 1) for i in range(nx + 1)]
    counts, idx = [], []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            counts.append(4)
            idx += [a, a + 1, a + nx + 2, a + nx + 1]
    return pts, counts, idx


def awkward_mesh():
    """Two components; the first mixes triangles, quads and a pentagon, has a zero-area face and a
    non-manifold edge shared by three faces."""
    pts, counts, idx = strip(6, 4)
    n = len(pts)
    # Split two quads into triangles, merge a row end into a pentagon.
    counts[0:1] = [3, 3]
    idx[0:4] = [idx[0], idx[1], idx[2], idx[0], idx[2], idx[3]]
    # A zero-area triangle on existing points, and a fin making edge (1, 2) non-manifold.
    fin = len(pts)
    pts.append(Gf.Vec3f(1.5 / 6, 0.0, 0.3))
    counts += [3, 3]
    idx += [1, 1, 2, 1, 2, fin]
    # A pentagon hanging off the strip's right edge, between its vertices at y = 0.25 and 0.5.
    e = len(pts)
    pts += [Gf.Vec3f(1.1, 0.2, 0), Gf.Vec3f(1.2, 0.375, 0), Gf.Vec3f(1.1, 0.55, 0)]
    counts.append(5)
    idx += [13, e, e + 1, e + 2, 20]
    # A second, separate component.
    p2, c2, i2 = strip(2, 2, x0=2.0)
    base = len(pts)
    pts += p2
    counts += c2
    idx += [i + base for i in i2]
    return pts, counts, idx, n


def write_stage(path, scale, lift=0.1, deformer="wire"):
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(4)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdSkel.Root.Define(stage, "/R")
    stage.SetDefaultPrim(root.GetPrim())
    s = scale
    skel = UsdSkel.Skeleton.Define(stage, "/R/Skel")
    skel.CreateJointsAttr(["a", "a/b"])
    bind = [Gf.Matrix4d(1), Gf.Matrix4d().SetTranslate(Gf.Vec3d(0.5 * s, 0, 0))]
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray(bind))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(bind))
    anim = UsdSkel.Animation.Define(stage, "/R/Anim")
    anim.CreateJointsAttr(["a", "a/b"])
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * 2))
    anim.CreateTranslationsAttr(Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(0.5 * s, 0, 0)]))
    rot = anim.CreateRotationsAttr()
    for f in range(1, 5):
        q = Gf.Quatf(Gf.Rotation(Gf.Vec3d(0, 1, 0), 10 * (f - 1)).GetQuat())
        rot.Set(Vt.QuatfArray([Gf.Quatf(1, 0, 0, 0), q]), f)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    pts, counts, idx, _ = awkward_mesh()
    pts = [p * s for p in pts]
    mesh = UsdGeom.Mesh.Define(stage, "/R/M")
    mesh.CreatePointsAttr(pts)
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(idx)
    mesh.CreateSubdivisionSchemeAttr("none")
    b = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    b.CreateSkeletonRel().SetTargets([skel.GetPath()])
    ji, jw = [], []
    for p in pts:
        t = min(max(p[0] / s - 0.3, 0.0) / 0.4, 1.0)
        ji += [0, 1]
        jw += [1 - t, t]
    b.CreateJointIndicesPrimvar(False, 2).Set(ji)
    b.CreateJointWeightsPrimvar(False, 2).Set(jw)
    # A wire along the strip's middle, bound to the second joint, with an animated adjustment.
    net = stage.DefinePrim("/R/Net", "Curvenet")
    ctrl = [Gf.Vec3f(0.55 * s, 0.51 * s, 0), Gf.Vec3f(0.7 * s, 0.51 * s, 0), Gf.Vec3f(0.85 * s, 0.51 * s, 0),
            Gf.Vec3f(0.97 * s, 0.51 * s, 0)]
    UsdGeom.Points(net).CreatePointsAttr(ctrl)
    net.CreateAttribute("curvenet:splineIndices", Sdf.ValueTypeNames.IntArray).Set([0, 1, 2, 3])
    net.CreateRelationship("curvenet:surface").SetTargets([mesh.GetPath()])
    net.CreateAttribute("curvenet:deformer", Sdf.ValueTypeNames.Token).Set(deformer)
    net.CreateAttribute("curvenet:restPose", Sdf.ValueTypeNames.Token).Set("preceding")
    net.CreateAttribute("curvenet:wire:dropoffDistance", Sdf.ValueTypeNames.Float).Set(0.3 * s)
    nb = UsdSkel.BindingAPI.Apply(net)
    nb.CreateSkeletonRel().SetTargets([skel.GetPath()])
    nb.CreateJointIndicesPrimvar(False, 1).Set([1] * 4)
    nb.CreateJointWeightsPrimvar(False, 1).Set([1.0] * 4)
    adj = stage.DefinePrim("/R/Adj", "CurvenetAdjustment")
    adj.CreateRelationship("curvenet:adjust:curvenet").SetTargets([net.GetPath()])
    adj.CreateAttribute("curvenet:adjust:knot", Sdf.ValueTypeNames.Int).Set(3)
    op = UsdGeom.Xformable(adj).AddTranslateOp()
    op.Set(Gf.Vec3d(0, 0, 0), 1)
    op.Set(Gf.Vec3d(0, 0, lift * s), 4)
    stage.GetRootLayer().Save()


def bake_points(tmp_path, scale, lift=0.1, deformer="wire"):
    src = tmp_path / f"awkward_{deformer}_{scale:g}_{lift:g}.usda"
    write_stage(src, scale, lift, deformer)
    out = tmp_path / f"baked_{deformer}_{scale:g}_{lift:g}.usdc"
    cli.run("bake", src, "-o", out)
    stage = Usd.Stage.Open(str(out))
    return {t: list(stage.GetPrimAtPath("/R/M").GetAttribute("points").Get(t)) for t in range(1, 5)}


def test_awkward_mesh_bakes_with_skinning_and_wire(tmp_path):
    baked = bake_points(tmp_path, 1.0)
    still = bake_points(tmp_path, 1.0, lift=0.0)
    pts, _, _, _ = awkward_mesh()
    second = len(pts) - 9  # the separate 2x2 strip is appended last
    for t, frame in baked.items():
        assert all(math.isfinite(c) for p in frame for c in p), f"frame {t}"
    moved = [(Gf.Vec3d(a) - Gf.Vec3d(b)).GetLength() for a, b in zip(baked[4], still[4])]
    # The adjustment (0.1) pulls the strip near the wire's end almost fully, never further...
    assert 0.05 < max(moved) <= 0.1 + 1e-5
    # ...and the separate component, out of the wire's reach, only skins.
    assert max(moved[second:]) == 0.0


def test_awkward_mesh_bakes_with_the_profile_deformer(tmp_path):
    """The curve crosses quads of the first component only; the zero-area face, the non-manifold
    fin and the pentagon are elsewhere on it, and the second component is out of its reach."""
    baked = bake_points(tmp_path, 1.0, deformer="profile")
    still = bake_points(tmp_path, 1.0, lift=0.0, deformer="profile")
    pts, _, _, _ = awkward_mesh()
    second = len(pts) - 9
    for t, frame in baked.items():
        assert all(math.isfinite(c) for p in frame for c in p), f"frame {t}"
    moved = [(Gf.Vec3d(a) - Gf.Vec3d(b)).GetLength() for a, b in zip(baked[4], still[4])]
    # The lifted knot pulls the surface up towards it (the adjustment is 0.1)...
    assert 0.02 < max(moved) < 0.2, max(moved)
    # ...while the other component keeps what skinning made of it, exactly.
    assert max(moved[second:]) == 0.0


@pytest.mark.parametrize("deformer", ["wire", "profile"])
@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_results_scale_with_the_scene(tmp_path, scale, deformer):
    unit = bake_points(tmp_path, 1.0, deformer=deformer)
    scaled = bake_points(tmp_path, scale, deformer=deformer)
    for t in unit:
        worst = max((Gf.Vec3d(b) / scale - Gf.Vec3d(a)).GetLength() for a, b in zip(unit[t], scaled[t]))
        assert worst < 1e-4, f"frame {t}: {worst} (relative to a unit-size scene)"
