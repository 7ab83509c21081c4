"""`curvenet bake --velocities` / `--accelerations`: UsdGeom velocities for renderers' motion blur.

The differencing rule is checked on test_blend_shapes_dq's tube (three joints bending, twisting
and stretching under dual-quaternion skinning, blend shapes animated) at 30 time codes per second,
so that a velocity per time code, or per 24th of a second, would be caught. usd-core must find the
velocities where UsdGeom says: `UsdGeom.PointBased.ComputePointsAtTime` extrapolates a frame's
points from them to a time between frames, which must land within a stated tolerance of what a
`--step` bake samples there; that is checked on a walking character (the tube's test animation
has a kink between frames that no one-sample-a-frame blur can follow).
"""

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, Vt

import curvenet_cli as cli
from test_blend_shapes_dq import MESH, build, rest_points

TCPS = 30
FRAMES = list(range(1, 13))


@pytest.fixture(scope="module")
def tube(tmp_path_factory):
    path = tmp_path_factory.mktemp("tube") / "tube.usda"
    build(path, method="dualQuaternion", scale=True, normal_offsets=True, tcps=TCPS, frames=FRAMES)
    return path


# The stages of the baked meshes this module reads: a prim does not keep its stage alive.
_OPENED = []


def opened_mesh(path, prim=MESH):
    """The baked mesh at `path`, its stage kept open."""
    _OPENED.append(cli.open_fresh(path))
    return UsdGeom.Mesh(_OPENED[-1].GetPrimAtPath(prim))


def baked(tube, tmp_path, name, *flags):
    out = tmp_path / name
    report = cli.run_json("bake", tube, "-o", out, *flags)
    return report, opened_mesh(out)


def vecs(values):
    return [Gf.Vec3d(v) for v in values]


def gap(a, b):
    return cli.max_distance(vecs(a), vecs(b))


def diagonal():
    return cli.diagonal(vecs(rest_points()))


def test_velocities_are_central_differences_in_units_per_second(tube, tmp_path):
    report, mesh = baked(tube, tmp_path, "v.usda", "--velocities")
    assert report["warnings"] == []
    points, velocities = mesh.GetPointsAttr(), mesh.GetVelocitiesAttr()
    assert velocities.GetTimeSamples() == FRAMES
    assert mesh.GetAccelerationsAttr().GetTimeSamples() == []
    p = {t: vecs(points.Get(t)) for t in FRAMES}
    for t in FRAMES:
        # Central inside the shot, one-sided at its two ends, in units per second.
        lo, hi = max(t - 1, FRAMES[0]), min(t + 1, FRAMES[-1])
        expected = [(b - a) * (TCPS / (hi - lo)) for a, b in zip(p[lo], p[hi])]
        got = vecs(velocities.Get(t))
        scale = max(v.GetLength() for v in expected)
        assert scale > 1.0, "the tube moves"
        assert cli.max_distance(got, expected) <= 1e-4 * scale, f"velocities at {t}"


def test_a_frame_range_reads_the_animation_beyond_its_ends(tube, tmp_path):
    _, whole = baked(tube, tmp_path, "whole.usda", "--velocities", "--accelerations")
    _, part = baked(tube, tmp_path, "part.usda", "--velocities", "--accelerations", "--frames", "4:7")
    assert part.GetVelocitiesAttr().GetTimeSamples() == [4, 5, 6, 7]
    for t in (4, 7):
        for attr in ("GetVelocitiesAttr", "GetAccelerationsAttr"):
            a, b = getattr(whole, attr)().Get(t), getattr(part, attr)().Get(t)
            assert list(a) == list(b), f"{attr} at {t}"


def test_sub_samples_difference_at_the_step(tube, tmp_path):
    _, mesh = baked(tube, tmp_path, "q.usda", "--step", "0.25", "--velocities")
    points, velocities = mesh.GetPointsAttr(), mesh.GetVelocitiesAttr()
    assert velocities.GetTimeSamples() == points.GetTimeSamples()
    t = 5.25
    a, b = vecs(points.Get(t - 0.25)), vecs(points.Get(t + 0.25))
    expected = [(q - p) * (TCPS / 0.5) for p, q in zip(a, b)]
    scale = max(v.GetLength() for v in expected)
    assert cli.max_distance(vecs(velocities.Get(t)), expected) <= 1e-4 * scale


# CesiumMan's walk (the shared glTF character, 24 time codes per second): a real character's
# motion, smooth between frames as a shutter needs. Baked with one sample a frame, UsdGeom's
# extrapolation from each frame must land this close to the --step 0.25 bake's sample, as a share
# of the character's bounding-box diagonal, by how far past the frame the shutter reads: measured
# 2.8e-3 and 5.5e-3 with velocities, 2.1e-3 and 2.7e-3 with accelerations too, while the points
# move up to 1.6e-2 and 3.1e-2 of the diagonal there (asserted, so the bound is not vacuous).
WALKER = cli.ASSETS / "CesiumMan.usdz"
WALKER_MESH = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3/Cesium_Man_2"
EXTRAPOLATION_TOLERANCE = {  # flag: {frames past the sample: share of the diagonal}
    "--velocities": {-0.25: 3e-3, 0.25: 3e-3, 0.5: 6e-3},
    "--accelerations": {-0.25: 2.5e-3, 0.25: 2.5e-3, 0.5: 3e-3},
}


def baked_walker(out, *flags):
    cli.run("bake", WALKER, "-o", out, *flags)
    return opened_mesh(out, WALKER_MESH)


@pytest.mark.parametrize("flag", list(EXTRAPOLATION_TOLERANCE))
def test_usdgeom_extrapolates_to_the_sub_frame_samples(tmp_path, flag):
    """A renderer's shutter a quarter frame either side of each frame, and half a frame after it,
    blurred from one sample a frame, against the samples a --step 0.25 bake takes there."""
    one = baked_walker(tmp_path / "one.usdc", flag)
    quarter = baked_walker(tmp_path / "quarter.usdc", "--step", "0.25")
    frames = one.GetPointsAttr().GetTimeSamples()
    # Without them UsdGeom would interpolate the points instead (test_usdgeom_uses_the_velocities).
    assert one.GetVelocitiesAttr().GetTimeSamples() == frames
    rest = np.array(one.GetPointsAttr().Get(frames[0]))
    diag = np.linalg.norm(rest.max(0) - rest.min(0))
    for offset, tolerance in EXTRAPOLATION_TOLERANCE[flag].items():
        worst = moved = 0.0
        for frame in frames:
            t = frame + offset
            if not frames[0] <= t <= frames[-1]:
                continue
            # ComputePointsAtTime(time, baseTime): the sample at baseTime, moved to time.
            extrapolated = one.ComputePointsAtTime(Usd.TimeCode(t), Usd.TimeCode(frame))
            assert extrapolated is not None, f"no points computed at {t}"
            truth = np.array(quarter.GetPointsAttr().Get(t))
            worst = max(worst, np.linalg.norm(np.array(extrapolated) - truth, axis=1).max() / diag)
            sample = np.array(one.GetPointsAttr().Get(frame))
            moved = max(moved, np.linalg.norm(sample - truth, axis=1).max() / diag)
        assert moved > 4 * tolerance, f"the walker moves only {moved} of its diagonal in {offset} frame"
        assert worst <= tolerance, f"{offset} frame on, extrapolation lands {worst} of the diagonal off"


def test_usdgeom_uses_the_velocities(tube, tmp_path):
    """Without velocities UsdGeom interpolates the points; with them it extrapolates from the
    frame below: the two differ on a bending tube, so the test above measures the velocities."""
    _, one = baked(tube, tmp_path, "one.usdc", "--velocities")
    _, plain = baked(tube, tmp_path, "plain.usdc")
    t = 6.5
    with_v = one.ComputePointsAtTime(Usd.TimeCode(t), Usd.TimeCode(6))
    from_v = [Gf.Vec3d(p) + Gf.Vec3d(v) * (0.5 / TCPS)
              for p, v in zip(one.GetPointsAttr().Get(6), one.GetVelocitiesAttr().Get(6))]
    assert cli.max_distance(vecs(with_v), from_v) <= 1e-5 * diagonal()
    assert gap(with_v, plain.GetPointsAttr().Get(t)) > 1e-4 * diagonal()


def test_chunked_bakes_carry_them_through_their_clips(tube, tmp_path):
    flags = ["--velocities", "--accelerations"]
    _, single = baked(tube, tmp_path, "single.usdc", *flags)
    out = tmp_path / "farm" / "tube.usdc"
    out.parent.mkdir()
    for k in range(4):  # 12 frames in chunks of 3, one process each, as on a farm
        cli.run("bake", tube, "-o", out, "--chunk", "3", "--chunk-index", k, *flags)
    cli.run("bake", tube, "-o", out, "--chunk", "3", "--stitch", *flags)
    stitched = opened_mesh(out)
    for t in FRAMES:
        for attr in ("GetPointsAttr", "GetVelocitiesAttr", "GetAccelerationsAttr"):
            a, b = getattr(single, attr)().Get(t), getattr(stitched, attr)().Get(t)
            assert b is not None and list(a) == list(b), f"{attr} at {t}"


def test_a_prim_whose_topology_changes_gets_none_with_a_warning(tmp_path):
    path = tmp_path / "tube.usda"
    build(path, frames=FRAMES, tcps=TCPS)
    stage = Usd.Stage.Open(str(path))
    indices = UsdGeom.Mesh(stage.GetPrimAtPath(MESH)).GetFaceVertexIndicesAttr()
    faces = indices.Get()
    indices.Set(faces, 1)
    indices.Set(Vt.IntArray(list(faces[4:]) + list(faces[:4])), 7)
    stage.GetRootLayer().Save()
    out = tmp_path / "out.usda"
    proc = cli.run("bake", path, "-o", out, "--velocities")
    assert MESH in proc.stderr and "topology changes over time" in proc.stderr, proc.stderr
    mesh = opened_mesh(out)
    assert mesh.GetPointsAttr().GetTimeSamples() == FRAMES
    assert not mesh.GetVelocitiesAttr().HasAuthoredValue()
