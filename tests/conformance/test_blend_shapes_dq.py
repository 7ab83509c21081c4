"""Blend shapes and dual-quaternion skinning: `curvenet bake` against usd-core on stages built here.

Each stage is a tube along +x (rings of points around the axis, with radial vertex normals),
skinned by a three-joint chain that bends, twists and, in some cases, stretches. Blend shapes are
dense and sparse, with normal offsets and inbetweens (negative weights among them), driven by an
animation that lists some of the prim's shapes, not others, and some the prim does not have.
Every frame is compared with usd-core: `UsdSkel.BakeSkinning` on 24 time-codes-per-second
stages, and on others `UsdSkel.BlendShapeQuery` then `UsdSkel.SkinningQuery` at each time (the
bake samples other rates at a 24 fps stride). Points agree within 1e-5 of the prim's bounding-box
diagonal, unit normals within 1e-5.
"""

import math

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

import curvenet_cli as cli

RINGS, AROUND, LENGTH, RADIUS = 13, 12, 3.0, 0.4
JOINTS = ["root", "root/mid", "root/mid/tip"]
MESH = "/Char/Tube"


def ring_of(i):
    return i // AROUND


def radial(i):
    a = 2 * math.pi * (i % AROUND) / AROUND
    return Gf.Vec3f(0, math.cos(a), math.sin(a))


def rest_points():
    return [Gf.Vec3f(LENGTH * ring_of(i) / (RINGS - 1), 0, 0) + radial(i) * RADIUS
            for i in range(RINGS * AROUND)]


def tube_topology():
    counts, indices = [], []
    for r in range(RINGS - 1):
        for k in range(AROUND):
            a, b = r * AROUND + k, r * AROUND + (k + 1) % AROUND
            counts.append(4)
            indices += [a, b, b + AROUND, a + AROUND]
    return counts, indices


def influences():
    """Three influences a point, one of them often at weight 0; a few rings' weights sum to
    0.97, which UsdSkel keeps (its DQS scales such points only when a joint stretches)."""
    idx, w = [], []
    for i in range(RINGS * AROUND):
        s = 2.0 * ring_of(i) / (RINGS - 1)  # 0 at the root, 1 at mid, 2 at the tip
        if s <= 1:
            pair = [(0, 1 - s), (1, s), (2, 0.0)]
        else:
            pair = [(1, 2 - s), (2, s - 1), (0, 0.0)]
        total = 0.97 if ring_of(i) % 4 == 1 else 1.0
        idx += [j for j, _ in pair]
        w += [x * total for _, x in pair]
    return idx, w


def quat(axis, degrees):
    q = Gf.Rotation(Gf.Vec3d(*axis), degrees).GetQuat()
    return Gf.Quatf(q.GetReal(), Gf.Vec3f(q.GetImaginary()))


def author_joint_animation(anim, frames, scale):
    anim.CreateJointsAttr(JOINTS)
    anim.CreateTranslationsAttr(Vt.Vec3fArray([(0, 0, 0), (LENGTH / 2, 0, 0), (LENGTH / 2, 0, 0)]))
    rot, scales = anim.CreateRotationsAttr(), anim.CreateScalesAttr()
    for k, t in enumerate(frames):
        u = k / max(len(frames) - 1, 1)
        twist = quat((1, 0, 0), 200 * u) * quat((0, 0, 1), 50 * u)
        rot.Set(Vt.QuatfArray([quat((0, 1, 0), 20 * u), twist, quat((1, 0, 0), -90 * u)]), t)
        s = (1, 1 + 0.4 * u, 1 - 0.3 * u) if scale else (1, 1, 1)
        tip = (1 + 0.25 * u,) * 3 if scale else (1, 1, 1)
        scales.Set(Vt.Vec3hArray([(1, 1, 1), s, tip]), t)


# The prim's shapes, in its skel:blendShapes order, and the animation's own list: "extra" drives
# no shape of the prim, and "absent" is not animated (weight 0).
PRIM_SHAPES = ["bulge", "dent", "flare", "absent"]
ANIM_SHAPES = ["flare", "extra", "bulge", "dent"]


def weights_at(u):
    """Animation weights (ANIM_SHAPES order) a fraction u through the shot: outside [0, 1] at
    times, so shapes extrapolate and inbetweens (at -0.5 and 0.5) are passed through."""
    return [-1.0 + 3.0 * u, 0.7, 1.3 * u, -0.4 + 1.4 * u]


def author_blend_shapes(stage, mesh, normal_offsets):
    n = RINGS * AROUND
    mid = RINGS // 2
    binding = UsdSkel.BindingAPI(mesh)
    binding.CreateBlendShapesAttr(PRIM_SHAPES)
    paths = [mesh.GetPath().AppendChild(name.capitalize()) for name in PRIM_SHAPES]
    binding.CreateBlendShapeTargetsRel().SetTargets(paths)
    bulge = UsdSkel.BlendShape.Define(stage, paths[0])  # dense
    bulge.CreateOffsetsAttr([radial(i) * 0.15 * math.exp(-((ring_of(i) - mid) / 2.0) ** 2)
                             for i in range(n)])
    dent = UsdSkel.BlendShape.Define(stage, paths[1])  # sparse: one ring and a line along the top
    chosen = sorted({*range(mid * AROUND, (mid + 1) * AROUND), *range(0, n, AROUND)})
    dent.CreatePointIndicesAttr(chosen)
    dent.CreateOffsetsAttr([radial(i) * -0.1 + Gf.Vec3f(0.02, 0, 0) for i in chosen])
    flare = UsdSkel.BlendShape.Define(stage, paths[2])  # sparse, with inbetweens
    tip = list(range((RINGS - 2) * AROUND, n))
    flare.CreatePointIndicesAttr(tip)
    flare.CreateOffsetsAttr([radial(i) * 0.3 for i in tip])
    half = flare.CreateInbetween("half")
    half.SetWeight(0.5)
    half.SetOffsets(Vt.Vec3fArray([radial(i) * 0.25 + Gf.Vec3f(0, 0.05, 0) for i in tip]))
    neg = flare.CreateInbetween("negative")
    neg.SetWeight(-0.5)
    neg.SetOffsets(Vt.Vec3fArray([radial(i) * -0.1 + Gf.Vec3f(0.1, 0, 0) for i in tip]))
    absent = UsdSkel.BlendShape.Define(stage, paths[3])
    absent.CreateOffsetsAttr([Gf.Vec3f(0, 1, 0)] * n)
    if normal_offsets:
        dent.CreateNormalOffsetsAttr([Gf.Vec3f(0.3, 0, 0)] * len(chosen))
        bulge.CreateNormalOffsetsAttr([Gf.Vec3f(0.2 * (i % 3), 0, 0.1) for i in range(n)])
        neg.CreateNormalOffsetsAttr(Vt.Vec3fArray([Gf.Vec3f(-0.4, 0.1, 0)] * len(tip)))


def build(path, method="classicLinear", scale=False, shapes=True, normal_offsets=False,
          normals=True, tcps=24, frames=range(1, 11), joints=True, method_on_root=False,
          jointless=False):
    """Author the tube character at `path`; return its frames.

    `jointless` lays it out as Pixar's blend-shape bake tests do (testUsdSkelBakeSkinning's
    blendshapes.usda): a Skeleton with no joints and no transforms, there only to carry a
    SkelAnimation (its child) of blend-shape weights, bound from the SkelRoot; the mesh applies
    SkelBindingAPI with blend shapes but no influences and no geomBindTransform."""
    joints = joints and not jointless
    frames = list(frames)
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(tcps)
    stage.SetFramesPerSecond(tcps)
    stage.SetStartTimeCode(frames[0])
    stage.SetEndTimeCode(frames[-1])
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    root = UsdSkel.Root.Define(stage, "/Char")
    root.AddTranslateOp().Set(Gf.Vec3d(0.5, -1, 2))
    stage.SetDefaultPrim(root.GetPrim())
    skel = UsdSkel.Skeleton.Define(stage, "/Char/Skel")
    if not jointless:
        skel.CreateJointsAttr(JOINTS)
        step = Gf.Matrix4d().SetTranslate(Gf.Vec3d(LENGTH / 2, 0, 0))
        skel.CreateBindTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(1), step, step * step]))
        skel.CreateRestTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(1), step, step]))
    anim = UsdSkel.Animation.Define(stage, "/Char/Skel/Anim" if jointless else "/Char/Anim")
    if joints:
        author_joint_animation(anim, frames, scale)
    if shapes:
        anim.CreateBlendShapesAttr(ANIM_SHAPES)
        weights = anim.CreateBlendShapeWeightsAttr()
        for k, t in enumerate(frames):
            weights.Set(Vt.FloatArray(weights_at(k / max(len(frames) - 1, 1))), t)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])

    mesh = UsdGeom.Mesh.Define(stage, MESH)
    mesh.AddTranslateOp().Set(Gf.Vec3d(0, 0.25, 0))  # the mesh sits off the skeleton's space
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    counts, indices = tube_topology()
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(indices)
    pts = rest_points()
    mesh.CreatePointsAttr(pts)
    mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(pts))
    if normals:
        mesh.CreateNormalsAttr([radial(i) for i in range(len(pts))])
        mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    if jointless:
        UsdSkel.BindingAPI.Apply(root.GetPrim()).CreateSkeletonRel().SetTargets([skel.GetPath()])
    else:
        binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
        # Where the mesh sits in the skeleton's space at bind time.
        binding.CreateGeomBindTransformAttr(Gf.Matrix4d().SetTranslate(Gf.Vec3d(0, 0.25, 0)))
    if joints:
        idx, w = influences()
        binding.CreateJointIndicesPrimvar(False, 3).Set(idx)
        binding.CreateJointWeightsPrimvar(False, 3).Set(w)
    if method_on_root:
        UsdSkel.BindingAPI.Apply(root.GetPrim()).CreateSkinningMethodAttr(method)
    elif method:
        binding.CreateSkinningMethodAttr(method)
    if shapes:
        author_blend_shapes(stage, mesh.GetPrim(), normal_offsets)
    stage.GetRootLayer().Save()
    return frames


def bake_theirs(path):
    """UsdSkel.BakeSkinning of the stage into its session layer."""
    stage = Usd.Stage.Open(str(path))
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())
    return points_and_normals(stage)


def query_theirs(path):
    """usd-core's blend shapes then skinning, time by time, taken into the mesh's space as a
    bake stores them."""
    stage = Usd.Stage.Open(str(path))
    root = UsdSkel.Root(stage.GetPrimAtPath("/Char"))
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    prim = stage.GetPrimAtPath(MESH)
    mesh = UsdGeom.Mesh(prim)
    skinning = cache.GetSkinningQuery(prim)
    skel = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/Char/Skel")))
    shapes = UsdSkel.BlendShapeQuery(UsdSkel.BindingAPI(prim))
    indices = shapes.ComputeBlendShapePointIndices()
    offsets = shapes.ComputeSubShapePointOffsets()
    # usd-core's Python has no ComputeSubShapeNormalOffsets: each sub-shape's normal offsets are
    # its inbetween's, else its shape's (the rest sub-shapes never get a weight).
    normal_offsets = []
    for i in range(shapes.GetNumSubShapes()):
        inbetween = shapes.GetInbetween(i)
        attr = (inbetween.GetNormalOffsetsAttr() if inbetween
                else shapes.GetBlendShape(shapes.GetBlendShapeIndex(i)).GetNormalOffsetsAttr())
        normal_offsets.append((attr.Get() if attr else None) or Vt.Vec3fArray())

    def at(t, stage=stage):  # the stage must outlive its prims
        points, normals = mesh.GetPointsAttr().Get(t), mesh.GetNormalsAttr().Get(t)
        weights = skinning.GetBlendShapeMapper().Remap(skel.GetAnimQuery().ComputeBlendShapeWeights(t))
        sub_weights, shape_index, sub_index = shapes.ComputeSubShapeWeights(weights)
        assert shapes.ComputeDeformedPoints(sub_weights, shape_index, sub_index, indices, offsets, points)
        for w, b, s in zip(sub_weights, shape_index, sub_index):
            if len(normal_offsets[s]):
                assert UsdSkel.ApplyBlendShape(w, normal_offsets[s], indices[b], normals)
        normals = Vt.Vec3fArray([n.GetNormalized() for n in normals])
        xforms = skel.ComputeSkinningTransforms(t)
        assert skinning.ComputeSkinnedPoints(xforms, points, t)
        # SkinningQuery.ComputeSkinnedNormals, which usd-core's Python lacks.
        joint_idx, joint_w = skinning.ComputeVaryingJointInfluences(len(normals), t)
        normal_xforms = Vt.Matrix3dArray(
            [x.ExtractRotationMatrix().GetInverse().GetTranspose() for x in xforms])
        bind = skinning.GetGeomBindTransform(t).ExtractRotationMatrix().GetInverse().GetTranspose()
        assert UsdSkel.SkinNormals(skinning.GetSkinningMethod(), bind, normal_xforms, joint_idx,
                                   joint_w, skinning.GetNumInfluencesPerComponent(), normals)
        cache_t = UsdGeom.XformCache(t)
        to_prim = (cache_t.GetLocalToWorldTransform(skel.GetPrim())
                   * cache_t.GetLocalToWorldTransform(prim).GetInverse())
        normal_xf = to_prim.ExtractRotationMatrix().GetInverse().GetTranspose()
        return [to_prim.Transform(p) for p in points], [Gf.Vec3d(n) * normal_xf for n in normals]
    return at


def bake_ours(path, tmp_path):
    out = tmp_path / "ours.usdc"
    report = cli.run_json("bake", path, "-o", out)
    return report, points_and_normals(Usd.Stage.Open(str(out)))


def points_and_normals(stage):
    """The tube's points and normals at a time (the function keeps the stage alive)."""
    def at(t):
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath(MESH))
        return mesh.GetPointsAttr().Get(t), mesh.GetNormalsAttr().Get(t)
    return at


def unit(v):
    v = Gf.Vec3d(v)
    return v / v.GetLength()


def compare(ours, theirs, frames, normals=True):
    """The largest point error (in diagonals) and normal error over every frame."""
    diag = cli.diagonal([Gf.Vec3d(p) for p in rest_points()])
    worst_p = worst_n = 0.0
    for t in frames:
        (op, on), (tp, tn) = ours(t), theirs(t)
        assert op is not None and len(op) == len(tp), f"no baked points at {t}"
        worst_p = max(worst_p, cli.max_distance([Gf.Vec3d(p) for p in op],
                                                [Gf.Vec3d(p) for p in tp]) / diag)
        if normals:
            assert on is not None and len(on) == len(tn), f"no baked normals at {t}"
            worst_n = max(worst_n, cli.max_distance([unit(n) for n in on], [unit(n) for n in tn]))
    return worst_p, worst_n


CASES = {
    # name: (build options, what else it proves)
    "dense_and_sparse": dict(),
    "normal_offsets": dict(normal_offsets=True),
    "dq_scale": dict(method="dualQuaternion", scale=True, shapes=False),
    "dq_no_scale": dict(method="dualQuaternion", shapes=False),
    "dq_with_shapes": dict(method="dualQuaternion", scale=True, normal_offsets=True),
    "dq_inherited_from_root": dict(method="dualQuaternion", method_on_root=True),
    "shapes_only_no_joints": dict(joints=False, normal_offsets=True),
    "no_normals": dict(method="dualQuaternion", normals=False),
    # The two layouts of Pixar's testUsdSkelBakeSkinning blendshapes.usda and
    # blendshapesWithNormals.usda: a Skeleton without joints carrying the weights.
    "jointless_skeleton": dict(jointless=True, method=None, normals=False),
    "jointless_skeleton_with_normals": dict(jointless=True, method=None, normal_offsets=True),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bake_matches_usdskel_bake_at_every_frame(case, tmp_path):
    opts = CASES[case]
    path = tmp_path / "char.usda"
    frames = build(path, **opts)
    report, ours = bake_ours(path, tmp_path)
    assert report["warnings"] == [], report["warnings"]
    p, n = compare(ours, bake_theirs(path), frames, normals=opts.get("normals", True))
    assert p <= 1e-5, f"points differ by {p} of the diagonal"
    assert n <= 1e-5, f"normals differ by {n}"


def test_37_tcps_matches_usdskel_queries_at_every_time_code(tmp_path):
    """DQ skinning with stretch and blend shapes on a stage at 37 time codes per second."""
    path = tmp_path / "char37.usda"
    frames = build(path, method="dualQuaternion", scale=True, normal_offsets=True, tcps=37,
                   frames=range(0, 38))
    report, ours = bake_ours(path, tmp_path)
    assert report["frames"] == len(frames)
    p, n = compare(ours, query_theirs(path), frames)
    assert p <= 1e-5, f"points differ by {p} of the diagonal"
    assert n <= 1e-5, f"normals differ by {n}"


def test_the_cases_exercise_what_they_claim(tmp_path):
    """Guards the parity tests: blend shapes move points, dual quaternions differ from linear
    blending on this rig, and the tube is posed (so no test compares two rest poses)."""
    def baked(**opts):
        path = tmp_path / f"c{len(list(tmp_path.iterdir()))}.usda"
        frames = build(path, **opts)
        return bake_theirs(path), frames[-1]
    diag = cli.diagonal([Gf.Vec3d(p) for p in rest_points()])

    def gap(a, b, t):
        return cli.max_distance([Gf.Vec3d(p) for p in a(t)[0]], [Gf.Vec3d(p) for p in b(t)[0]]) / diag
    (with_shapes, t), (without, _) = baked(), baked(shapes=False)
    assert gap(with_shapes, without, t) > 0.02
    (dq, _), (lbs, _) = baked(method="dualQuaternion", shapes=False), baked(shapes=False)
    assert gap(dq, lbs, t) > 0.02
    rest = rest_points()
    assert cli.max_distance([Gf.Vec3d(p) for p in lbs(t)[0]], [Gf.Vec3d(p) for p in rest]) > 0.2 * diag


def test_a_jointless_skeleton_bakes_points_and_normals_every_frame(tmp_path):
    """Guards the jointless cases above: usd-core's bake moves the points (so the parity is not
    between two rest poses), and ours samples points and normals at every frame, as it does."""
    path = tmp_path / "jointless.usda"
    frames = build(path, jointless=True, method=None, normal_offsets=True)
    theirs = bake_theirs(path)
    diag = cli.diagonal([Gf.Vec3d(p) for p in rest_points()])
    moved = cli.max_distance([Gf.Vec3d(p) for p in theirs(frames[-1])[0]],
                             [Gf.Vec3d(p) for p in rest_points()])
    assert moved > 0.02 * diag
    out = tmp_path / "ours.usda"
    cli.run("bake", path, "-o", out)
    stage = Usd.Stage.Open(str(out))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(MESH))
    assert mesh.GetPointsAttr().GetTimeSamples() == frames
    assert mesh.GetNormalsAttr().GetTimeSamples() == frames
    # Every command that reads the rig takes it: check finds nothing, info lists the skeleton.
    assert cli.run("check", path).returncode == 0
    assert "skeleton /Char/Skel: 0 joints, animated by /Char/Skel/Anim" in cli.run("info", path).stdout


def bake_error(path, tmp_path):
    proc = cli.run("bake", path, "-o", tmp_path / "out.usdc", check=False)
    assert proc.returncode != 0
    return proc.stderr.strip()


def test_an_unknown_skinning_method_is_refused_naming_the_property(tmp_path):
    path = tmp_path / "bad.usda"
    build(path, method="quadratic", shapes=False)
    err = bake_error(path, tmp_path)
    assert "primvars:skel:skinningMethod" in err and "quadratic" in err and MESH in err, err
    assert len(err.splitlines()) == 1, err


@pytest.mark.parametrize("spoil, names", [
    (lambda s: UsdSkel.BindingAPI(s.GetPrimAtPath(MESH)).GetBlendShapesAttr().Set(PRIM_SHAPES[:3]),
     ["skel:blendShapes", "3", "4"]),
    (lambda s: s.GetPrimAtPath(f"{MESH}/Dent").SetActive(False), ["skel:blendShapeTargets", "inactive"]),
    (lambda s: s.GetPrimAtPath(f"{MESH}/Dent").GetAttribute("pointIndices").Set(Vt.IntArray([0, 9999])),
     ["pointIndices", "9999"]),
    (lambda s: s.GetPrimAtPath(f"{MESH}/Bulge").GetAttribute("offsets").Set(Vt.Vec3fArray(5)),
     ["offsets", "5"]),
    (lambda s: s.GetPrimAtPath("/Char/Anim").GetAttribute("blendShapeWeights").Set(Vt.FloatArray([1, 2]), 3),
     ["blendShapeWeights", "time 3"]),
], ids=["names-vs-targets", "inactive-target", "index-out-of-range", "offset-count", "weight-count"])
def test_blend_shapes_usdskel_would_apply_wrongly_are_refused(spoil, names, tmp_path):
    path = tmp_path / "bad.usda"
    build(path)
    stage = Usd.Stage.Open(str(path))
    spoil(stage)
    stage.GetRootLayer().Save()
    err = bake_error(path, tmp_path)
    assert all(n in err for n in names), err
    assert len(err.splitlines()) == 1, err


# --- The profile deformer on blend-shaped, dual-quaternion-skinned input -----------------------

ARM_MESH, ARM_ANIM, ARM_NET = "/Arm/Mesh", "/Arm/Anim", "/Arm/ElbowNet"


def shaped_arm(path, envelope=None):
    """The example arm's shot with dual-quaternion skinning (authored on the SkelRoot, so the
    mesh and the curvenet inherit it) and two blend shapes on its mesh (a dense swell and a
    sparse pinch near the wrist) animated over the shot; `envelope` overrides the elbow
    curvenet's."""
    layer = Sdf.Layer.CreateNew(str(path))
    layer.subLayerPaths.append(str(cli.EXAMPLE_SHOT))
    # The shot's range, which UsdSkel.BakeSkinning takes from the root layer.
    shot = Sdf.Layer.FindOrOpen(str(cli.EXAMPLE_SHOT))
    layer.startTimeCode, layer.endTimeCode = shot.startTimeCode, shot.endTimeCode
    layer.timeCodesPerSecond = layer.framesPerSecond = shot.timeCodesPerSecond
    layer.Save()
    stage = Usd.Stage.Open(layer)
    mesh = stage.GetPrimAtPath(ARM_MESH)
    pts = UsdGeom.Mesh(mesh).GetPointsAttr().Get()
    UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath("/Arm")).CreateSkinningMethodAttr("dualQuaternion")
    binding = UsdSkel.BindingAPI(mesh)
    binding.CreateBlendShapesAttr(["swell", "pinch"])
    binding.CreateBlendShapeTargetsRel().SetTargets([f"{ARM_MESH}/Swell", f"{ARM_MESH}/Pinch"])
    swell = UsdSkel.BlendShape.Define(stage, f"{ARM_MESH}/Swell")
    swell.CreateOffsetsAttr([Gf.Vec3f(0, p[1], p[2]) * 0.3 for p in pts])
    near_wrist = [i for i, p in enumerate(pts) if p[0] > 2.6]
    pinch = UsdSkel.BlendShape.Define(stage, f"{ARM_MESH}/Pinch")
    pinch.CreatePointIndicesAttr(near_wrist)
    pinch.CreateOffsetsAttr([Gf.Vec3f(0, pts[i][1], pts[i][2]) * -0.4 for i in near_wrist])
    anim = UsdSkel.Animation(stage.GetPrimAtPath(ARM_ANIM))
    anim.CreateBlendShapesAttr(["pinch", "swell"])
    w = anim.CreateBlendShapeWeightsAttr()
    w.Set(Vt.FloatArray([0, 0]), 1)
    w.Set(Vt.FloatArray([1, 0.8]), 48)
    if envelope is not None:
        stage.OverridePrim(ARM_NET).CreateAttribute("curvenet:envelope", Sdf.ValueTypeNames.Float).Set(envelope)
    layer.Save()
    return path


def test_profile_deformer_bakes_on_blend_shaped_dq_skinned_mesh(tmp_path):
    frames = range(1, 49)
    skin_only = shaped_arm(tmp_path / "skin.usda", envelope=0.0)
    profiled = shaped_arm(tmp_path / "profile.usda")
    theirs = bake_theirs_at(skin_only, ARM_MESH)
    diag = cli.diagonal([Gf.Vec3d(p) for p in theirs(1)])
    at_zero = baked_points(skin_only, tmp_path / "zero.usdc", ARM_MESH)
    ours = baked_points(profiled, tmp_path / "profile.usdc", ARM_MESH)
    deformed = 0.0
    for t in frames:
        skinned = [Gf.Vec3d(p) for p in theirs(t)]
        # At envelope 0 the curvenet does nothing: UsdSkel's blend shapes and DQ skinning.
        assert cli.max_distance(at_zero(t), skinned) <= 1e-5 * diag, f"frame {t}"
        pts = ours(t)
        assert all(math.isfinite(c) for p in pts for c in p), f"frame {t}"
        deformed = max(deformed, cli.max_distance(pts, skinned) / diag)
    assert deformed > 1e-4, "the profile deformer acts on the blend-shaped, DQ-skinned arm"


def bake_theirs_at(path, prim):
    stage = Usd.Stage.Open(str(path))
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())
    return lambda t: UsdGeom.PointBased(stage.GetPrimAtPath(prim)).GetPointsAttr().Get(t)


def baked_points(path, out, prim):
    report = cli.run_json("bake", path, "-o", out)
    assert report["warnings"] == [], report["warnings"]
    stage = Usd.Stage.Open(str(out))
    return lambda t: [Gf.Vec3d(p) for p in UsdGeom.PointBased(stage.GetPrimAtPath(prim)).GetPointsAttr().Get(t)]
