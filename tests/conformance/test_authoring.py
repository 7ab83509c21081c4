"""A scripted rigging session on CesiumMan: build an arm curvenet into a rig layer with the
`curvenet` authoring commands, reopen and keep editing, bind knots to the arm joints — then check
in usd-core that the result opens, validates, skins, and left everything else alone."""

import json

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel

import curvenet_cli as cli
from conftest import validation_errors, describe

CESIUM = cli.ASSETS / "CesiumMan.usdz"
ROOT = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3"
MESH = f"{ROOT}/Cesium_Man_2"
SKEL = f"{ROOT}/Skeleton"
NET = f"{ROOT}/ArmNet"
ARM = ["Skeleton_arm_joint_L__4_", "Skeleton_arm_joint_L__3_", "Skeleton_arm_joint_L__2_"]


def joint_paths(stage):
    return list(UsdSkel.Skeleton(stage.GetPrimAtPath(SKEL)).GetJointsAttr().Get())


def arm_surface_points(stage):
    """World positions of the mesh vertices nearest above each left-arm joint (shoulder, elbow, wrist)."""
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(SKEL))
    query = UsdSkel.Cache().GetSkelQuery(skel)
    world = query.ComputeJointWorldTransforms(UsdGeom.XformCache(), True)
    names = [j.split("/")[-1] for j in joint_paths(stage)]
    pts = cli.world_points(stage, MESH, Usd.TimeCode.Default())
    out = []
    for name in ARM:
        j = world[names.index(name)].ExtractTranslation() + Gf.Vec3d(0, 0.04, 0)
        out.append(min(pts, key=lambda p: (Gf.Vec3d(p) - j).GetLength()))
    return [list(map(float, p)) for p in out]


def edit(shot, *args):
    return cli.run_json(args[0], shot, NET, *args[1:], "--layer", shot.parent / "rig.usda")


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rig")
    shot = tmp / "shot.usda"
    layer = Sdf.Layer.CreateNew(str(shot))
    layer.subLayerPaths.append(str(CESIUM))
    # What a shot layer carries, so the validators judge only the rig.
    layer.defaultPrim = "CesiumMan"
    layer.Save()
    stage = Usd.Stage.Open(layer)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    layer.Save()
    stage = cli.open_fresh(shot)
    shoulder, elbow, wrist = arm_surface_points(stage)
    strokes = tmp / "strokes.json"
    strokes.write_text(json.dumps([[shoulder, elbow]]))
    log = [cli.run_json("create", shot, NET, "--mesh", MESH, "--layer", tmp / "rig.usda")]
    log.append(edit(shot, "draw", "--strokes", strokes))
    # A new process reopens the stage and continues: the second spline merges onto the elbow knot.
    log.append(edit(shot, "draw", "--from", ",".join(map(str, elbow)), "--to", ",".join(map(str, wrist))))
    log.append(edit(shot, "split", "--spline", "1", "--at", "0.5"))
    return tmp, shot, log, (shoulder, elbow, wrist)


def knots_of(stage):
    prim = stage.GetPrimAtPath(NET)
    idx = list(prim.GetAttribute("curvenet:splineIndices").Get())
    return sorted({idx[i] for i in range(0, len(idx), 4)} | {idx[i + 3] for i in range(0, len(idx), 4)})


def test_session_builds_the_expected_topology(session):
    _, shot, log, _ = session
    assert log[1]["splines"] == 1 and log[1]["knots"] == 2
    assert log[2]["splines"] == 2 and log[2]["knots"] == 3, "the second stroke reuses the elbow knot"
    assert log[3]["splines"] == 3 and log[3]["knots"] == 4
    stage = cli.open_fresh(shot)
    prim = stage.GetPrimAtPath(NET)
    assert prim.GetTypeName() == "Curvenet"
    assert prim.GetRelationship("curvenet:surface").GetTargets() == [Sdf.Path(MESH)]
    assert len(prim.GetAttribute("curvenet:splineIndices").Get()) == 12


def test_knots_lie_on_the_surface(session):
    _, shot, _, _ = session
    stage = cli.open_fresh(shot)
    net = cli.world_points(stage, NET, Usd.TimeCode.Default())
    mesh = cli.world_points(stage, MESH, Usd.TimeCode.Default())
    diag = cli.diagonal(mesh)
    for k in knots_of(stage):
        # Nearest vertex is an upper bound of the distance to the surface.
        d = min((Gf.Vec3d(net[k]) - Gf.Vec3d(p)).GetLength() for p in mesh)
        assert d < 0.02 * diag, f"knot {k} is {d} from the mesh"


def test_binding_to_arm_joints_skins_in_usdskel(session):
    tmp, shot, _, _ = session
    stage = cli.open_fresh(shot)
    joints = joint_paths(stage)
    arm = [j for j in joints if j.split("/")[-1] in ARM]
    knots = knots_of(stage)
    rig = tmp / "rig.usda"
    cli.run_json("bind", shot, NET, "--knots", ",".join(map(str, knots[:2])), "--joint", arm[0], "--layer", rig)
    cli.run_json("bind", shot, NET, "--knots", ",".join(map(str, knots[2:])), "--joint", f"{arm[1]}=0.25",
                 "--joint", f"{arm[2]}=0.75", "--layer", rig)
    stage = cli.open_fresh(shot)
    prim = stage.GetPrimAtPath(NET)
    assert prim.HasAPI(UsdSkel.BindingAPI)
    binding = UsdSkel.BindingAPI(prim)
    assert binding.GetSkeletonRel().GetTargets() == [Sdf.Path(SKEL)]
    # UsdSkel skins the curvenet's control points like any point-based prim.
    before = cli.world_points(stage, NET, 1)
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())
    after = cli.world_points(stage, NET, 20)
    assert cli.max_distance(before, after) > 1e-4


def test_bind_takes_a_joints_own_name_and_reports_its_full_path(session):
    tmp, shot, _, _ = session
    stage = cli.open_fresh(shot)
    arm = [j for j in joint_paths(stage) if j.split("/")[-1] in ARM]
    knots = knots_of(stage)
    rig = tmp / "rig.usda"
    before = rig.read_bytes()
    # The shoulder joint by its own name: what binding it by its full path wrote before.
    out = cli.run_json("bind", shot, NET, "--knots", ",".join(map(str, knots[:2])), "--joint", ARM[0],
                       "--layer", rig)
    assert out["joints"] == [[arm[0], 1.0]], out
    assert rig.read_bytes() == before
    # And the last two components of the wrist's path, weighted, as the text report says.
    proc = cli.run("bind", shot, NET, "--knots", ",".join(map(str, knots[2:])), "--joint",
                   f"{ARM[1]}=0.25", "--joint", f"{ARM[1]}/{ARM[2]}=0.75", "--layer", rig)
    assert f"to {arm[1]}=0.25, {arm[2]}=0.75;" in proc.stdout, proc.stdout
    assert rig.read_bytes() == before, "the binding the full paths made"
    # Part of a name is not a suffix: refused, pointing at the joint it looks like.
    proc = cli.run("bind", shot, NET, "--knots", "0", "--joint", "arm_joint_L__4_", "--layer", rig, check=False)
    assert proc.returncode == 1
    assert f'unknown joint "arm_joint_L__4_"; did you mean {arm[0]}?' in proc.stderr, proc.stderr
    assert rig.read_bytes() == before


def test_everything_outside_the_curvenet_is_unchanged(session):
    _, shot, _, _ = session
    ours = cli.open_fresh(shot)
    orig = Usd.Stage.Open(str(CESIUM))
    ours_paths = {p.GetPath() for p in ours.Traverse()}
    orig_paths = {p.GetPath() for p in orig.Traverse()}
    assert ours_paths - orig_paths == {Sdf.Path(NET)}
    assert orig_paths <= ours_paths
    for prim in orig.Traverse():
        other = ours.GetPrimAtPath(prim.GetPath())
        assert other.GetTypeName() == prim.GetTypeName()
        assert other.GetAppliedSchemas() == prim.GetAppliedSchemas()
        for attr in prim.GetAttributes():
            o = other.GetAttribute(attr.GetName())
            assert o.GetTimeSamples() == attr.GetTimeSamples(), attr.GetPath()
            for t in [Usd.TimeCode.Default()] + attr.GetTimeSamples()[:3]:
                assert o.Get(t) == attr.Get(t), f"{attr.GetPath()} at {t}"
        for rel in prim.GetRelationships():
            assert other.GetRelationship(rel.GetName()).GetTargets() == rel.GetTargets()


def test_rig_layer_validates(session):
    _, shot, _, _ = session
    _, before = validation_errors(Usd.Stage.Open(str(CESIUM)))
    _, after = validation_errors(cli.open_fresh(shot))
    key = lambda e: (e.GetIdentifier(), e.GetMessage())
    new = [e for e in after if key(e) not in {key(b) for b in before}]
    assert not new, describe(new)


def test_dry_run_writes_nothing(session):
    tmp, shot, _, (_, elbow, wrist) = session
    rig = tmp / "rig.usda"
    before = rig.read_bytes()
    proc = cli.run("draw", shot, NET, "--from", ",".join(map(str, elbow)), "--to", ",".join(map(str, wrist)),
                   "--layer", rig, "--dry-run")
    assert "curvenet:splineIndices" in proc.stdout, "the dry run shows the change"
    assert rig.read_bytes() == before


@pytest.mark.parametrize("args,needle", [
    (["merge", "--knots", "0"], "at least two"),
    (["split", "--spline", "99", "--at", "0.5"], "spline 99 is out of range"),
    (["bind", "--knots", "0", "--joint", "no/such/joint"], "unknown joint"),
    (["draw", "--from", "5,5,5", "--to", "6,6,6"], "from the surface"),
    (["separate", "--knot", "1000"], "out of range"),
])
def test_bad_edits_fail_cleanly(session, args, needle):
    tmp, shot, _, _ = session
    rig = tmp / "rig.usda"
    before = rig.read_bytes()
    proc = cli.run(args[0], shot, NET, *args[1:], "--layer", rig, check=False)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and NET in lines[0], proc.stderr
    assert rig.read_bytes() == before


def test_merge_that_collapses_a_spline_is_refused(session):
    tmp, shot, _, _ = session
    stage = cli.open_fresh(shot)
    idx = list(stage.GetPrimAtPath(NET).GetAttribute("curvenet:splineIndices").Get())
    rig = tmp / "rig.usda"
    proc = cli.run("merge", shot, NET, "--knots", f"{idx[0]},{idx[3]}", "--layer", rig, check=False)
    assert proc.returncode == 1 and "collapse" in proc.stderr, proc.stderr


@pytest.fixture
def arm(tmp_path):
    for p in cli.EXAMPLE_SHOT.parent.iterdir():
        if p.is_file():
            (tmp_path / p.name).write_bytes(p.read_bytes())
    return tmp_path


def test_set_authors_settings_as_the_schema_declares_them(arm):
    shot, rig, net = arm / "shot.usda", arm / "rig.usda", "/Arm/ElbowNet"
    opened = cli.open_fresh(shot)  # kept: a prim outlives no stage
    splines = len(opened.GetPrimAtPath(net).GetAttribute("curvenet:splineIndices").Get()) // 4
    scales = [1.0] * (splines - 1) + [0.5]
    report = cli.run_json("set", shot, net, "curvenet:deformer=wire", "curvenet:order=2",
                          "curvenet:envelope=0.25", f"curvenet:wire:splineScales={json.dumps(scales)}",
                          "--layer", rig)
    assert report["set"]["curvenet:deformer"] == "wire", report
    stage = cli.open_fresh(shot)
    prim = stage.GetPrimAtPath(net)
    expect = {
        "curvenet:deformer": ("wire", Sdf.ValueTypeNames.Token, Sdf.VariabilityUniform),
        "curvenet:order": (2, Sdf.ValueTypeNames.Int, Sdf.VariabilityUniform),
        "curvenet:envelope": (0.25, Sdf.ValueTypeNames.Float, Sdf.VariabilityVarying),
        "curvenet:wire:splineScales": (scales, Sdf.ValueTypeNames.FloatArray, Sdf.VariabilityVarying),
    }
    spec = Sdf.Layer.FindOrOpen(str(rig))  # open_fresh reloaded it
    for name, (value, type_name, variability) in expect.items():
        attr = prim.GetAttribute(name)
        got = attr.Get()
        assert (list(got) if type_name == Sdf.ValueTypeNames.FloatArray else got) == value, name
        prop = spec.GetPropertyAtPath(f"{net}.{name}")
        assert prop.typeName == type_name and prop.variability == variability, name
    # The deformer now reads the wire settings: the stage bakes.
    cli.run("bake", shot, "-o", arm / "baked.usda", "--frames", "24:24")


@pytest.mark.parametrize("value,needle", [
    ("curvenet:wire:dropoffDistance=0", "curvenet:wire:dropoffDistance: is 0"),
    ("curvenet:envelope=wire", "curvenet:envelope"),
    ("curvenet:points=[1]", "not a curvenet setting"),
    ("envelope", "expected NAME=VALUE"),
])
def test_set_refuses_what_a_reader_would_refuse(arm, value, needle):
    shot, rig = arm / "shot.usda", arm / "rig.usda"
    before = rig.read_bytes()
    proc = cli.run("set", shot, "/Arm/ElbowNet", "curvenet:deformer=wire", value, "--layer", rig,
                   check=False)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert rig.read_bytes() == before
