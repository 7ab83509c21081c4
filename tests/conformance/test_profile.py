"""The profile deformer through `curvenet bake`: a curvenet rig authored with the CLI around an arm
of CesiumMan (a ring at the elbow, a line along the top of the arm), layered on skinning."""

import json
import math

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel

import curvenet_cli as cli
from test_authoring import ARM, MESH, ROOT, SKEL, joint_paths

NET = f"{ROOT}/ArmProfile"
RING = 8


def joint_world(stage):
    """World positions of the left arm's shoulder, elbow and wrist joints at the bind pose."""
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(SKEL))
    query = UsdSkel.Cache().GetSkelQuery(skel)
    world = query.ComputeJointWorldTransforms(UsdGeom.XformCache(), True)
    names = [j.split("/")[-1] for j in joint_paths(stage)]
    return [Gf.Vec3d(world[names.index(n)].ExtractTranslation()) for n in ARM]


def arm_radius(stage, at):
    pts = cli.world_points(stage, MESH, Usd.TimeCode.Default())
    return min((Gf.Vec3d(p) - at).GetLength() for p in pts)


def frame_around(axis):
    """Two unit vectors perpendicular to `axis` and to each other."""
    a = axis.GetNormalized()
    helper = Gf.Vec3d(0, 0, 1) if abs(a[2]) < 0.9 else Gf.Vec3d(1, 0, 0)
    u = Gf.Cross(a, helper).GetNormalized()
    return u, Gf.Cross(a, u).GetNormalized()


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """CesiumMan with a profile curvenet (rest pose `preceding`) authored by the CLI, and the
    curvenet's knots bound to the arm's joints."""
    tmp = tmp_path_factory.mktemp("profile")
    shot = tmp / "shot.usda"
    layer = Sdf.Layer.CreateNew(str(shot))
    layer.subLayerPaths.append(str(cli.ASSETS / "CesiumMan.usdz"))
    layer.Save()
    stage = Usd.Stage.Open(str(shot))
    shoulder, elbow, wrist = joint_world(stage)
    u, v = frame_around(wrist - shoulder)
    # Stroke ends stand off the arm by its radius again; drawing snaps them onto the surface.
    r = 2.0 * arm_radius(stage, elbow)
    ring = [elbow + (u * math.cos(a) + v * math.sin(a)) * r
            for a in (2 * math.pi * (i + 0.37) / RING for i in range(RING))]
    top = lambda j: j + u * math.cos(2 * math.pi * 0.37 / RING) * r * 1.0 + v * math.sin(2 * math.pi * 0.37 / RING) * r
    strokes = [[ring[i], ring[(i + 1) % RING]] for i in range(RING)]
    strokes += [[top(shoulder * 0.6 + elbow * 0.4), ring[0]], [ring[0], top(wrist * 0.6 + elbow * 0.4)]]
    path = tmp / "strokes.json"
    path.write_text(json.dumps([[list(map(float, p)) for p in s] for s in strokes]))
    rig_layer = tmp / "rig.usda"
    common = ["--layer", rig_layer, "--json"]
    cli.run("create", shot, NET, "--mesh", MESH, "--rest-pose", "preceding", *common)
    # The curvenet profiles the arm, not the character: it reaches a few arm radii from its
    # curves (in the mesh's units), and the rest of the body keeps its skinning.
    to_world = UsdGeom.Xformable(stage.GetPrimAtPath(MESH)).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
    scale = to_world.TransformDir(Gf.Vec3d(1, 0, 0)).GetLength()
    rig_stage = Usd.Stage.Open(str(rig_layer))
    rig_stage.GetPrimAtPath(NET).CreateAttribute("curvenet:profile:dropoffDistance", Sdf.ValueTypeNames.Float).Set(
        float(3 * r / scale))
    rig_stage.GetRootLayer().Save()
    report = json.loads(cli.run("draw", shot, NET, "--strokes", path, "--tolerance", str(2 * r), *common).stdout)
    assert report["knots"] == RING + 2, report
    info = [c for c in cli.run_json("info", shot)["curvenets"] if c["path"] == NET][0]
    joints = [j for j in joint_paths(stage) if j.split("/")[-1] in ARM]
    centres = [shoulder * 0.6 + elbow * 0.4, elbow, wrist * 0.6 + elbow * 0.4]
    for k, at in zip(info["knotIndices"], info["knotPositions"]):
        # The ring follows the elbow, the line's ends the shoulder and the wrist.
        nearest = min(range(3), key=lambda j: (Gf.Vec3d(*at) - centres[j]).GetLength())
        cli.run("bind", shot, NET, "--knots", str(k), "--joint", joints[nearest], *common)
    return shot


@pytest.fixture(scope="module")
def bakes(rig, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("profile_bakes")
    report = json.loads(cli.run("bake", rig, "-o", tmp / "profile.usdc", "--json").stdout)
    cli.run("bake", cli.ASSETS / "CesiumMan.usdz", "-o", tmp / "skin.usdc")
    return report, Usd.Stage.Open(str(tmp / "profile.usdc")), Usd.Stage.Open(str(tmp / "skin.usdc"))


def points(stage, path, t):
    return [Gf.Vec3d(p) for p in stage.GetPrimAtPath(path).GetAttribute("points").Get(t)]


def test_the_rig_checks_clean(rig):
    proc = cli.run("check", rig, "--json", check=False)
    assert proc.returncode == 0, proc.stdout


def test_cesium_man_profile_rig_bakes_every_frame_on_top_of_skinning(bakes):
    report, profile, skin = bakes
    assert report["frames"] == 48 and report["warnings"] == []
    times = profile.GetRootLayer().ListTimeSamplesForPath(Sdf.Path(MESH).AppendProperty("points"))
    assert list(times) == list(range(1, 49)), "every frame is baked"
    diag = cli.diagonal(points(skin, MESH, 1))
    moved = []
    for t in times:
        a, b = points(skin, MESH, t), points(profile, MESH, t)
        assert all(math.isfinite(c) for p in b for c in p), f"frame {t}"
        d = [(p - q).GetLength() for p, q in zip(a, b)]
        moved.append(max(d))
        # The curvenet reshapes the arm, not the character: most of the body keeps its skinning.
        still = sum(1 for x in d if x < 1e-6 * diag)
        assert still > len(d) // 2, f"frame {t}: only {still} of {len(d)} points kept their skinning"
        assert max(d) < 0.1 * diag, f"frame {t}: a point moved {max(d)}"
    assert max(moved) > 1e-4 * diag, "the curvenet does something"


def test_the_baked_guide_is_the_posed_curvenet(bakes, rig):
    _, profile, skin = bakes
    net = points(profile, NET, 24)
    composed = cli.open_fresh(rig)
    assert len(net) == len(composed.GetPrimAtPath(NET).GetAttribute("points").Get())


def test_overlapping_profile_curvenets_apply_one_after_the_other(tmp_path):
    """Two profile curvenets on the arm, the second a copy of the first: `check` reports the
    overlap, and a bake applies them in order (each layered on what the one before left) rather
    than refusing — finite, and the copy (at rest on the first's result) changes little."""
    stage = Usd.Stage.Open(str(cli.EXAMPLE_SHOT))
    flat = tmp_path / "arm.usda"
    stage.Flatten().Export(str(flat))
    layer = Sdf.Layer.FindOrOpen(str(flat))
    Sdf.CopySpec(layer, "/Arm/ElbowNet", layer, "/Arm/ElbowNetCopy")
    copy = Usd.Stage.Open(layer)
    copy.GetPrimAtPath("/Arm/ElbowNetCopy").GetAttribute("curvenet:order").Set(1)
    layer.Save()
    proc = cli.run("check", flat, "--json", check=False)
    codes = [f["code"] for f in json.loads(proc.stdout)["findings"]]
    assert proc.returncode == 1 and "overlapping-curvenets" in codes, codes
    one, two = tmp_path / "one.usdc", tmp_path / "two.usdc"
    cli.run("bake", cli.EXAMPLE_SHOT, "-o", one)
    cli.run("bake", flat, "-o", two)
    a, b = Usd.Stage.Open(str(one)), Usd.Stage.Open(str(two))
    diag = cli.diagonal(points(a, "/Arm/Mesh", 1))
    for t in (1, 24, 48):
        pa, pb = points(a, "/Arm/Mesh", t), points(b, "/Arm/Mesh", t)
        assert all(math.isfinite(c) for p in pb for c in p)
        # The copy's curves are where the first left the mesh, up to the first's reproduction.
        assert max((p - q).GetLength() for p, q in zip(pa, pb)) < 0.05 * diag, f"frame {t}"
