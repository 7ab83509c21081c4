"""The Python package (`import curvenet`, built from python/ and installed into this venv by
tests/run_all.sh) against the CLI and usd-core: same points, same reports, same layer bytes."""

import json
import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel

import curvenet  # after pxr: both in one process is part of what is tested
import curvenet_cli as cli

ARM = cli.REPO / "examples" / "arm"
SHOTS = [ARM / "shot.usda", ARM / "shot_skin.usda", ARM / "shot_wire.usda", cli.ASSETS / "CesiumMan.usdz"]
WHEELS = Path(os.environ.get("CURVENET_WHEELS", cli.REPO / "target" / "wheels"))


def test_pxr_and_curvenet_share_a_process():
    stage = Usd.Stage.Open(str(ARM / "shot.usda"))
    ours = curvenet.open(ARM / "shot.usda")
    assert stage.GetPrimAtPath("/Arm/Mesh")
    assert [m["path"] for m in ours.meshes] == ["/Arm/Mesh"]


def test_stage_reports_what_info_reports():
    info = cli.run_json("info", ARM / "shot.usda")
    stage = curvenet.open(str(ARM / "shot.usda"))
    assert stage.info == info
    assert (stage.meshes, stage.skeletons, stage.curvenets) == (
        info["meshes"], info["skeletons"], info["curvenets"])
    assert stage.frames == [float(f) for f in range(1, 49)]


@pytest.mark.parametrize("path", SHOTS, ids=lambda p: p.name)
def test_evaluate_equals_the_bake_at_every_frame(path, tmp_path):
    out = tmp_path / "baked.usdc"
    report = cli.run_json("bake", path, "-o", out)
    baked = Usd.Stage.Open(str(out))
    stage = curvenet.open(path)
    assert stage.frames == [report["firstFrame"] + i for i in range(report["frames"])]
    for t in stage.frames:
        frame = stage.evaluate(t)
        assert sorted(frame) == sorted(report["prims"])
        for prim, points in frame.items():
            assert points.dtype == np.float32 and points.shape[1] == 3
            expected = np.asarray(baked.GetPrimAtPath(prim).GetAttribute("points").Get(t), np.float32)
            np.testing.assert_array_equal(points, expected, err_msg=f"{prim} at {t}")


def test_evaluate_equals_usdskel_skinning():
    path = ARM / "shot_skin.usda"
    theirs = Usd.Stage.Open(str(path))
    theirs.SetEditTarget(theirs.GetSessionLayer())
    assert UsdSkel.BakeSkinning(theirs.Traverse())
    stage = curvenet.open(path)
    points = theirs.GetPrimAtPath("/Arm/Mesh").GetAttribute("points")
    rest_stage = Usd.Stage.Open(str(path))
    rest = np.asarray(rest_stage.GetPrimAtPath("/Arm/Mesh").GetAttribute("points").Get())
    tol = 1e-5 * float(np.linalg.norm(rest.max(0) - rest.min(0)))
    moved = 0.0
    for t in stage.frames:
        ours = stage.evaluate(t)["/Arm/Mesh"]
        pixar = np.asarray(points.Get(t), np.float32)
        assert float(np.abs(ours - pixar).max()) <= tol, f"frame {t}"
        moved = max(moved, float(np.abs(ours - rest).max()))
    assert moved > 100 * tol, "the skinned points move, so the comparison means something"


def test_evaluate_arrays_own_the_evaluators_buffer():
    points = curvenet.open(ARM / "shot.usda").evaluate(24)["/Arm/Mesh"]
    # A reshaped view of the adopted Vec: one buffer, no copy.
    assert points.base is not None and points.flags["C_CONTIGUOUS"]


def test_bake_returns_the_json_report(tmp_path):
    ours = curvenet.bake(ARM / "shot.usda", tmp_path / "a.usdc", frames=(1, 5))
    theirs = cli.run_json("bake", ARM / "shot.usda", "-o", tmp_path / "b.usdc", "--frames", "1:5")
    for report in (ours, theirs):
        del report["seconds"], report["output"]
    assert ours == theirs
    assert (tmp_path / "a.usdc").read_bytes() == (tmp_path / "b.usdc").read_bytes()
    # Motion-blur samples: the same layer as `--step`.
    ours = curvenet.bake(ARM / "shot.usda", tmp_path / "c.usdc", frames=(1, 3), step=0.5)
    cli.run("bake", ARM / "shot.usda", "-o", tmp_path / "d.usdc", "--frames", "1:3", "--step", "0.5")
    assert ours["frames"] == 5
    assert (tmp_path / "c.usdc").read_bytes() == (tmp_path / "d.usdc").read_bytes()
    with pytest.raises(ValueError):
        curvenet.bake(ARM / "shot.usda", tmp_path / "e.usdc", step=0)
    # Velocities and accelerations: the same layer as `--velocities --accelerations`.
    curvenet.bake(ARM / "shot.usda", tmp_path / "v.usdc", frames=(1, 3), velocities=True, accelerations=True)
    cli.run("bake", ARM / "shot.usda", "-o", tmp_path / "w.usdc", "--frames", "1:3", "--velocities",
            "--accelerations")
    assert (tmp_path / "v.usdc").read_bytes() == (tmp_path / "w.usdc").read_bytes()
    assert Usd.Stage.Open(str(tmp_path / "v.usdc")).GetPrimAtPath("/Arm/Mesh").GetAttribute("velocities").Get(2)


def test_chunked_bake(tmp_path):
    report = curvenet.bake(ARM / "shot.usda", tmp_path / "c.usdc", frames=(1, 10), chunk=4)
    assert len(report["clips"]) == 3 and (tmp_path / "c.manifest.usda").exists()


@pytest.mark.parametrize("path", [ARM / "shot.usda", cli.REPO / "tests" / "corpus" / "curvenet_skeleton_rel_to_nothing.usda"],
                         ids=lambda p: p.name)
def test_check_returns_what_the_cli_prints(path):
    proc = cli.run("check", path, "--json", check=False)
    theirs = json.loads(proc.stdout)
    ours = curvenet.check(path)
    assert [{"prim": f.prim, "property": f.property, "code": f.code, "message": f.message}
            for f in ours] == theirs["findings"]
    assert all(f.file == theirs["file"] for f in ours)
    assert [str(f) for f in ours] == [l for l in cli.run("check", path, check=False).stdout.splitlines()
                                      if not l.endswith("no problems found")]


def test_diff_returns_what_the_cli_prints():
    a, b = ARM / "shot.usda", ARM / "shot_wire.usda"
    theirs = json.loads(cli.run("diff", a, b, "--json", check=False).stdout)
    ours = curvenet.diff(a, b)
    assert ours, "the wire shot changes the deformer"
    assert [{"curvenet": c.curvenet, "kind": c.kind, "detail": c.detail} for c in ours] == theirs
    assert curvenet.diff(a, a) == []


def test_errors_are_subclasses_naming_file_prim_property(tmp_path):
    with pytest.raises(curvenet.FileError) as e:
        curvenet.open(tmp_path / "missing.usda")
    assert e.value.file == str(tmp_path / "missing.usda") and e.value.prim is None
    not_usd = tmp_path / "notes.usda"
    not_usd.write_text("these are not USD\n")
    with pytest.raises(curvenet.FileError) as e:
        curvenet.check(not_usd)
    assert e.value.file == str(not_usd)
    bad = cli.REPO / "tests" / "corpus" / "curvenet_skeleton_rel_to_nothing.usda"
    with pytest.raises(curvenet.PropertyError) as e:
        curvenet.open(bad)
    assert (e.value.file, e.value.prim, e.value.property) == (str(bad), "/Arm/ElbowNet", "skel:skeleton")
    assert isinstance(e.value, curvenet.PrimError) and isinstance(e.value, curvenet.Error)
    # The message is the CLI's line.
    assert f"curvenet: error: {e.value}" in cli.run("bake", bad, "-o", tmp_path / "x.usdc", check=False).stderr
    with pytest.raises(curvenet.FileError):
        curvenet.diff(tmp_path / "missing.usda", ARM / "rig.usda")


# Each authoring verb, as CLI arguments (knot indices as `info --json` lists them after the
# operations before; separate's copy of knot 4 is knot 10) and as the EditSession call with the same arguments.
NET = "/Arm/Net2"
OPS = [
    (["create", "--mesh", "/Arm/Mesh"], lambda s: s.create(NET, "/Arm/Mesh")),
    (["draw", "--from", "0.6,0.25,0", "--to", "1.5,0.25,0"],
     lambda s: s.draw(NET, [((0.6, 0.25, 0), np.array([1.5, 0.25, 0]))])),
    (["split", "--spline", "0", "--at", "0.5"], lambda s: s.split(NET, 0, at=0.5)),
    (["split", "--spline", "1", "--near", "1.3,0.25,0"], lambda s: s.split(NET, 1, near=[1.3, 0.25, 0])),
    (["slide", "--knot", "4", "--by", "0,0,0.02"], lambda s: s.slide(NET, 4, by=(0, 0, 0.02))),
    (["bind", "--knots", "0,4", "--joint", "shoulder/elbow"], lambda s: s.bind(NET, [0, 4], "shoulder/elbow")),
    (["bind", "--knots", "7", "--joint", "shoulder=0.3", "--joint", "shoulder/elbow=0.7"],
     lambda s: s.bind(NET, [7], {"shoulder": 0.3, "shoulder/elbow": 0.7})),
    (["unbind", "--knots", "7"], lambda s: s.unbind(NET, [7])),
    (["bind", "--from-skin", "--knots", "7"], lambda s: s.bind_from_skin(NET, [7])),
    (["bind", "--from-skin"], lambda s: s.bind_from_skin(NET)),
    (["separate", "--knot", "4"], lambda s: s.separate(NET, 4)),
    (["merge", "--knots", "4,10"], lambda s: s.merge(NET, [4, 10])),
    (["mirror", "--normal", "0,1,0", "--point", "0,0,0"], lambda s: s.mirror(NET, normal=(0, 1, 0), point=(0, 0, 0))),
    (["set", "curvenet:envelope=0.5", "curvenet:deformer=wire"],
     lambda s: s.set(NET, {"curvenet:envelope": 0.5, "curvenet:deformer": "wire"})),
    (["delete-spline", "--spline", "0"], lambda s: s.delete_spline(NET, [0])),
    (["delete"], lambda s: s.delete(NET)),
]


def copy_arm(dest):
    shutil.copytree(ARM, dest, ignore=shutil.ignore_patterns("*_baked*"))
    return dest / "shot.usda"


def test_each_edit_writes_the_layer_the_cli_writes(tmp_path):
    a, b = copy_arm(tmp_path / "cli"), copy_arm(tmp_path / "py")
    for args, call in OPS:
        verb, rest = args[0], args[1:]
        cli.run(verb, a, NET, *rest, "--layer", a.parent / "rig_new.usda")
        session = curvenet.EditSession(b, layer=b.parent / "rig_new.usda")
        call(session)
        assert session.save()
        for name in ("rig_new.usda", "shot.usda"):
            assert (a.parent / name).read_bytes() == (b.parent / name).read_bytes(), f"{verb}: {name}"


def test_one_session_chains_edits_as_separate_cli_calls(tmp_path):
    a, b = copy_arm(tmp_path / "cli"), copy_arm(tmp_path / "py")
    session = curvenet.EditSession(b, layer=b.parent / "rig_new.usda")
    for args, call in OPS[:-1]:
        cli.run(args[0], a, NET, *args[1:], "--layer", a.parent / "rig_new.usda")
        call(session)
    assert "Net2" in session.pending_diff()
    session.save()
    assert (a.parent / "rig_new.usda").read_bytes() == (b.parent / "rig_new.usda").read_bytes()


def test_edit_session_evaluates_the_pending_state_as_the_bake_of_it_saved(tmp_path):
    shot = copy_arm(tmp_path / "arm")
    session = curvenet.EditSession(shot, layer=shot.parent / "rig_new.usda",
                                   anim_layer=shot.parent / "anim_new.usda")
    opened = curvenet.open(shot)
    before = session.evaluate(24)
    for prim, points in opened.evaluate(24).items():
        np.testing.assert_array_equal(before[prim], points, err_msg=prim)
    # A rig edit, a setting and an animator's key, none saved yet: the pending state moves.
    session.slide("/Arm/ElbowNet", 13, by=(0, 0.05, 0))
    session.set("/Arm/ElbowNet", {"curvenet:envelope": 0.75})
    session.adjust("/Arm/ElbowNet", 13, 24, translate=(0, 0.1, 0))
    pending = {t: session.evaluate(t) for t in opened.frames}
    assert not np.array_equal(pending[24]["/Arm/Mesh"], before["/Arm/Mesh"])
    assert not (shot.parent / "rig_new.usda").exists()
    session.save()
    out = tmp_path / "baked.usdc"
    report = cli.run_json("bake", shot, "-o", out)
    baked = Usd.Stage.Open(str(out))
    for t, frame in pending.items():
        assert sorted(frame) == sorted(report["prims"])
        for prim, points in frame.items():
            assert points.dtype == np.float32 and points.shape[1] == 3
            expected = np.asarray(baked.GetPrimAtPath(prim).GetAttribute("points").Get(t), np.float32)
            np.testing.assert_array_equal(points, expected, err_msg=f"{prim} at {t}")
    # After saving, the pending state is the saved one; a non-finite time is refused.
    np.testing.assert_array_equal(session.evaluate(24)["/Arm/Mesh"], pending[24]["/Arm/Mesh"])
    with pytest.raises(ValueError, match="finite time code"):
        session.evaluate(float("nan"))


def test_a_refused_setting_raises_the_cli_message_naming_the_property(tmp_path):
    shot = copy_arm(tmp_path / "arm")
    # A wire drop-off of 0 is refused once the wire deformer reads it.
    proc = cli.run("set", shot, "/Arm/ElbowNet", "curvenet:deformer=wire", "curvenet:wire:dropoffDistance=0",
                   check=False)
    assert proc.returncode == 1
    session = curvenet.EditSession(shot)
    before = session.layer_text()
    with pytest.raises(curvenet.EditError) as e:
        session.set("/Arm/ElbowNet", {"curvenet:deformer": "wire", "curvenet:wire:dropoffDistance": 0})
    assert proc.stderr.strip() == f"curvenet: error: {e.value}"
    assert "curvenet:wire:dropoffDistance" in str(e.value)
    assert session.layer_text() == before and session.pending_diff() == ""


def test_a_refused_edit_raises_the_cli_message_and_changes_nothing(tmp_path):
    shot = copy_arm(tmp_path / "arm")
    proc = cli.run("split", shot, "/Arm/ElbowNet", "--spline", "99", "--at", "0.5", check=False)
    assert proc.returncode == 1
    session = curvenet.EditSession(shot)
    before = session.layer_text()
    with pytest.raises(curvenet.EditError) as e:
        session.split("/Arm/ElbowNet", 99, at=0.5)
    assert proc.stderr.strip() == f"curvenet: error: {e.value}"
    assert e.value.prim == "/Arm/ElbowNet"
    assert session.layer_text() == before and session.pending_diff() == ""


def add_second_elbow(model):
    """Gives the arm's skeleton a second joint named `elbow`, under the wrist."""
    identity = "( (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1) )"
    lines = []
    for line in model.read_text().splitlines():
        t = line.lstrip()
        if t.startswith(("uniform matrix4d[] bindTransforms", "uniform matrix4d[] restTransforms")):
            line = f"{line[:-1]}, {identity}]"
        elif t.startswith("uniform token[] joints"):
            line = line.replace('"shoulder/elbow/wrist"]', '"shoulder/elbow/wrist", "shoulder/elbow/wrist/elbow"]')
        lines.append(line)
    model.write_text("\n".join(lines) + "\n")


def test_bind_takes_a_joints_own_name_as_the_cli_does(tmp_path):
    a, b = copy_arm(tmp_path / "cli"), copy_arm(tmp_path / "py")
    net = "/Arm/ElbowNet"
    # The wrist by its own name, in the CLI and in Python: the same layer, the full path reported.
    out = cli.run_json("bind", a, net, "--knots", "0,3", "--joint", "wrist", "--layer", a.parent / "rig.usda")
    assert out["joints"] == [["shoulder/elbow/wrist", 1.0]]
    text = cli.run("bind", a, net, "--knots", "0", "--joint", "elbow/wrist", "--layer", a.parent / "rig.usda").stdout
    assert "bound knot 0 to shoulder/elbow/wrist;" in text, text
    session = curvenet.EditSession(b, layer=b.parent / "rig.usda")
    assert session.bind(net, [0, 3], "wrist")["joints"] == [["shoulder/elbow/wrist", 1.0]]
    assert session.bind(net, [0], {"elbow/wrist": 1})["joints"] == [["shoulder/elbow/wrist", 1.0]]
    session.save()
    assert (a.parent / "rig.usda").read_bytes() == (b.parent / "rig.usda").read_bytes()
    # The search the editor shows, and what binding would take.
    assert session.find_joints(net, "wrist") == (["shoulder/elbow/wrist"], "shoulder/elbow/wrist")
    assert session.find_joints(net, "el")[0] == ["shoulder/elbow", "shoulder/elbow/wrist"]
    assert session.find_joints(net, "el")[1] is None
    # Where the create panel would put a new curvenet, and its rest pose.
    proposal = session.new_curvenet("/Arm/Mesh")
    assert (proposal["path"], proposal["restPose"], proposal["skelRoot"]) == ("/Arm/Curvenet1", "preceding", "/Arm")
    # A part of a name is no joint: refused, suggesting the joint it looks like.
    with pytest.raises(curvenet.EditError) as e:
        session.bind(net, [0], "rist")
    assert 'unknown joint "rist"; did you mean shoulder/elbow/wrist?' in str(e.value)


def test_an_ambiguous_joint_name_is_refused_with_its_candidates_as_the_cli_does(tmp_path):
    shot = copy_arm(tmp_path / "arm")
    add_second_elbow(shot.parent / "model.usda")
    proc = cli.run("bind", shot, "/Arm/ElbowNet", "--knots", "0", "--joint", "elbow", check=False)
    assert proc.returncode == 1
    session = curvenet.EditSession(shot)
    before = session.layer_text()
    with pytest.raises(curvenet.EditError) as e:
        session.bind("/Arm/ElbowNet", [0], "elbow")
    assert proc.stderr.strip() == f"curvenet: error: {e.value}"
    assert ('joint "elbow" is ambiguous: it ends the paths of shoulder/elbow, shoulder/elbow/wrist/elbow'
            in str(e.value)), e.value
    assert session.layer_text() == before
    # More of the path tells them apart.
    assert session.bind("/Arm/ElbowNet", [0], "wrist/elbow")["joints"] == [["shoulder/elbow/wrist/elbow", 1.0]]


# Animator keys, as `curvenet adjust` arguments and as EditSession.adjust with the same ones.
ADJUSTS = [
    (["--knot", "13", "--time", "1", "--translate", "0,0,0"],
     lambda s: s.adjust("/Arm/ElbowNet", 13, 1, translate=(0, 0, 0))),
    (["--knot", "13", "--time", "24", "--translate", "0,0.12,0", "--rotate", "0,0,15"],
     lambda s: s.adjust("/Arm/ElbowNet", 13, 24.0, translate=np.array([0, 0.12, 0]), rotate=[0, 0, 15])),
    (["--knot", "0", "--time", "30", "--scale", "1,1.5,1"],
     lambda s: s.adjust("/Arm/ElbowNet", 0, 30, scale=(1, 1.5, 1))),
]


def test_adjust_writes_the_animation_layer_the_cli_writes_and_the_bake_moves_the_knot(tmp_path):
    a, b = copy_arm(tmp_path / "cli"), copy_arm(tmp_path / "py")
    for args, _ in ADJUSTS:
        cli.run("adjust", a, "/Arm/ElbowNet", *args, "--anim-layer", a.parent / "anim_shot.usda")
    session = curvenet.EditSession(b, anim_layer=b.parent / "anim_shot.usda")
    assert session.anim_layer == os.fspath(b.parent / "anim_shot.usda")
    for _, call in ADJUSTS:
        call(session)
    assert "ElbowNetKnot13Adjust" in session.pending_diff()
    assert sorted(Path(p).name for p in session.save()) == ["anim_shot.usda", "shot.usda"]
    for p in sorted(a.parent.iterdir()):
        assert p.read_bytes() == (b.parent / p.name).read_bytes(), p.name
    # usd-core reads the layer: a CurvenetAdjustment per knot with the keys as time samples.
    stage = cli.open_fresh(a)
    adj = stage.GetPrimAtPath("/Arm/ElbowNetKnot13Adjust")
    assert adj.GetTypeName() == "CurvenetAdjustment"
    assert adj.GetRelationship("curvenet:adjust:curvenet").GetTargets() == ["/Arm/ElbowNet"]
    assert adj.GetAttribute("curvenet:adjust:knot").Get() == 13
    translate = adj.GetAttribute("xformOp:translate")
    assert translate.GetTimeSamples() == [1.0, 24.0]
    assert adj.GetAttribute("xformOp:rotateXYZ").Get(24) == Gf.Vec3f(0, 0, 15)
    # Knot 0 already had an adjustment? No: shot.usda has none, so it got its own prim.
    assert stage.GetPrimAtPath("/Arm/ElbowNetKnot0Adjust").GetAttribute("xformOp:scale").Get(30) == Gf.Vec3f(1, 1.5, 1)
    # The bake: knot 13 (bound to the elbow alone) moves by the key turned by the elbow's
    # skinning rotation (UsdSkel's), and not at all where the key is zero.
    shots = {}
    for name, shot in (("plain", ARM / "shot.usda"), ("keyed", a)):
        out = tmp_path / f"{name}.usda"
        cli.run("bake", shot, "-o", out, "--frames", "1:24")
        shots[name] = cli.open_fresh(out)
    points = {n: UsdGeom.Points(st.GetPrimAtPath("/Arm/ElbowNet")).GetPointsAttr() for n, st in shots.items()}
    assert points["keyed"].Get(1)[13] == points["plain"].Get(1)[13]
    query = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/Arm/Skel")))
    elbow = list(query.GetJointOrder()).index("shoulder/elbow")
    turn = query.ComputeSkinningTransforms(24)[elbow]
    want = turn.TransformDir(Gf.Vec3d(0, 0.12, 0))
    got = Gf.Vec3d(points["keyed"].Get(24)[13] - points["plain"].Get(24)[13])
    assert (got - want).GetLength() < 1e-5, (got, want)
    assert abs(want[1] - 0.12) > 0.01, "the elbow is bent at 24: the key is turned"


def test_a_refused_adjust_raises_the_cli_message_and_changes_nothing(tmp_path):
    shot = copy_arm(tmp_path / "arm")
    anim = shot.parent / "anim_shot.usda"
    # Point 4 is a tangent handle, not a knot.
    proc = cli.run("adjust", shot, "/Arm/ElbowNet", "--knot", "4", "--time", "1", "--translate", "0,0.1,0",
                   "--anim-layer", anim, check=False)
    assert proc.returncode == 1
    session = curvenet.EditSession(shot, anim_layer=anim)
    before = session.anim_layer_text()
    with pytest.raises(curvenet.EditError) as e:
        session.adjust("/Arm/ElbowNet", 4, 1, translate=(0, 0.1, 0))
    assert proc.stderr.strip() == f"curvenet: error: {e.value}"
    assert e.value.prim == "/Arm/ElbowNet" and "point 4 is not a knot" in str(e.value)
    assert session.anim_layer_text() == before and session.pending_diff() == ""
    # Without an animation layer: refused, naming how to give one.
    with pytest.raises(curvenet.EditError, match="anim_layer="):
        curvenet.EditSession(shot).adjust("/Arm/ElbowNet", 13, 1, translate=(0, 0.1, 0))
    with pytest.raises(ValueError):
        session.adjust("/Arm/ElbowNet", 13, 1, translate=(float("nan"), 0, 0))
    assert not anim.exists()


def test_console_script_runs_the_cli():
    script = Path(sys.executable).parent / "curvenet"
    proc = subprocess.run([str(script), "info", str(ARM / "shot.usda"), "--json"], capture_output=True, text=True)
    assert proc.returncode == 0 and json.loads(proc.stdout) == cli.run_json("info", ARM / "shot.usda")
    proc = subprocess.run([str(script), "bake"], capture_output=True, text=True)
    assert proc.returncode == 2 and "--output" in proc.stderr


def test_the_wheel_installs_into_a_fresh_venv(tmp_path):
    wheels = sorted(WHEELS.glob("curvenet-*.whl"))
    assert wheels, f"no wheel in {WHEELS}: tests/run_all.sh builds it"
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # Offline: the wheel and numpy's, both built or fetched by tests/run_all.sh.
    subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--no-index", "--find-links", str(WHEELS),
                    "curvenet"], check=True)
    out = subprocess.run([str(py), "-c", "import curvenet; print(curvenet.open(%r).frames[-1])" % str(ARM / "shot.usda")],
                         capture_output=True, text=True, check=True, cwd=tmp_path)
    assert out.stdout.strip() == "48.0"
    help_ = subprocess.run([str(env_dir / "bin" / "curvenet"), "--help"], capture_output=True, text=True)
    assert help_.returncode == 0 and "Usage: curvenet" in help_.stdout


def test_ctrl_c_stops_a_bake_with_keyboard_interrupt_and_writes_nothing(tmp_path):
    script = f"""
import sys, curvenet
print("baking", flush=True)
try:
    curvenet.bake({str(ARM / "shot.usda")!r}, "baked.usda", frames=(1, 48), step=0.002)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(3)
"""
    code, out, err, left = cli.interrupted([sys.executable, "-c", script], tmp_path, "baking")
    assert (code, out.strip()) == (3, "interrupted"), err
    assert left == [], left
