"""The wire deformer through `curvenet bake`: the arm example's wire shot, and a small wire rig
authored on CesiumMan's arm with the authoring commands."""

import json
import math

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom

import curvenet_cli as cli
from test_authoring import ARM, MESH, ROOT, arm_surface_points, joint_paths

WIRE_SHOT = cli.EXAMPLE_SHOT.parent / "shot_wire.usda"


def points(stage, path, t):
    return [Gf.Vec3d(p) for p in stage.GetPrimAtPath(path).GetAttribute("points").Get(t)]


@pytest.fixture(scope="module")
def arm_bakes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wire")
    cli.run("bake", cli.SKIN_SHOT, "-o", tmp / "skin.usdc")
    cli.run("bake", WIRE_SHOT, "-o", tmp / "wire.usdc")
    return Usd.Stage.Open(str(tmp / "skin.usdc")), Usd.Stage.Open(str(tmp / "wire.usdc"))


def test_no_adjustment_means_no_change(arm_bakes):
    skin, wire = arm_bakes
    # The adjustment is zero at the first and last frames: wire = base, so the skin is untouched.
    for t in (1, 48):
        assert cli.max_distance(points(skin, "/Arm/Mesh", t), points(wire, "/Arm/Mesh", t)) < 1e-6


def bezier_samples(pool, indices, n=64):
    """Points along every cubic spline of a curvenet."""
    out = []
    for s in range(0, len(indices), 4):
        p0, p1, p2, p3 = (pool[i] for i in indices[s:s + 4])
        for k in range(n + 1):
            u = k / n
            out.append(p0 * (1 - u) ** 3 + p1 * 3 * u * (1 - u) ** 2 + p2 * 3 * u * u * (1 - u) + p3 * u ** 3)
    return out


def test_adjustment_bulges_the_elbow_within_reach(arm_bakes):
    skin, wire = arm_bakes
    a, b = points(skin, "/Arm/Mesh", 24), points(wire, "/Arm/Mesh", 24)
    moved = [(p - q).GetLength() for p, q in zip(a, b)]
    # The knot is lifted by 0.12: the point under it follows fully, none moves further.
    assert 0.11 < max(moved) <= 0.12 + 1e-5
    # Skinned wires at frame 24: points beyond the drop-off (0.35) of every spline do not move.
    net = points(wire, "/Arm/ElbowNet", 24)
    base = points(skin, "/Arm/ElbowNet", 24)
    shot = Usd.Stage.Open(str(WIRE_SHOT))
    idx = list(shot.GetPrimAtPath("/Arm/ElbowNet").GetAttribute("curvenet:splineIndices").Get())
    samples = bezier_samples(base, idx)
    far = [i for i, p in enumerate(a) if min((p - s).GetLength() for s in samples) > 0.35 + 0.01]
    assert far, "some points are out of reach"
    assert max(moved[i] for i in far) < 1e-6
    # The baked guide shows the adjusted knot.
    assert (net[0] - base[0]).GetLength() == pytest.approx(0.12, abs=1e-4)


def test_cesium_man_arm_wire_rig_bakes_every_frame(tmp_path):
    shot = tmp_path / "shot.usda"
    layer = Sdf.Layer.CreateNew(str(shot))
    layer.subLayerPaths.append(str(cli.ASSETS / "CesiumMan.usdz"))
    layer.Save()
    stage = Usd.Stage.Open(str(shot))
    shoulder, elbow, wrist = arm_surface_points(stage)
    net = f"{ROOT}/ArmWire"
    rig = tmp_path / "rig.usda"
    common = ["--layer", rig, "--json"]
    cli.run("create", shot, net, "--mesh", MESH, "--deformer", "wire", *common)
    strokes = tmp_path / "s.json"
    strokes.write_text(json.dumps([[shoulder, elbow], [elbow, wrist]]))
    report = json.loads(cli.run("draw", shot, net, "--strokes", strokes, *common).stdout)
    assert report["knots"] == 3
    knots = json.loads(cli.run("info", shot, "--json").stdout)
    (info,) = [c for c in knots["curvenets"] if c["path"] == net]
    arm = [j for j in joint_paths(stage) if j.split("/")[-1] in ARM]
    for k, joint in zip(info["knotIndices"], arm):
        cli.run("bind", shot, net, "--knots", str(k), "--joint", joint, *common)
    # The animator lifts the elbow knot in the shot layer.
    stage = cli.open_fresh(shot)
    elbow_knot = info["knotIndices"][1]
    adj = stage.DefinePrim(f"{ROOT}/ElbowAdjust", "CurvenetAdjustment")
    adj.CreateRelationship("curvenet:adjust:curvenet").SetTargets([Sdf.Path(net)])
    adj.CreateAttribute("curvenet:adjust:knot", Sdf.ValueTypeNames.Int).Set(elbow_knot)
    op = UsdGeom.Xformable(adj).AddTranslateOp()
    op.Set(Gf.Vec3d(0, 0, 0), 1)
    op.Set(Gf.Vec3d(0, 0, 0.03), 24)
    stage.GetPrimAtPath(net).GetAttribute("curvenet:wire:dropoffDistance").Set(0.08)
    stage.GetRootLayer().Save()

    cli.run("bake", shot, "-o", tmp_path / "wire.usdc")
    cli.run("bake", cli.ASSETS / "CesiumMan.usdz", "-o", tmp_path / "skin.usdc")
    wire = Usd.Stage.Open(str(tmp_path / "wire.usdc"))
    skin = Usd.Stage.Open(str(tmp_path / "skin.usdc"))
    composed = cli.open_fresh(shot)
    indices = list(composed.GetPrimAtPath(net).GetAttribute("curvenet:splineIndices").Get())
    moved_any = False
    times = wire.GetRootLayer().ListTimeSamplesForPath(Sdf.Path(MESH).AppendProperty("points"))
    assert list(times) == list(range(1, 49)), "every frame is baked"
    for t in times:
        a, b = points(skin, MESH, t), points(wire, MESH, t)
        assert all(math.isfinite(c) for p in b for c in p)
        if t % 4 != 0:
            continue  # the reach check below is slow in Python; every fourth frame suffices
        d = [(p - q).GetLength() for p, q in zip(a, b)]
        moved_any |= max(d) > 1e-3
        # Points out of the wires' reach do not move. The baked guide is the adjusted wire, which
        # is within the adjustment (0.03) of the base wire: beyond drop-off + that, nothing moves.
        wires = bezier_samples(points(wire, net, t), indices)
        far = [i for i, p in enumerate(a) if min((p - w).GetLength() for w in wires) > 0.08 + 0.03 + 0.005]
        worst = max(far, key=lambda i: d[i])
        assert len(far) > len(a) // 2 and d[worst] < 1e-6, f"frame {t}: point {worst} moved {d[worst]}"
    assert moved_any, "the adjustment deforms the arm"


def wire_shot_with(tmp_path, edit):
    """A copy of the wire shot with `edit(stage)` applied to a layer of its own, flattened to one file."""
    stage = Usd.Stage.Open(str(WIRE_SHOT))
    flat = tmp_path / "wire_flat.usda"
    stage.Flatten().Export(str(flat))
    stage = Usd.Stage.Open(str(flat))
    edit(stage)
    stage.GetRootLayer().Save()
    return flat


@pytest.mark.parametrize("prop,value,needle", [
    ("curvenet:wire:dropoffDistance", 0.0, "curvenet:wire:dropoffDistance"),
    ("curvenet:wire:dropoffDistance", -1.0, "curvenet:wire:dropoffDistance"),
    ("curvenet:wire:dropoffDistance", math.nan, "curvenet:wire:dropoffDistance"),
    ("curvenet:wire:rotation", math.nan, "curvenet:wire:rotation"),
    ("curvenet:envelope", math.inf, "curvenet:envelope"),
])
def test_bad_wire_parameters_are_named(tmp_path, prop, value, needle):
    src = wire_shot_with(tmp_path, lambda s: s.GetPrimAtPath("/Arm/ElbowNet").GetAttribute(prop).Set(value))
    out = tmp_path / "out.usdc"
    proc = cli.run("bake", src, "-o", out, check=False)
    assert proc.returncode == 1 and not out.exists()
    (line,) = proc.stderr.strip().splitlines()
    assert "/Arm/ElbowNet" in line and needle in line and str(src) in line, line


def test_wire_without_a_surface_is_an_error(tmp_path):
    src = wire_shot_with(tmp_path, lambda s: s.GetPrimAtPath("/Arm/ElbowNet").GetRelationship("curvenet:surface").ClearTargets(True))
    proc = cli.run("bake", src, "-o", tmp_path / "o.usdc", check=False)
    assert proc.returncode == 1 and "/Arm/ElbowNet.curvenet:surface" in proc.stderr, proc.stderr


def test_wire_surface_that_is_not_a_mesh_is_an_error(tmp_path):
    src = wire_shot_with(tmp_path, lambda s: s.GetPrimAtPath("/Arm/ElbowNet").GetRelationship("curvenet:surface").SetTargets([Sdf.Path("/Arm/Skel")]))
    proc = cli.run("bake", src, "-o", tmp_path / "o.usdc", check=False)
    assert proc.returncode == 1 and "/Arm/ElbowNet.curvenet:surface" in proc.stderr and "not a Mesh" in proc.stderr, proc.stderr
