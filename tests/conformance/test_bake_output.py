"""What a baked layer promises a renderer and a UsdSkel-aware consumer."""

import os

import pytest
from pxr import Sdf, Usd, UsdGeom, UsdSkel

import curvenet_cli as cli
from conftest import describe, new_bake_findings

STAGES = [cli.ASSETS / "CesiumMan.usdz", cli.EXAMPLE_SHOT]


@pytest.fixture(scope="module", params=STAGES, ids=lambda p: p.name)
def baked(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("bake") / "baked.usdc"
    cli.run("bake", request.param, "-o", out)
    return request.param, out


def test_layer_sublayers_the_input_by_relative_path_and_keeps_timing(baked):
    src, out = baked
    layer = Sdf.Layer.FindOrOpen(str(out))
    assert layer.subLayerPaths[0] == os.path.relpath(src, out.parent)
    source = Usd.Stage.Open(str(src))
    assert layer.startTimeCode == source.GetStartTimeCode()
    assert layer.endTimeCode == source.GetEndTimeCode()
    assert layer.timeCodesPerSecond == source.GetTimeCodesPerSecond()


def test_every_frame_has_points_and_extent(baked):
    src, out = baked
    stage = Usd.Stage.Open(str(out))
    want = cli.frames(stage)
    layer = stage.GetRootLayer()
    for mesh in cli.meshes(stage):
        for name in ("points", "extent"):
            spec = layer.GetAttributeAtPath(mesh.GetPath().AppendProperty(name))
            assert spec is not None, f"{mesh.GetPath()}.{name} is not in the baked layer"
            assert list(layer.ListTimeSamplesForPath(spec.path)) == want
        for t in want:
            pts = UsdGeom.Mesh(mesh).GetPointsAttr().Get(t)
            lo, hi = UsdGeom.Mesh(mesh).GetExtentAttr().Get(t)
            box = UsdGeom.PointBased.ComputeExtent(pts)
            assert (lo - box[0]).GetLength() < 1e-6 and (hi - box[1]).GetLength() < 1e-6


def test_baked_meshes_are_not_skinned_again(baked):
    _, out = baked
    stage = Usd.Stage.Open(str(out))
    cache = UsdSkel.Cache()
    roots = [UsdSkel.Root(p) for p in stage.Traverse() if p.IsA(UsdSkel.Root)]
    targets = set()
    for root in roots:
        cache.Populate(root, Usd.PrimDefaultPredicate)
        for binding in cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate):
            targets |= {q.GetPrim().GetPath() for q in binding.GetSkinningTargets()}
    meshes = cli.meshes(stage)
    for mesh in meshes:
        assert mesh.GetPath() not in targets, f"UsdSkel binds {mesh.GetPath()} to a skeleton"
        query = cache.GetSkinningQuery(mesh)
        assert not (query and (query.HasJointInfluences() or query.HasBlendShapes()))
    # The strongest form: UsdSkel's own bake, run on our baked stage, leaves every point alone.
    before = {m.GetPath(): [cli.world_points(stage, m.GetPath(), t) for t in cli.frames(stage)] for m in meshes}
    stage.SetEditTarget(stage.GetSessionLayer())
    UsdSkel.BakeSkinning(stage.Traverse())
    for m in meshes:
        after = [cli.world_points(stage, m.GetPath(), t) for t in cli.frames(stage)]
        assert all(cli.max_distance(a, b) == 0 for a, b in zip(before[m.GetPath()], after))


def test_validation_reports_nothing_that_usdskels_own_bake_does_not(baked):
    src, out = baked
    new = new_bake_findings(src, Usd.Stage.Open(str(out)))
    assert not new, describe(new)


def test_requested_frames_only(tmp_path):
    out = tmp_path / "part.usda"
    cli.run("bake", cli.EXAMPLE_SHOT, "-o", out, "--frames", "5:9")
    stage = Usd.Stage.Open(str(out))
    mesh = cli.meshes(stage)[0].GetPath()
    times = stage.GetRootLayer().ListTimeSamplesForPath(mesh.AppendProperty("points"))
    assert list(times) == [5, 6, 7, 8, 9]
    assert stage.GetStartTimeCode() == 5 and stage.GetEndTimeCode() == 9


def test_written_files_follow_the_umask_and_rewrites_keep_their_mode(tmp_path):
    """Bakes and edited layers are files colleagues and render nodes read: a new one gets the mode
    any new file gets under the umask (not a temporary file's 0600), and a rewritten one — the
    shot layer `create` sublayers a new rig layer into — keeps the mode it had."""
    import shutil
    import stat

    shot_dir = tmp_path / "arm"
    shutil.copytree(cli.EXAMPLE_SHOT.parent, shot_dir)
    shot = shot_dir / "shot.usda"
    os.chmod(shot, 0o640)
    mode = lambda p: stat.S_IMODE(os.stat(p).st_mode)
    old = os.umask(0o022)
    try:
        cli.run("bake", shot, "-o", tmp_path / "baked.usdc", "--frames", "1:2")
        assert mode(tmp_path / "baked.usdc") == 0o644
        cli.run("create", shot, "/Arm/NewNet", "--mesh", "/Arm/Mesh", "--layer", shot_dir / "rig_new.usda")
        assert mode(shot_dir / "rig_new.usda") == 0o644
        assert mode(shot) == 0o640
        os.umask(0o077)
        cli.run("bake", shot, "-o", tmp_path / "private.usda", "--frames", "1:2")
        assert mode(tmp_path / "private.usda") == 0o600
    finally:
        os.umask(old)


# 23,501 samples of the arm: far more than 1.5 s of work, and the bake holds them in memory.
LONG_BAKE = ["--frames", "1:48", "--step", "0.002"]


def test_ctrl_c_stops_a_bake_between_frames_and_writes_nothing(tmp_path):
    code, _, err, left = cli.interrupted(
        [cli.binary(), "bake", cli.EXAMPLE_SHOT, "-o", tmp_path / "baked.usda", *LONG_BAKE],
        tmp_path, None)
    assert code == 130, err
    assert "bake stopped after" in err and "not written" in err, err
    assert left == [], left
