"""The `extentsHint` a bake writes on each SkelRoot it retypes: at every baked time, what
usd-core's `UsdGeom.ModelAPI.ComputeExtentsHint` computes from the baked stage itself (with the
hint blocked, so usd-core bounds the prims), over every rule BBoxCache applies: purposes,
visibility, intrinsic shapes without an authored extent, widths, pruned gprim children,
component spaces, resetXformStack, rigid prims baked as transforms, the posed skeleton.
"""

import math

import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

import test_usdskel_bindings as skel
from curvenet_cli import open_fresh, run

ROOT = "/World/Char"
PURPOSES = UsdGeom.Imageable.GetOrderedPurposeTokens()


def baked_hint(baked_path):
    """The hint attribute of ROOT in a baked file, with its stage kept alive beside it."""
    stage = open_fresh(baked_path)
    return stage, stage.GetPrimAtPath(ROOT).GetAttribute("extentsHint")


def usd_core_hint(baked_path, t):
    """usd-core's hint for ROOT at `t`, from the baked stage's prims (ours blocked)."""
    stage = Usd.Stage.Open(str(baked_path))
    stage.SetEditTarget(stage.GetSessionLayer())
    stage.GetPrimAtPath(ROOT).GetAttribute("extentsHint").Block()
    return UsdGeom.ModelAPI(stage.GetPrimAtPath(ROOT)).ComputeExtentsHint(UsdGeom.BBoxCache(t, PURPOSES))


def assert_hints_match(baked_path, times):
    _stage, hint = baked_hint(baked_path)
    for t in times:
        got, want = hint.Get(t), usd_core_hint(baked_path, t)
        assert got is not None, f"no hint at {t}"
        assert len(got) == len(want), (t, list(got), list(want))
        size = max((want[1] - want[0]).GetLength(), 1.0)
        for g, w in zip(got, want):
            if abs(w[0]) > 1e38:  # an empty purpose: both must say so
                assert g == w, (t, list(got), list(want))
                continue
            assert (Gf.Vec3d(g) - Gf.Vec3d(w)).GetLength() <= 1e-6 * size, (t, list(got), list(want))


def _props(stage):
    """Prims that bound the character without being skinned, one per rule."""
    props = UsdGeom.Xform.Define(stage, f"{ROOT}/Props")
    props.AddTranslateOp().Set(Gf.Vec3d(2, 0, 0))
    props.AddRotateYOp().Set(30)
    UsdGeom.Sphere.Define(stage, f"{ROOT}/Props/Ball").CreateRadiusAttr(0.4)
    cyl = UsdGeom.Cylinder.Define(stage, f"{ROOT}/Props/Pipe")
    cyl.CreateAxisAttr("X")
    cyl.AddTranslateOp().Set(Gf.Vec3d(0, 1, 0))
    cap = stage.DefinePrim(f"{ROOT}/Props/Pill", "Capsule_1")
    for name, v in (("radiusTop", 0.2), ("radiusBottom", 0.5), ("height", 1.5)):
        cap.GetAttribute(name).Set(v)
    UsdGeom.Xformable(cap).AddTranslateOp().Set(Gf.Vec3d(0, 0, 2))
    plane = UsdGeom.Plane.Define(stage, f"{ROOT}/Props/Floor")
    plane.CreateAxisAttr("Y")
    plane.CreateLengthAttr(5)
    hair = UsdGeom.BasisCurves.Define(stage, f"{ROOT}/Props/Strand")  # no extent: from widths
    hair.CreatePointsAttr([(0, 0, -1), (0, 2, -1.5)])
    hair.CreateCurveVertexCountsAttr([2])
    hair.CreateWidthsAttr([0.1, 0.6])
    dots = UsdGeom.Points.Define(stage, f"{ROOT}/Props/Dots")
    dots.CreatePointsAttr([(-1, 0, 0), (-1.5, 0.5, 0)])
    dots.CreateWidthsAttr([0.2, 1.0])
    # A gprim's children are not its bounds; a typeless group's are.
    UsdGeom.Cube.Define(stage, f"{ROOT}/Props/Ball/Ignored").AddTranslateOp().Set(Gf.Vec3d(0, 40, 0))
    stage.DefinePrim(f"{ROOT}/Props/Group")
    UsdGeom.Cube.Define(stage, f"{ROOT}/Props/Group/Box").AddTranslateOp().Set(Gf.Vec3d(0, -2, 0))
    # Visible only from frame 10.
    blink = UsdGeom.Cube.Define(stage, f"{ROOT}/Props/Blink")
    blink.AddTranslateOp().Set(Gf.Vec3d(0, 5, 0))
    blink.CreateVisibilityAttr().Set("invisible", 0)
    blink.GetVisibilityAttr().Set("inherited", 10)
    # Other purposes, inherited and overridden.
    guides = UsdGeom.Scope.Define(stage, f"{ROOT}/Guides")
    guides.CreatePurposeAttr("guide")
    UsdGeom.Cube.Define(stage, f"{ROOT}/Guides/Handle").AddTranslateOp().Set(Gf.Vec3d(-4, 0, 0))
    back = UsdGeom.Cube.Define(stage, f"{ROOT}/Guides/Back")
    back.CreatePurposeAttr("default")
    back.AddTranslateOp().Set(Gf.Vec3d(0, 0, -3))
    proxy = UsdGeom.Cone.Define(stage, f"{ROOT}/Proxy")
    proxy.CreatePurposeAttr("proxy")
    # A nested component, turned: its prims are gathered in its own space.
    part = UsdGeom.Xform.Define(stage, f"{ROOT}/Part")
    Usd.ModelAPI(part.GetPrim()).SetKind("subcomponent")
    part.AddRotateZOp().Set(40)
    turned = UsdGeom.Cube.Define(stage, f"{ROOT}/Part/Turned")
    turned.AddRotateZOp().Set(25)
    turned.AddTranslateOp().Set(Gf.Vec3d(1, 0, 0))
    # Placed in the world, not under its parent.
    loose = UsdGeom.Cube.Define(stage, f"{ROOT}/Props/Loose")
    loose.SetResetXformStack(True)
    loose.AddTranslateOp().Set(Gf.Vec3d(0, 0, 6))


def _character(tmp_path, root_kind=None, world_kind=None):
    path = skel._with_other_prims(tmp_path)
    stage = Usd.Stage.Open(str(path))
    if root_kind:
        Usd.ModelAPI(stage.GetPrimAtPath(ROOT)).SetKind(root_kind)
    if world_kind:
        Usd.ModelAPI(stage.GetPrimAtPath("/World")).SetKind(world_kind)
    _props(stage)
    stage.GetRootLayer().Save()
    return path


@pytest.mark.parametrize("root_kind, world_kind", [(None, None), ("component", None), (None, "component")],
                         ids=["no-kind", "component-root", "component-above"])
def test_the_hint_is_usd_cores_bound_of_the_baked_stage_at_every_frame(tmp_path, root_kind, world_kind):
    path = _character(tmp_path, root_kind, world_kind)
    run("bake", path, "-o", tmp_path / "out.usdc")
    assert_hints_match(tmp_path / "out.usdc", range(21))
    _stage, hint = baked_hint(tmp_path / "out.usdc")
    assert len(hint.Get(10)) == 8, "default, render (empty), proxy and guide boxes"


def test_the_hint_moves_with_the_skinned_prims(tmp_path):
    """The character alone (rotated, a rigid sphere, curves, points, animated rest points): its
    box is the skinned prims' and the skeleton's, frame by frame."""
    path = skel._with_other_prims(tmp_path)
    run("bake", path, "-o", tmp_path / "out.usdc")
    assert_hints_match(tmp_path / "out.usdc", range(21))
    _stage, hint = baked_hint(tmp_path / "out.usdc")
    lo0, hi0 = hint.Get(0)
    lo20, hi20 = hint.Get(20)
    assert (Gf.Vec3d(lo20) - Gf.Vec3d(lo0)).GetLength() > 0.5, "the knee bends: the box moves"


def test_the_hint_follows_the_prims_as_usdskel_bakes_them(tmp_path):
    """Against BakeSkinning's own bake of the character: the same world bounds (its stale hint
    aside), so the hint bounds what UsdSkel would draw."""
    path = _character(tmp_path)
    run("bake", path, "-o", tmp_path / "out.usdc")
    pixar = Usd.Stage.Open(str(path))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    ours = open_fresh(tmp_path / "out.usdc")
    hint = ours.GetPrimAtPath(ROOT).GetAttribute("extentsHint")
    for t in (0, 7, 20):
        want = UsdGeom.ModelAPI(pixar.GetPrimAtPath(ROOT)).ComputeExtentsHint(UsdGeom.BBoxCache(t, PURPOSES))
        got = hint.Get(t)
        size = (want[1] - want[0]).GetLength()
        for g, w in zip(got[:2], want[:2]):
            assert (Gf.Vec3d(g) - Gf.Vec3d(w)).GetLength() <= 1e-5 * size, (t, list(got), list(want))


def test_a_chunked_bake_carries_the_hint_through_its_clips(tmp_path):
    path = _character(tmp_path)
    run("bake", path, "-o", tmp_path / "one.usdc")
    run("bake", path, "-o", tmp_path / "chunked.usdc", "--chunk", "6")
    _one, one = baked_hint(tmp_path / "one.usdc")
    _chunked, chunked = baked_hint(tmp_path / "chunked.usdc")
    for t in range(21):
        assert list(chunked.Get(t)) == list(one.Get(t)), t
    # The meshes still read their own clips.
    leg = _chunked.GetPrimAtPath(f"{ROOT}/Geo/Leg").GetAttribute("points")
    ref = _one.GetPrimAtPath(f"{ROOT}/Geo/Leg").GetAttribute("points")
    assert list(leg.Get(13)) == list(ref.Get(13))


def test_motion_blur_samples_carry_hints_between_frames(tmp_path):
    path = _character(tmp_path)
    run("bake", path, "-o", tmp_path / "out.usdc", "--frames", "4:6", "--step", "0.25")
    _stage, hint = baked_hint(tmp_path / "out.usdc")
    assert hint.GetTimeSamples() == [4 + 0.25 * k for k in range(9)]
    assert_hints_match(tmp_path / "out.usdc", [4.25, 5.5])
