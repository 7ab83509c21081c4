"""A character asset opens as it is and is never rewritten: editing CesiumMan.usdz (and a .usdc
asset) with `--layer rig.usda` leaves the asset's bytes alone and writes a stage file beside the
layer, `<layer stem>.stage.usda`, that sublayers the edits over the asset. usd-core opens that
stage file and finds the curvenet and the asset's mesh, timed as the asset is."""

import hashlib
import shutil

from pxr import Sdf, Usd, UsdGeom

import curvenet_cli as cli

CESIUM = cli.ASSETS / "CesiumMan.usdz"
ROOT = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3"
MESH = f"{ROOT}/Cesium_Man_2"
NET = f"{ROOT}/LegNet"


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def a_face_diagonal(stage):
    """Two world-space corners of one face of the mesh (a stroke that lies on it)."""
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(MESH))
    counts = mesh.GetFaceVertexCountsAttr().Get()
    indices = mesh.GetFaceVertexIndicesAttr().Get()
    face = len(counts) // 2
    start = sum(counts[:face])
    pts = cli.world_points(stage, MESH, Usd.TimeCode.Default())
    a, b = pts[indices[start]], pts[indices[start + 2]]
    return ",".join(map(str, a)), ",".join(map(str, b))


def test_editing_a_usdz_writes_a_stage_file_that_usd_core_composes(tmp_path):
    asset = tmp_path / "asset" / "CesiumMan.usdz"
    asset.parent.mkdir()
    shutil.copy(CESIUM, asset)
    before = digest(asset)
    rig = tmp_path / "rig" / "rig.usda"
    rig.parent.mkdir()
    stage_file = rig.parent / "rig.stage.usda"

    created = cli.run_json("create", asset, NET, "--mesh", MESH, "--layer", rig)
    assert created["stage"] == str(stage_file), created
    assert str(stage_file) in created["written"], created
    frm, to = a_face_diagonal(Usd.Stage.Open(str(asset)))
    # A second process continues through the stage file the first one wrote.
    drawn = cli.run_json("draw", asset, NET, "--from", frm, "--to", to, "--layer", rig)
    assert drawn["splines"] == 1, drawn
    assert drawn["written"] == [str(rig.resolve())], "the stage file is there already"
    assert digest(asset) == before, "the asset is never rewritten"

    stage = cli.open_fresh(stage_file)
    root = stage.GetRootLayer()
    subs = [root.ComputeAbsolutePath(p) for p in root.subLayerPaths]
    assert subs == [str(rig), str(asset)], list(root.subLayerPaths)
    net = stage.GetPrimAtPath(NET)
    assert net and net.GetTypeName() == "Curvenet"
    assert len(UsdGeom.Points(net).GetPointsAttr().Get()) == 4
    assert net.GetRelationship("curvenet:surface").GetTargets() == [Sdf.Path(MESH)]
    alone = Usd.Stage.Open(str(asset))
    mesh = stage.GetPrimAtPath(MESH)
    assert mesh.IsA(UsdGeom.Mesh)
    assert len(UsdGeom.Mesh(mesh).GetPointsAttr().Get()) == \
        len(UsdGeom.Mesh(alone.GetPrimAtPath(MESH)).GetPointsAttr().Get())
    for get in ("GetTimeCodesPerSecond", "GetStartTimeCode", "GetEndTimeCode"):
        assert getattr(stage, get)() == getattr(alone, get)(), get
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.GetStageUpAxis(alone)
    assert stage.GetDefaultPrim().GetPath() == alone.GetDefaultPrim().GetPath()


def test_a_usdz_is_refused_only_as_the_edit_layer(tmp_path):
    asset = tmp_path / "CesiumMan.usdz"
    shutil.copy(CESIUM, asset)
    before = digest(asset)
    proc = cli.run("create", asset, NET, "--mesh", MESH, check=False)
    assert proc.returncode == 1
    assert "--layer" in proc.stderr and "cannot be edited in place" in proc.stderr, proc.stderr
    proc = cli.run("create", asset, NET, "--mesh", MESH, "--layer", tmp_path / "rig.usdz", check=False)
    assert proc.returncode == 1 and "a .usdz cannot be edited in place" in proc.stderr, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["CesiumMan.usdz"]
    assert digest(asset) == before


def test_editing_a_usdc_asset_leaves_it_alone(tmp_path):
    for p in cli.EXAMPLE_SHOT.parent.glob("*.usda"):
        shutil.copy(p, tmp_path / p.name)
    asset = tmp_path / "shot.usdc"
    assert Sdf.Layer.FindOrOpen(str(tmp_path / "shot.usda")).Export(str(asset))
    before = digest(asset)
    rig = tmp_path / "rig_fix.usda"
    out = cli.run_json("slide", asset, "/Arm/ElbowNet", "--knot", "0", "--by", "0.05,0,0",
                       "--layer", rig)
    stage_file = tmp_path / "rig_fix.stage.usda"
    assert out["written"] == [str(rig), str(stage_file)], out
    assert digest(asset) == before
    text = cli.run("slide", asset, "/Arm/ElbowNet", "--knot", "0", "--by", "0.01,0,0",
                   "--layer", rig).stdout
    assert f"open {stage_file} to see {asset}" in text, text
    edited, alone = cli.open_fresh(stage_file), Usd.Stage.Open(str(asset))
    moved = UsdGeom.Points(edited.GetPrimAtPath("/Arm/ElbowNet")).GetPointsAttr().Get()[0]
    orig = UsdGeom.Points(alone.GetPrimAtPath("/Arm/ElbowNet")).GetPointsAttr().Get()[0]
    assert (moved - orig).GetLength() > 0.03, (moved, orig)
    assert digest(asset) == before
