"""`curvenet info --json` reports what usd-core sees in the same stage."""

import pytest
from pxr import Usd, UsdGeom, UsdSkel

import curvenet_cli as cli

STAGES = [cli.ASSETS / "CesiumMan.usdz", cli.ASSETS / "RiggedSimple.usdz", cli.EXAMPLE_SHOT]


@pytest.mark.parametrize("path", STAGES, ids=lambda p: p.name)
def test_info_matches_usd_core(path):
    report = cli.run_json("info", path)
    stage = Usd.Stage.Open(str(path))
    prims = list(stage.Traverse())
    meshes = {str(p.GetPath()): UsdGeom.Mesh(p) for p in prims if p.IsA(UsdGeom.Mesh)}
    assert {m["path"] for m in report["meshes"]} == set(meshes)
    for m in report["meshes"]:
        mesh = meshes[m["path"]]
        assert m["points"] == len(mesh.GetPointsAttr().Get())
        assert m["faces"] == len(mesh.GetFaceVertexCountsAttr().Get())
        skel = UsdSkel.BindingAPI(mesh.GetPrim()).GetSkeletonRel().GetTargets()
        assert m["skeleton"] == (str(skel[0]) if skel else None)
    skels = {str(p.GetPath()): UsdSkel.Skeleton(p) for p in prims if p.IsA(UsdSkel.Skeleton)}
    assert {s["path"] for s in report["skeletons"]} == set(skels)
    for s in report["skeletons"]:
        assert s["joints"] == len(skels[s["path"]].GetJointsAttr().Get())
    assert report["frameRange"] == [stage.GetStartTimeCode(), stage.GetEndTimeCode()]
    assert report["timeCodesPerSecond"] == stage.GetTimeCodesPerSecond()
    assert report["upAxis"] == UsdGeom.GetStageUpAxis(stage)


def test_info_reports_curvenets_with_schema_fallbacks():
    report = cli.run_json("info", cli.EXAMPLE_SHOT)
    (net,) = report["curvenets"]
    assert net["path"] == "/Arm/ElbowNet" and net["surface"] == "/Arm/Mesh"
    assert net["splines"] == 14 and net["knots"] == 12
    stage = Usd.Stage.Open(str(cli.EXAMPLE_SHOT))
    prim = stage.GetPrimAtPath("/Arm/ElbowNet")
    # Unauthored settings come from the schema, exactly as usd-core resolves them.
    assert net["settings"]["samplesPerSpline"] == prim.GetAttribute("curvenet:samplesPerSpline").Get()
    assert net["settings"]["basis"] == prim.GetAttribute("curvenet:basis").Get()
    assert net["settings"]["deformer"] == prim.GetAttribute("curvenet:deformer").Get()
    assert net["settings"]["wire"]["dropoffDistance"] == pytest.approx(prim.GetAttribute("curvenet:wire:dropoffDistance").Get())
    assert report["meshes"][0]["curvenets"] == ["/Arm/ElbowNet"]


def test_info_lists_adjustments():
    report = cli.run_json("info", cli.EXAMPLE_SHOT.parent / "shot_wire.usda")
    assert report["adjustments"] == [{"path": "/Arm/ElbowTopAdjust", "curvenet": "/Arm/ElbowNet", "knot": 0}]
