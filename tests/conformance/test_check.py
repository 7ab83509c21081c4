"""`curvenet check`: one finding per problem, naming the prim, with exit code 1; clean rigs pass."""

import json

import pytest
from pxr import Gf, Sdf, Usd, Vt

import curvenet_cli as cli

NET = "/Arm/ElbowNet"


def broken_arm(tmp_path, edit):
    stage = Usd.Stage.Open(str(cli.EXAMPLE_SHOT))
    flat = tmp_path / "arm.usda"
    stage.Flatten().Export(str(flat))
    stage = Usd.Stage.Open(str(flat))
    edit(stage)
    stage.GetRootLayer().Save()
    return flat


def run_check(path):
    proc = cli.run("check", path, "--json", check=False)
    return proc.returncode, json.loads(proc.stdout)["findings"]


def test_clean_rigs_pass():
    for path in (cli.EXAMPLE_SHOT, cli.EXAMPLE_SHOT.parent / "shot_wire.usda", cli.ASSETS / "CesiumMan.usdz"):
        code, findings = run_check(path)
        assert code == 0 and findings == [], findings


def attr(stage, name):
    return stage.GetPrimAtPath(NET).GetAttribute(name)


def move_point(i, by):
    def edit(stage):
        pts = list(attr(stage, "points").Get())
        pts[i] = pts[i] + Gf.Vec3f(*by)
        attr(stage, "points").Set(Vt.Vec3fArray(pts))
    return edit


def collapse_spline(stage):
    idx = list(attr(stage, "curvenet:splineIndices").Get())
    pts = list(attr(stage, "points").Get())
    for i in idx[4:8]:
        pts[i] = pts[idx[4]]
    attr(stage, "points").Set(Vt.Vec3fArray(pts))


def scale_weights(point, factor):
    def edit(stage):
        a = attr(stage, "primvars:skel:jointWeights")
        w = list(a.Get())
        w[2 * point] *= factor
        w[2 * point + 1] *= factor
        a.Set(w)
    return edit


def copy_net(stage):
    Sdf.CopySpec(stage.GetRootLayer(), NET, stage.GetRootLayer(), NET + "Copy")


CASES = [
    ("dangling surface", lambda s: s.GetPrimAtPath(NET).GetRelationship("curvenet:surface").SetTargets(["/Arm/Nope"]),
     "unreadable", "curvenet:surface"),
    ("index out of range", lambda s: attr(s, "curvenet:splineIndices").Set([0, 1, 2, 999]), "unreadable", "curvenet:splineIndices"),
    ("unknown joint", lambda s: s.GetPrimAtPath(NET).CreateAttribute("skel:joints", Sdf.ValueTypeNames.TokenArray).Set(["nope", "shoulder/elbow", "x"]),
     "unreadable", "skel:joints"),
    ("knot off surface", move_point(0, (0, 0.5, 0)), "knot-off-surface", "points"),
    ("zero-length spline", collapse_spline, "zero-length-spline", "curvenet:splineIndices"),
    # On a skinned mesh a knot bound to nothing stays at rest while the body moves.
    ("partly bound", scale_weights(0, 0.0), "unbound-knots", "primvars:skel:jointWeights"),
    ("weights not normalised", scale_weights(3, 0.5), "weights-not-normalized", "primvars:skel:jointWeights"),
    ("overlap", copy_net, "overlapping-curvenets", "curvenet:surface"),
    ("profile cannot bind", lambda s: attr(s, "curvenet:samplesPerSpline").Set(0), "profile-cannot-bind",
     "curvenet:samplesPerSpline"),
    ("no surface", lambda s: s.GetPrimAtPath(NET).GetRelationship("curvenet:surface").ClearTargets(True), "no-surface", "curvenet:surface"),
]


@pytest.mark.parametrize("name,edit,code,prop", CASES, ids=[c[0] for c in CASES])
def test_each_problem_is_one_finding_naming_the_prim(tmp_path, name, edit, code, prop):
    src = broken_arm(tmp_path, edit)
    exit_code, findings = run_check(src)
    assert exit_code == 1
    hits = [f for f in findings if f["code"] == code]
    assert len(hits) == 1, findings
    assert hits[0]["prim"].startswith(NET) and hits[0]["property"] == prop, hits
    text = cli.run("check", src, check=False).stdout.strip().splitlines()
    assert any(f"{NET}" in line and f"[{code}]" in line and str(src) in line for line in text), text
