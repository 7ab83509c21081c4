"""UsdSkel's binding rules on layouts from outside the project: what usd-core skins, we skin, to
the same points; what it leaves alone, we leave alone and say so.

Every stage is built here with usd-core. The oracle is UsdSkel.SkinningQuery at each time code
(UsdSkel.BakeSkinning bakes at a 24 fps stride, so it only serves 24 tcps stages).
"""

import math

import pytest
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdSkel, Vt

from curvenet_cli import diagonal, open_fresh, run, run_json, world_points

JOINTS = ["hip", "hip/knee", "hip/knee/ankle"]


def _chain_transforms():
    """Bind transforms (world) of a chain down -y, one unit apart, starting at y = 3."""
    return [Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 3 - i, 0)) for i in range(len(JOINTS))]


def _leg_points(rings=7, around=8):
    pts = []
    for r in range(rings):
        y = 3.0 - 2.5 * r / (rings - 1)
        for a in range(around):
            t = 2 * math.pi * a / around
            pts.append(Gf.Vec3f(0.3 * math.cos(t), y, 0.3 * math.sin(t)))
    counts, indices = [], []
    for r in range(rings - 1):
        for a in range(around):
            b = (a + 1) % around
            counts.append(4)
            indices += [r * around + a, r * around + b, (r + 1) * around + b, (r + 1) * around + a]
    return pts, counts, indices


def _weights(pts):
    """Two influences per point, blending between the joints above and below."""
    idx, w = [], []
    for p in pts:
        d = 3.0 - p[1]
        j = min(int(d), len(JOINTS) - 2)
        t = min(max(d - j, 0.0), 1.0)
        idx += [j, j + 1]
        w += [1.0 - t, t]
    return idx, w


def _mesh(stage, path, api=True, primvars=True):
    pts, counts, indices = _leg_points()
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(pts)
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(indices)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(pts))
    if primvars:
        binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim()) if api else UsdSkel.BindingAPI(mesh.GetPrim())
        idx, w = _weights(pts)
        binding.CreateJointIndicesPrimvar(False, 2).Set(idx)
        binding.CreateJointWeightsPrimvar(False, 2).Set(w)
    return mesh


def _animate(stage, path, rate, samples=(0, 10, 20), quat_scale=1.0):
    """A SkelAnimation bending knee and ankle, keyed every 10 time codes."""
    anim = UsdSkel.Animation.Define(stage, path)
    anim.CreateJointsAttr(JOINTS)
    local = [Gf.Vec3f(0, 3, 0), Gf.Vec3f(0, -1, 0), Gf.Vec3f(0, -1, 0)]
    anim.CreateScalesAttr([Gf.Vec3h(1, 1, 1)] * 3)
    for k, t in enumerate(samples):
        angle = [10.0 * k, 40.0 * k, -25.0 * k]
        rots = [Gf.Quatf(Gf.Rotation(Gf.Vec3d(1, 0, 0.3 * i), angle[i]).GetQuat()) * quat_scale
                for i in range(3)]
        anim.GetRotationsAttr().Set(rots, t) if anim.GetRotationsAttr() else anim.CreateRotationsAttr().Set(rots, t)
        shifted = [Gf.Vec3f(local[0][0] + 0.1 * k, local[0][1], local[0][2])] + local[1:]
        anim.GetTranslationsAttr().Set(shifted, t) if anim.GetTranslationsAttr() else anim.CreateTranslationsAttr().Set(shifted, t)
    stage.SetStartTimeCode(samples[0])
    stage.SetEndTimeCode(samples[-1])
    stage.SetTimeCodesPerSecond(rate)
    stage.SetFramesPerSecond(rate)
    return anim


def _skeleton(stage, path):
    skel = UsdSkel.Skeleton.Define(stage, path)
    skel.CreateJointsAttr(JOINTS)
    binds = _chain_transforms()
    skel.CreateBindTransformsAttr(binds)
    rest = [binds[0]] + [Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, -1, 0))] * 2
    skel.CreateRestTransformsAttr(rest)
    return skel


def _skel_root_layout(path, rate=24.0, root_xform=None, quat_scale=1.0):
    """The layout glTF converters and DCC exporters write: skeleton and animation bound once on
    the SkelRoot, meshes (each with its own weights) in a group below it."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    world = UsdGeom.Xform.Define(stage, "/World")
    if root_xform is not None:
        world.AddTransformOp().Set(root_xform)
    root = UsdSkel.Root.Define(stage, "/World/Char")
    skel = _skeleton(stage, "/World/Char/Skel")
    anim = _animate(stage, "/World/Char/Anim", rate, quat_scale=quat_scale)
    binding = UsdSkel.BindingAPI.Apply(root.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    UsdGeom.Xform.Define(stage, "/World/Char/Geo")
    _mesh(stage, "/World/Char/Geo/Leg")
    return stage


def usdskel_points(stage, prim_path, time):
    """What UsdSkel skins `prim_path` to at `time`, in the prim's own space."""
    prim = stage.GetPrimAtPath(prim_path)
    root = UsdSkel.Root.Find(prim)
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    for binding in cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate):
        for query in binding.GetSkinningTargets():
            if query.GetPrim() != prim:
                continue
            skel_query = cache.GetSkelQuery(binding.GetSkeleton())
            xforms = skel_query.ComputeSkinningTransforms(time)
            points = Vt.Vec3fArray(UsdGeom.PointBased(prim).GetPointsAttr().Get(time))
            try:
                if not query.ComputeSkinnedPoints(xforms, points, time):
                    return None
            except Tf.ErrorException:  # e.g. jointIndices without jointWeights
                return None
            skel_to_world = UsdGeom.Xformable(binding.GetSkeleton().GetPrim()).ComputeLocalToWorldTransform(time)
            to_prim = skel_to_world * UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time).GetInverse()
            return [to_prim.Transform(Gf.Vec3d(p)) for p in points]
    return None


def assert_bake_matches_usdskel(stage_path, out, prims):
    run("bake", stage_path, "-o", out)
    baked = open_fresh(out)
    source = Usd.Stage.Open(str(stage_path))
    start, end = source.GetStartTimeCode(), source.GetEndTimeCode()
    times = [start + i for i in range(int(end - start) + 1)]
    worst = 0.0
    for prim_path in prims:
        for t in times:
            want = usdskel_points(source, prim_path, t)
            assert want is not None, f"usd-core does not skin {prim_path}"
            # In world space: a rigidly bound prim is baked as a transform, its points untouched.
            to_world = UsdGeom.Xformable(source.GetPrimAtPath(prim_path)).ComputeLocalToWorldTransform(t)
            want = [to_world.Transform(p) for p in want]
            got = world_points(baked, prim_path, t)
            diag = diagonal(want)
            err = max((Gf.Vec3d(g) - w).GetLength() for g, w in zip(got, want)) / diag
            worst = max(worst, err)
            assert err <= 1e-5, (prim_path, t, err)
    return times, worst


def test_a_binding_on_the_skel_root_skins_the_meshes_below(tmp_path):
    path = tmp_path / "char.usda"
    stage = _skel_root_layout(path)
    stage.GetRootLayer().Save()
    report = run_json("bake", path, "-o", tmp_path / "probe.usdc")
    assert report["prims"] == ["/World/Char/Geo/Leg"], report
    assert not report.get("warnings"), report
    times, _ = assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])
    assert len(times) == 21


@pytest.mark.parametrize("rate", [30.0, 37.0, 60.0])
def test_every_time_code_matches_usdskel_at_any_rate(tmp_path, rate):
    path = tmp_path / f"char_{int(rate)}.usda"
    stage = _skel_root_layout(path, rate=rate)
    stage.GetRootLayer().Save()
    times, _ = assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])
    # Every time code of the range, whatever the rate: 0..20 is 21 samples.
    assert times == [float(t) for t in range(21)]
    baked = open_fresh(tmp_path / "out.usdc")
    samples = baked.GetPrimAtPath("/World/Char/Geo/Leg").GetAttribute("points").GetTimeSamples()
    assert samples == times
    assert baked.GetTimeCodesPerSecond() == rate


def test_a_character_under_a_rotated_transform_matches_usdskel(tmp_path):
    path = tmp_path / "rotated.usda"
    xf = Gf.Matrix4d().SetRotate(Gf.Rotation(Gf.Vec3d(0, 0, 1), 90)) * Gf.Matrix4d().SetTranslate(Gf.Vec3d(5, 0, -2))
    stage = _skel_root_layout(path, root_xform=xf)
    stage.GetRootLayer().Save()
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])


def test_non_unit_quaternions_match_usdskel(tmp_path):
    """glTF converters write quaternions that are not exactly unit length; UsdSkel interpolates
    and builds matrices from them as authored."""
    path = tmp_path / "nonunit.usda"
    stage = _skel_root_layout(path, quat_scale=1.0 + 3e-3)
    stage.GetRootLayer().Save()
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])


def test_constant_influences_inherit_from_an_ancestor_with_the_binding_api(tmp_path):
    """A group carries rigid influences and a geomBindTransform for every mesh below it."""
    path = tmp_path / "rigid.usda"
    stage = _skel_root_layout(path)
    group = UsdGeom.Xform.Define(stage, "/World/Char/Props")
    binding = UsdSkel.BindingAPI.Apply(group.GetPrim())
    binding.CreateJointIndicesPrimvar(True, 1).Set([2])
    binding.CreateJointWeightsPrimvar(True, 1).Set([1.0])
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 0.5, 0)))
    _mesh(stage, "/World/Char/Props/Boot", api=False, primvars=False)
    stage.GetRootLayer().Save()
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc",
                                ["/World/Char/Geo/Leg", "/World/Char/Props/Boot"])


def _warnings(path, tmp_path):
    report = run_json("bake", path, "-o", tmp_path / "out.usdc")
    return report, report.get("warnings", [])


@pytest.mark.parametrize("layout, reason", [
    ("no_api", "does not apply SkelBindingAPI"),
    ("typeless_parent", "not imageable"),
    ("outside", "not under a SkelRoot"),
    ("no_skeleton", "no skel:skeleton is bound"),
    ("indices_only", "but not primvars:skel:jointWeights"),
])
def test_a_prim_usdskel_skips_is_skipped_with_a_warning(tmp_path, layout, reason):
    path = tmp_path / f"{layout}.usda"
    stage = _skel_root_layout(path)
    if layout == "no_api":
        _mesh(stage, "/World/Char/Geo/Arm", api=False)
    elif layout == "typeless_parent":
        stage.DefinePrim("/World/Char/Loose", "")
        _mesh(stage, "/World/Char/Loose/Arm")
    elif layout == "outside":
        mesh = _mesh(stage, "/World/Arm")
        UsdSkel.BindingAPI(mesh.GetPrim()).CreateSkeletonRel().SetTargets(["/World/Char/Skel"])
    elif layout == "no_skeleton":
        other = UsdSkel.Root.Define(stage, "/World/Other")
        _mesh(stage, "/World/Other/Arm")
        assert other
    elif layout == "indices_only":
        mesh = _mesh(stage, "/World/Char/Geo/Arm")
        mesh.GetPrim().RemoveProperty("primvars:skel:jointWeights")
    stage.GetRootLayer().Save()
    arm = [p for p in stage.Traverse() if p.GetName() == "Arm"][0]
    # usd-core does not skin it either.
    skinned = usdskel_points(stage, arm.GetPath(), 10) if UsdSkel.Root.Find(arm) else None
    assert skinned is None or [tuple(p) for p in skinned] == [
        tuple(Gf.Vec3d(p)) for p in UsdGeom.Mesh(arm).GetPointsAttr().Get()]
    report, warnings = _warnings(path, tmp_path)
    assert report["prims"] == ["/World/Char/Geo/Leg"], report
    named = [w for w in warnings if str(arm.GetPath()) in w]
    assert len(named) == 1 and reason in named[0], warnings
    proc = run("check", path, check=False)
    assert proc.returncode == 1 and "[not-skinned]" in proc.stdout, proc.stdout
    assert str(arm.GetPath()) in proc.stdout


def test_inactive_prims_are_ignored(tmp_path):
    path = tmp_path / "inactive.usda"
    stage = _skel_root_layout(path)
    _mesh(stage, "/World/Char/Geo/Arm").GetPrim().SetActive(False)
    stage.GetRootLayer().Save()
    report, warnings = _warnings(path, tmp_path)
    assert report["prims"] == ["/World/Char/Geo/Leg"] and not warnings, report


def test_an_animation_without_joints_poses_the_skeleton_at_rest(tmp_path):
    path = tmp_path / "shapes_only.usda"
    stage = _skel_root_layout(path)
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/World/Char/Anim"))
    for name in ("joints", "translations", "rotations", "scales"):
        anim.GetPrim().RemoveProperty(name)
    anim.CreateBlendShapesAttr(["smile"])
    anim.CreateBlendShapeWeightsAttr([0.5])
    stage.GetRootLayer().Save()
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])


def test_a_stray_animation_bound_to_nothing_is_ignored(tmp_path):
    path = tmp_path / "stray.usda"
    stage = _skel_root_layout(path)
    UsdSkel.Animation.Define(stage, "/World/Stray")  # no joints: blend shapes only, or nothing
    broken = UsdSkel.Animation.Define(stage, "/World/Broken")
    spec = stage.GetRootLayer().GetPrimAtPath(broken.GetPath())
    Sdf.AttributeSpec(spec, "joints", Sdf.ValueTypeNames.Int).default = 3  # not even token[]
    stage.GetRootLayer().Save()
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", ["/World/Char/Geo/Leg"])


ROTATED = (Gf.Matrix4d().SetRotate(Gf.Rotation(Gf.Vec3d(0, 0, 1), 90))
           * Gf.Matrix4d().SetTranslate(Gf.Vec3d(5, 0, -2)))


def _rotated_character(tmp_path):
    """The character under a rotated transform, and a group for curvenets that is turned and
    moved again inside the SkelRoot: curvenets there sit in another space than the skeleton."""
    path = tmp_path / "rotated.usda"
    stage = _skel_root_layout(path, root_xform=ROTATED)
    curves = UsdGeom.Xform.Define(stage, "/World/Char/Curves")
    curves.AddTranslateOp().Set(Gf.Vec3d(1, 0.5, 0))
    curves.AddRotateYOp().Set(30)
    stage.GetRootLayer().Save()
    return path


def _knee_stroke():
    """Two world points on the leg's ring at the knee, a quarter turn apart."""
    local = [Gf.Vec3d(0.3, 2.0, 0.0), Gf.Vec3d(0.0, 2.0, 0.3)]
    return [",".join(f"{c:.6f}" for c in ROTATED.Transform(p)) for p in local]


def test_a_curvenet_outside_the_skel_root_is_refused_with_the_place_to_put_it(tmp_path):
    path = _rotated_character(tmp_path)
    rig = tmp_path / "rig.usda"
    proc = run("create", path, "/Net", "--mesh", "/World/Char/Geo/Leg", "--layer", rig, check=False)
    assert proc.returncode == 1, proc.stderr
    assert "UsdSkel would not skin a curvenet here: it is not under a SkelRoot" in proc.stderr
    assert "create it under /World/Char" in proc.stderr
    assert not rig.exists()


def _knee_net_bound_by_the_cli(tmp_path):
    """The rotated character with a wire curvenet across the knee, created, drawn and bound to
    the knee by the CLI; returns the stage, the rig layer and the curvenet's path."""
    path = _rotated_character(tmp_path)
    rig = tmp_path / "rig.usda"
    net = "/World/Char/Curves/KneeNet"
    run("create", path, net, "--mesh", "/World/Char/Geo/Leg", "--deformer", "wire", "--layer", rig)
    a, b = _knee_stroke()
    run("draw", path, net, "--from", a, "--to", b, "--layer", rig)
    run("bind", path, net, "--knots", "0,1", "--joint", "hip/knee", "--layer", rig)
    return path, rig, net


def test_a_curvenet_bound_by_the_cli_skins_as_drawn_under_a_rotated_skeleton(tmp_path):
    path, rig, net = _knee_net_bound_by_the_cli(tmp_path)
    stage = open_fresh(path)
    prim = stage.GetPrimAtPath(net)
    gbt = prim.GetAttribute("primvars:skel:geomBindTransform").Get()
    assert not Gf.IsClose(gbt, Gf.Matrix4d(1), 1e-6), "the curvenet sits in a rotated space"
    # UsdSkel's own skinning at the bind pose (identity skinning transforms) reproduces the drawn
    # points in world space.
    cache = UsdSkel.Cache()
    root = UsdSkel.Root.Find(prim)
    cache.Populate(root, Usd.PrimDefaultPredicate)
    query = cache.GetSkinningQuery(prim)
    assert query and query.HasJointInfluences()
    drawn = Vt.Vec3fArray(prim.GetAttribute("points").Get())
    skinned = Vt.Vec3fArray(drawn)
    assert query.ComputeSkinnedPoints(Vt.Matrix4dArray([Gf.Matrix4d(1)] * 3), skinned, 0)
    skel_to_world = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Char/Skel")).ComputeLocalToWorldTransform(0)
    net_to_world = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(0)
    for p, q in zip(drawn, skinned):
        want, got = net_to_world.Transform(Gf.Vec3d(p)), skel_to_world.Transform(Gf.Vec3d(q))
        assert (want - got).GetLength() < 1e-5, (want, got)
    # The bake poses the curvenet as UsdSkel does at every time code, and check finds it clean.
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", [net])
    proc = run("check", path, check=False)
    assert "bind-pose-off-surface" not in proc.stdout, proc.stdout


def test_check_reports_a_curvenet_whose_bind_pose_leaves_the_surface(tmp_path):
    path, rig, net = _knee_net_bound_by_the_cli(tmp_path)
    # What binding wrote before: an identity geomBindTransform, as if the curvenet sat in the
    # skeleton's space.
    layer = Sdf.Layer.FindOrOpen(str(rig))
    layer.GetAttributeAtPath(f"{net}.primvars:skel:geomBindTransform").default = Gf.Matrix4d(1)
    layer.Save()
    proc = run("check", path, check=False)
    assert proc.returncode == 1
    lines = [line for line in proc.stdout.splitlines() if "[bind-pose-off-surface]" in line]
    assert len(lines) == 1 and f"{net}.primvars:skel:geomBindTransform" in lines[0], proc.stdout
    assert "2 of 2 knots" in lines[0], lines[0]


def _with_other_prims(tmp_path, rate=24.0):
    """The character with a rigid Sphere, BasisCurves and Points bound to its joints, and a mesh
    whose rest points are animated."""
    path = tmp_path / "others.usda"
    stage = _skel_root_layout(path, rate=rate, root_xform=ROTATED)
    ball = UsdGeom.Sphere.Define(stage, "/World/Char/Geo/Knee")
    ball.AddTranslateOp().Set(Gf.Vec3d(0, 2, 0))  # replaced in the bake, as BakeSkinning does
    binding = UsdSkel.BindingAPI.Apply(ball.GetPrim())
    binding.CreateJointIndicesPrimvar(True, 2).Set([1, 2])
    binding.CreateJointWeightsPrimvar(True, 2).Set([0.6, 0.4])
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d().SetScale(0.2) * Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 2, 0)))
    pts, _, _ = _leg_points(rings=5, around=3)
    idx, w = _weights(pts)
    for kind, cls in (("Hair", UsdGeom.BasisCurves), ("Dust", UsdGeom.Points)):
        prim = cls.Define(stage, f"/World/Char/Geo/{kind}")
        prim.CreatePointsAttr(pts)
        if kind == "Hair":
            prim.CreateCurveVertexCountsAttr([len(pts)])
        b = UsdSkel.BindingAPI.Apply(prim.GetPrim())
        b.CreateJointIndicesPrimvar(False, 2).Set(idx)
        b.CreateJointWeightsPrimvar(False, 2).Set(w)
    breathing = _mesh(stage, "/World/Char/Geo/Breathing")
    rest = list(breathing.GetPointsAttr().Get())
    for t in (0, 20):
        s = 1.0 + 0.01 * t
        breathing.GetPointsAttr().Set([Gf.Vec3f(p[0] * s, p[1], p[2] * s) for p in rest], t)
    stage.GetRootLayer().Save()
    return path


def test_other_point_based_prims_and_animated_points_match_usdskel(tmp_path):
    path = _with_other_prims(tmp_path, rate=37.0)
    prims = ["/World/Char/Geo/Hair", "/World/Char/Geo/Dust", "/World/Char/Geo/Breathing"]
    assert_bake_matches_usdskel(path, tmp_path / "out.usdc", prims)
    baked = open_fresh(tmp_path / "out.usdc")
    for p in prims:
        extent = baked.GetPrimAtPath(p).GetAttribute("extent")
        assert extent.GetTimeSamples(), p
        assert list(extent.Get(7)) == list(UsdGeom.PointBased.ComputeExtent(
            baked.GetPrimAtPath(p).GetAttribute("points").Get(7))), p


def test_rigid_prims_are_baked_as_the_transforms_usdskel_gives_them(tmp_path):
    path = _with_other_prims(tmp_path)
    run("bake", path, "-o", tmp_path / "out.usdc")
    baked = open_fresh(tmp_path / "out.usdc")
    source = Usd.Stage.Open(str(path))
    ball = source.GetPrimAtPath("/World/Char/Geo/Knee")
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root.Find(ball), Usd.PrimDefaultPredicate)
    query = cache.GetSkinningQuery(ball)
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(source.GetPrimAtPath("/World/Char/Skel")))
    assert query.IsRigidlyDeformed()
    baked_ball = baked.GetPrimAtPath("/World/Char/Geo/Knee")
    assert UsdGeom.Xformable(baked_ball).GetXformOpOrderAttr().Get() == ["xformOp:transform"]
    for t in range(21):
        skinned = query.ComputeSkinnedTransform(skel_query.ComputeSkinningTransforms(t), t)
        skel_to_world = UsdGeom.Xformable(skel_query.GetPrim()).ComputeLocalToWorldTransform(t)
        parent = UsdGeom.Xformable(ball.GetParent()).ComputeLocalToWorldTransform(t)
        want = skinned * skel_to_world * parent.GetInverse()
        got = baked_ball.GetAttribute("xformOp:transform").Get(t)
        assert Gf.IsClose(got, want, 1e-6), (t, got, want)
    # What UsdSkel.BakeSkinning writes for it at 24 tcps: the same matrices.
    pixar = Usd.Stage.Open(str(path))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    for t in range(21):
        want = pixar.GetPrimAtPath("/World/Char/Geo/Knee").GetAttribute("xformOp:transform").Get(t)
        assert Gf.IsClose(baked_ball.GetAttribute("xformOp:transform").Get(t), want, 1e-6), t
    # Bound rigidly and deformed by nothing else, a mesh is baked as a transform too.
    assert_bake_matches_usdskel(path, tmp_path / "again.usdc", ["/World/Char/Geo/Leg"])


@pytest.mark.parametrize("rate", [24.0, 60.0])
def test_motion_blur_samples_match_usdskel_between_time_codes(tmp_path, rate):
    path = tmp_path / "blur.usda"
    stage = _skel_root_layout(path, rate=rate, quat_scale=1.002)
    stage.GetRootLayer().Save()
    out = tmp_path / "blur.usdc"
    report = run_json("bake", path, "-o", out, "--frames", "4:6", "--step", "0.25")
    assert report["frames"] == 9 and report["firstFrame"] == 4 and report["lastFrame"] == 6
    baked = open_fresh(out)
    source = Usd.Stage.Open(str(path))
    leg = "/World/Char/Geo/Leg"
    times = baked.GetPrimAtPath(leg).GetAttribute("points").GetTimeSamples()
    assert times == [4 + 0.25 * k for k in range(9)]
    for t in times:
        want = usdskel_points(source, leg, t)
        got = baked.GetPrimAtPath(leg).GetAttribute("points").Get(t)
        err = max((Gf.Vec3d(g) - w).GetLength() for g, w in zip(got, want)) / diagonal(want)
        assert err <= 1e-5, (t, err)
    proc = run("bake", path, "-o", tmp_path / "bad.usdc", "--step", "0", check=False)
    assert proc.returncode == 1 and "--step 0" in proc.stderr and not (tmp_path / "bad.usdc").exists()


@pytest.mark.parametrize("interpolation", ["vertex", "faceVarying"])
def test_normals_are_skinned_as_usdskel_skins_them(tmp_path, interpolation):
    """`normals` per point or per face-vertex: BakeSkinning's normals at every frame."""
    path = tmp_path / "normals.usda"
    stage = _skel_root_layout(path)
    leg = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Char/Geo/Leg"))
    pts = leg.GetPointsAttr().Get()
    indices = leg.GetFaceVertexIndicesAttr().Get()
    radial = [Gf.Vec3f(p[0], 0, p[2]).GetNormalized() for p in pts]
    if interpolation == "vertex":
        normals = radial
    else:  # a seam: each face-vertex leans toward its face's first corner
        counts = leg.GetFaceVertexCountsAttr().Get()
        normals, at = [], 0
        for c in counts:
            first = radial[indices[at]]
            normals += [(radial[indices[at + k]] + first * 0.5).GetNormalized() for k in range(c)]
            at += c
    leg.CreateNormalsAttr(normals)
    leg.SetNormalsInterpolation(interpolation)
    stage.GetRootLayer().Save()
    out = tmp_path / "out.usdc"
    run("bake", path, "-o", out)
    baked_stage = open_fresh(out)
    baked = baked_stage.GetPrimAtPath("/World/Char/Geo/Leg").GetAttribute("normals")
    pixar = Usd.Stage.Open(str(path))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    want_attr = pixar.GetPrimAtPath("/World/Char/Geo/Leg").GetAttribute("normals")
    moved = 0.0
    for t in range(21):
        got, want = baked.Get(t), want_attr.Get(t)
        assert len(got) == len(want) == len(normals)
        err = max((Gf.Vec3d(g) - Gf.Vec3d(w)).GetLength() for g, w in zip(got, want))
        assert err <= 1e-5, (t, err)
        moved = max(moved, max((Gf.Vec3d(g) - Gf.Vec3d(n)).GetLength() for g, n in zip(got, normals)))
    assert moved > 0.3, "the knee bends, so its normals turn"


def test_the_baked_skel_root_is_an_xform_bounded_by_the_baked_prims_as_usdskel_bakes_it(tmp_path):
    path = _with_other_prims(tmp_path)
    source = Usd.Stage.Open(str(path))
    # The asset's published bounds: stale once the character moves.
    UsdGeom.ModelAPI(source.GetPrimAtPath("/World/Char")).SetExtentsHint(
        Vt.Vec3fArray([Gf.Vec3f(-1, 0, -1), Gf.Vec3f(1, 3, 1)]))
    source.GetRootLayer().Save()
    run("bake", path, "-o", tmp_path / "out.usdc")
    ours = open_fresh(tmp_path / "out.usdc")
    pixar = Usd.Stage.Open(str(path))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    for stage in (ours, pixar):
        assert stage.GetPrimAtPath("/World/Char").GetTypeName() == "Xform"
    hint = ours.GetPrimAtPath("/World/Char").GetAttribute("extentsHint")
    assert list(hint.Get(10)) != [Gf.Vec3f(-1, 0, -1), Gf.Vec3f(1, 3, 1)], "the stale hint is replaced"
    # (test_extents_hint.py checks the fresh one against usd-core.)
    purposes = UsdGeom.Imageable.GetOrderedPurposeTokens()
    for t in range(21):
        got, want = (UsdGeom.BBoxCache(t, purposes).ComputeWorldBound(s.GetPrimAtPath("/World/Char"))
                     .ComputeAlignedRange() for s in (ours, pixar))
        assert not want.IsEmpty()
        size = want.GetSize().GetLength()
        assert (got.GetMin() - want.GetMin()).GetLength() <= 1e-5 * size, (t, got, want)
        assert (got.GetMax() - want.GetMax()).GetLength() <= 1e-5 * size, (t, got, want)


def _shape_weights(stage):
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/World/Char/Anim"))
    anim.CreateBlendShapesAttr(["lift", "flare"])
    for t, w in ((0, [0.0, 0.0]), (10, [1.0, 0.3]), (20, [0.4, 1.5])):
        anim.CreateBlendShapeWeightsAttr().Set(Vt.FloatArray(w), t)


def _shapes_on(stage, p):
    """A dense and a sparse blend shape on the point-based prim `p`."""
    n = len(UsdGeom.PointBased(stage.GetPrimAtPath(p)).GetPointsAttr().Get(0))
    lift = UsdSkel.BlendShape.Define(stage, f"{p}/lift")
    lift.CreateOffsetsAttr([Gf.Vec3f(0, 0.05 * (i % 3), 0) for i in range(n)])
    flare = UsdSkel.BlendShape.Define(stage, f"{p}/flare")  # sparse
    flare.CreatePointIndicesAttr([0, n // 2, n - 1])
    flare.CreateOffsetsAttr([Gf.Vec3f(0.1, 0, 0), Gf.Vec3f(0, 0, 0.2), Gf.Vec3f(-0.1, 0.1, 0)])
    binding = UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath(p))
    binding.CreateBlendShapesAttr(["lift", "flare"])
    binding.CreateBlendShapeTargetsRel().SetTargets([lift.GetPath(), flare.GetPath()])


def _bake_both(path, tmp_path):
    """Our bake and UsdSkel.BakeSkinning's of the stage at `path`."""
    run("bake", path, "-o", tmp_path / "out.usdc")
    ours = open_fresh(tmp_path / "out.usdc")
    pixar = Usd.Stage.Open(str(path))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    return ours, pixar


def _worst_error(ours, pixar, p, times):
    worst = 0.0
    for t in times:
        want, got = world_points(pixar, p, t), world_points(ours, p, t)
        assert got is not None and len(got) == len(want), (p, t)
        err = max((Gf.Vec3d(g) - Gf.Vec3d(w)).GetLength() for g, w in zip(got, want)) / diagonal(want)
        worst = max(worst, err)
    return worst


def test_blend_shapes_on_curves_points_and_animated_points_match_usdskels_bake(tmp_path):
    """UsdSkel applies blend shapes to every point-based prim, before skinning and on the points
    of the time when they are animated. BakeSkinning is the oracle (SkinningQuery only skins)."""
    path = _with_other_prims(tmp_path)
    stage = Usd.Stage.Open(str(path))
    _shape_weights(stage)
    prims = ["/World/Char/Geo/Hair", "/World/Char/Geo/Dust", "/World/Char/Geo/Breathing"]
    for p in prims:
        _shapes_on(stage, p)
    stage.GetRootLayer().Save()
    ours, pixar = _bake_both(path, tmp_path)
    unshaped = Usd.Stage.Open(str(path))
    moved = 0.0
    for p in prims:
        err = _worst_error(ours, pixar, p, range(21))
        assert err <= 1e-5, (p, err)
        for t in range(21):
            got = world_points(ours, p, t)
            skinned = usdskel_points(unshaped, p, t)  # skinning without the shapes
            to_world = UsdGeom.Xformable(unshaped.GetPrimAtPath(p)).ComputeLocalToWorldTransform(t)
            moved = max(moved, max((Gf.Vec3d(g) - to_world.Transform(s)).GetLength()
                                   for g, s in zip(got, skinned)))
    assert moved > 0.05, "the shapes moved the points beyond skinning alone"


def test_blend_shapes_move_a_point_based_prim_without_joint_influences(tmp_path):
    """A curve bound to the skeleton (inherited from the SkelRoot) for its blend shapes alone:
    UsdSkel deforms it by its shapes and no skinning."""
    path = _with_other_prims(tmp_path)
    stage = Usd.Stage.Open(str(path))
    _shape_weights(stage)
    whisker = UsdGeom.BasisCurves.Define(stage, "/World/Char/Geo/Whisker")
    pts, _, _ = _leg_points(rings=3, around=4)
    whisker.CreatePointsAttr(pts)
    whisker.CreateCurveVertexCountsAttr([len(pts)])
    _shapes_on(stage, "/World/Char/Geo/Whisker")
    stage.GetRootLayer().Save()
    ours, pixar = _bake_both(path, tmp_path)
    p = "/World/Char/Geo/Whisker"
    assert _worst_error(ours, pixar, p, range(21)) <= 1e-5
    rest = world_points(Usd.Stage.Open(str(path)), p, 10)
    moved = max((Gf.Vec3d(g) - Gf.Vec3d(r)).GetLength() for g, r in zip(world_points(ours, p, 10), rest))
    assert moved > 0.05, "the shapes moved the curve"
    info = run_json("info", path)
    whisker_info = [q for q in info["pointBased"] if q["path"] == p]
    assert len(whisker_info) == 1 and whisker_info[0]["blendShapes"] == ["lift", "flare"]
    assert whisker_info[0]["skeleton"] is None
    assert f"point-based {p}: 12 points, not skinned, 2 blend shapes" in run("info", path).stdout


def test_info_lists_every_prim_usdskel_deforms_and_why_it_skips_one(tmp_path):
    path = _with_other_prims(tmp_path)
    stage = Usd.Stage.Open(str(path))
    dust = UsdSkel.BindingAPI(stage.GetPrimAtPath("/World/Char/Geo/Dust"))
    dust.CreateSkinningMethodAttr().Set("dualQuaternion")
    hair = UsdSkel.BindingAPI(stage.GetPrimAtPath("/World/Char/Geo/Hair"))
    shape = UsdSkel.BlendShape.Define(stage, "/World/Char/Geo/Hair/lift")
    shape.CreateOffsetsAttr([Gf.Vec3f(0, 0.1, 0)] * 15)
    hair.CreateBlendShapesAttr(["lift"])
    hair.CreateBlendShapeTargetsRel().SetTargets([shape.GetPath()])
    _mesh(stage, "/Stray")  # joint influences, but no SkelRoot above it
    stage.GetRootLayer().Save()
    info = run_json("info", path)
    by_path = {p["path"]: p for p in info["pointBased"]}
    assert set(by_path) == {"/World/Char/Geo/Hair", "/World/Char/Geo/Dust"}
    assert by_path["/World/Char/Geo/Dust"]["skinningMethod"] == "dualQuaternion"
    assert by_path["/World/Char/Geo/Hair"]["blendShapes"] == ["lift"]
    assert by_path["/World/Char/Geo/Hair"]["skeleton"] == "/World/Char/Skel"
    assert [r["path"] for r in info["rigid"]] == ["/World/Char/Geo/Knee"]
    assert info["rigid"][0]["rigid"] is True
    assert [(u["path"], "not under a SkelRoot" in u["reason"]) for u in info["unskinned"]] == [("/Stray", True)]
    text = run("info", path).stdout
    assert "point-based /World/Char/Geo/Hair: 15 points, skinned to /World/Char/Skel" in text
    assert "(dualQuaternion, 2 influences per point)" in text
    assert ", 1 blend shape\n" in text
    assert "rigid /World/Char/Geo/Knee: moved as a whole" in text
    assert "not skinned /Stray: it is not under a SkelRoot" in text
