"""The malformed-input corpus (tests/corpus, written by tests/corpus/make_corpus.py) fed to
`curvenet bake`, and a bake killed part-way (issue 6, "Robustness").

A refused input must give exit code 1, exactly one line on stderr (`curvenet: error: FILE:
PRIM.PROPERTY: message`, naming the file and, where there is one, the prim and the property),
no panic or internal-error text, and no output, not even a temporary file, in the output
directory. A few inputs are not errors for a bake (an empty curvenet, knots far from the surface,
...): those must bake to a valid layer, as said case by case below.

A case the tool mishandles can be recorded with E(..., xfail="how") (strict: a fix flips it to
XPASS, which fails the run until the mark is removed); none is marked today.
"""

import hashlib
import math
import os
import signal
import subprocess
import sys
import time
from collections import namedtuple

import pytest
from pxr import Sdf, Usd

import curvenet_cli as cli

CORPUS = cli.REPO / "tests" / "corpus"
sys.path.insert(0, str(CORPUS))
import make_corpus  # noqa: E402

TIMEOUT = 60  # seconds; some cases ask for absurd frame ranges

Expect = namedtuple("Expect", "needles xfail")


def E(*needles, xfail=None):
    return Expect(needles, xfail)


def last_line(name):
    """The number of the last line of a corpus file: where a text cut mid-file stops parsing."""
    return (CORPUS / name).read_bytes().rstrip(b"\n").count(b"\n") + 1


# Every refused case: what the single stderr line must contain besides the file name.
REFUSED = {
    # Files and formats.
    "missing.usda": E("file not found"),  # not in the corpus, on purpose
    "directory.usda": E("directory"),
    "empty.usda": E("is empty"),
    "empty.usdc": E("is empty"),
    "header_only.usda": E("no mesh"),
    "truncated_mid_file.usda": E("cannot open as USD", f"truncated_mid_file.usda:{last_line('truncated_mid_file.usda')}:"),
    "truncated_mid_prim.usda": E("cannot open as USD", "truncated_mid_prim.usda:30:"),
    "garbage_after_header.usda": E("cannot open as USD"),
    "binary_garbage.usda": E("cannot open as USD"),
    "text_as_usdc.usdc": E("cannot open as USD"),
    "wrong_magic.usdc": E("cannot open as USD"),
    "truncated_half.usdc": E("cannot open as USD"),
    "truncated_header.usdc": E("cannot open as USD"),
    "truncated_toc.usdc": E("cannot open as USD"),
    "corrupted_toc_offset.usdc": E("cannot open as USD"),
    "corrupted_sections.usdc": E("cannot open as USD"),
    **{f"corrupted_{s}{p}.usdc": E("cannot open as USD", s.upper())
       for s in ("tokens", "fields", "fieldsets", "paths", "specs") for p in ("", "_payload")},
    "array_count_huge.usdc": E("/Arm/Mesh.points"),
    "array_count_past_end.usdc": E("/Arm/Mesh.points"),
    # One point fewer than the faces use: caught as a topology fault.
    "array_count_short.usdc": E("/Arm/Mesh.faceVertexIndices", "out of range"),
    "garbage.usdz": E("cannot open as USD"),
    "truncated_half.usdz": E("cannot open as USD"),
    "zip_of_garbage.usdz": E("cannot open as USD"),
    "no_mesh.usda": E("no mesh"),
    "only_skeleton.usda": E("/Arm/ElbowNet.curvenet:surface", "/Arm/Mesh"),

    # Wrong attribute types: the message names the type wanted.
    "points_as_float_array.usda": E("/Arm/Mesh.points", "point3f[]"),
    "face_vertex_indices_as_float_array.usda": E("/Arm/Mesh.faceVertexIndices", "int[]"),
    "skeleton_joints_as_string.usda": E("/Arm/Skel.joints", "token[]"),
    "animation_joints_as_string.usda": E("/Arm/Anim.joints", "token[]"),
    "joint_weights_as_int_array.usda": E("/Arm/Mesh.primvars:skel:jointWeights", "float[]"),
    "joint_indices_as_float_array.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "int[]"),
    "bind_transforms_as_matrix3d_array.usda": E("/Arm/Skel.bindTransforms", "matrix4d[]"),
    "spline_indices_as_float_array.usda": E("/Arm/ElbowNet.curvenet:splineIndices", "int[]"),
    "basis_unknown_token.usda": E("/Arm/ElbowNet.curvenet:basis", "bspline", "bezier"),
    "deformer_unknown_token.usda": E("/Arm/ElbowNet.curvenet:deformer", "lattice", "wire"),
    "dropoff_as_string.usda": E("/Arm/ElbowNet.curvenet:wire:dropoffDistance", "float"),
    "adjustment_knot_as_float.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:knot", "int"),
    "animation_rotations_as_float3_array.usda": E("/Arm/Anim.rotations", "quatf[]"),

    # Missing or dangling relationships: the message names the target.
    "skeleton_rel_to_nothing.usda": E("/Arm/Mesh.skel:skeleton", "/Arm/NoSuchSkel"),
    "skeleton_rel_to_mesh.usda": E("/Arm/Mesh.skel:skeleton", "/Arm/Mesh", "not a Skeleton"),
    "skeleton_rel_to_property.usda": E("/Arm/Mesh.skel:skeleton", "/Arm/Skel.joints"),
    "curvenet_skeleton_rel_to_nothing.usda": E("/Arm/ElbowNet.skel:skeleton", "/Arm/NoSuchSkel"),
    "animation_source_to_nothing.usda": E("/Arm/Skel.skel:animationSource", "/Arm/NoSuchAnim"),
    "animation_source_to_mesh.usda": E("/Arm/Skel.skel:animationSource", "not a SkelAnimation"),
    "surface_to_nothing.usda": E("/Arm/ElbowNet.curvenet:surface", "/Arm/NoSuchMesh"),
    "surface_to_skeleton.usda": E("/Arm/ElbowNet.curvenet:surface", "/Arm/Skel", "not a Mesh"),
    "surface_two_targets.usda": E("/Arm/ElbowNet.curvenet:surface", "2 targets"),
    # A wire deformer needs a mesh (a profile curvenet without one is only a guide).
    "wire_without_surface.usda": E("/Arm/ElbowNet.curvenet:surface"),
    "adjustment_without_curvenet.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:curvenet"),
    "adjustment_to_mesh.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:curvenet", "not a Curvenet"),
    "adjustment_knot_is_tangent.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:knot", "4", "not a knot"),
    "adjustment_knot_out_of_range.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:knot", "99"),
    "adjustment_knot_negative.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:knot", "-2"),
    "adjustment_on_empty_curvenet.usda": E("/Arm/ElbowTopAdjust.curvenet:adjust:knot", "not a knot"),

    # Joints the skeleton lacks, and joint indices out of range.
    "animation_joint_unknown.usda": E("/Arm/Anim.joints", "shoulder/knee"),
    "mesh_skel_joints_unknown.usda": E("/Arm/Mesh.skel:joints", "hip"),
    "joint_index_out_of_range.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "7"),
    "joint_index_negative.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "-1"),

    # NaN and infinity.
    "points_nan.usda": E("/Arm/Mesh.points", "not finite"),
    "curvenet_points_inf.usda": E("/Arm/ElbowNet.points", "not finite"),
    "mesh_translate_nan.usda": E("/Arm/Mesh.xformOp:translate", "not finite"),
    "skeleton_translate_inf.usda": E("/Arm/Skel.xformOp:translate", "not finite"),
    # Fails at frame 30 after 29 good frames: still nothing may be written.
    "skeleton_translate_nan_at_frame_30.usda": E("/Arm/Skel.xformOp:translate", "30"),
    "root_translate_nan.usda": E("/Arm.xformOp:translate"),
    "adjustment_translate_nan.usda": E("/Arm/ElbowTopAdjust.xformOp:translate"),
    "bind_transforms_nan.usda": E("/Arm/Skel.bindTransforms", "not finite"),
    "rest_transforms_inf.usda": E("/Arm/Skel.restTransforms", "not finite"),
    "geom_bind_transform_nan.usda": E("/Arm/Mesh.primvars:skel:geomBindTransform", "not finite"),
    "joint_weights_nan.usda": E("/Arm/Mesh.primvars:skel:jointWeights", "not finite"),
    "curvenet_joint_weights_inf.usda": E("/Arm/ElbowNet.primvars:skel:jointWeights", "not finite"),
    "animation_rotation_nan.usda": E("/Arm/Anim.rotations", "not finite"),
    "animation_translation_inf.usda": E("/Arm/Anim.translations", "not finite"),
    "animation_scale_nan.usda": E("/Arm/Anim.scales", "not finite"),
    "animation_rotations_wrong_length.usda": E("/Arm/Anim.rotations", "2 joints"),
    "wire_dropoff_nan.usda": E("/Arm/ElbowNet.curvenet:wire:dropoffDistance", "not finite"),

    # Influence arrays of the wrong shape.
    "joint_weights_shorter_than_indices.usda": E("/Arm/Mesh.primvars:skel:jointWeights", "109"),
    "influences_shorter_than_points.usda": E("/Arm/Mesh.primvars:skel:joint", "56 points"),
    "element_size_zero.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "elementSize"),
    "element_size_negative.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "elementSize", "-2"),
    "element_size_mismatch.usda": E("/Arm/Mesh.primvars:skel:jointWeights", "elementSize"),
    "influences_uniform_interpolation.usda": E("/Arm/Mesh.primvars:skel:jointIndices", "uniform"),

    # Face topology.
    "face_index_out_of_range.usda": E("/Arm/Mesh.faceVertexIndices", "100000"),
    "face_index_negative.usda": E("/Arm/Mesh.faceVertexIndices", "-3"),
    "face_count_two.usda": E("/Arm/Mesh.faceVertexCounts", "2 vertices"),
    "face_count_negative.usda": E("/Arm/Mesh.faceVertexCounts", "-4"),
    "face_counts_sum_mismatch.usda": E("/Arm/Mesh.faceVertex", "188", "192"),

    # Curvenet spline indices.
    "spline_index_out_of_range.usda": E("/Arm/ElbowNet.curvenet:splineIndices", "40"),
    "spline_index_negative.usda": E("/Arm/ElbowNet.curvenet:splineIndices", "-1"),
    "spline_indices_not_multiple_of_4.usda": E("/Arm/ElbowNet.curvenet:splineIndices", "55", "4"),

    # Wire deformer parameters.
    "wire_dropoff_zero.usda": E("/Arm/ElbowNet.curvenet:wire:dropoffDistance", "greater than 0"),
    "wire_dropoff_negative.usda": E("/Arm/ElbowNet.curvenet:wire:dropoffDistance", "greater than 0"),
    "profile_dropoff_negative.usda": E("/Arm/ElbowNet.curvenet:profile:dropoffDistance", "at least 0"),
    "profile_samples_per_spline_zero.usda": E("/Arm/ElbowNet.curvenet:samplesPerSpline", "profile deformer cannot bind", "sampling"),
    # A wire beyond its drop-off moves nothing (tolerated below); a profile curvenet whose samples
    # are off the surface cannot be cut into it.
    "profile_knots_far_from_surface.usda": E("/Arm/ElbowNet.points", "profile deformer cannot bind", "cut:", "from the surface"),
    "wire_spline_dropoffs_wrong_length.usda": E("/Arm/ElbowNet.curvenet:wire:splineDropoffDistances", "14"),

    # Stage metadata.
    "end_time_code_huge.usda": E("endTimeCode"),
    "end_time_code_overflow.usda": E("endTimeCode"),
    "end_time_code_inf.usda": E("endTimeCode"),
    "end_time_code_nan.usda": E("endTimeCode"),
    "time_range_reversed.usda": E("endTimeCode", "startTimeCode"),
    "time_codes_per_second_zero.usda": E("timeCodesPerSecond"),
    "time_codes_per_second_nan.usda": E("timeCodesPerSecond"),

    # Composition.
    "missing_sublayer.usda": E("no_such_layer.usda"),
    # usd-core reports the cycle and composes what it can: nothing here.
    "sublayer_cycle.usda": E("no mesh"),
    # /B is a Mesh whose only opinions come through a reference cycle: it has no points.
    "reference_cycle.usda": E("/B.points"),
}

# A sublayer that cannot be used, under a layer that holds the whole arm. USD composes the rest
# and warns; a bake may go on (exit 0, with a warning) or refuse (exit 1), but it must not be
# silent about it: a shot baked without its animation layer looks like a good bake.
DIAGNOSED = {
    "missing_sublayer_with_content.usda": E("no_such_layer.usda"),
    "garbage_sublayer_with_content.usda": E("binary_garbage.usda"),
}

# Not errors for a bake: exit 0 and a valid output; `warnings` lists what stderr must say (each
# a tuple of needles for one line; no other line may appear).
Tolerated = namedtuple("Tolerated", "warnings skin_only why")
TOLERATED = {
    # A curvenet with no splines (and nothing adjusting it) deforms nothing: the mesh is skinned.
    "ok_empty_curvenet.usda": Tolerated((), True, "an empty curvenet deforms nothing"),
    # Knots 5 units off a 0.5-unit-wide arm, beyond the 0.35 drop-off: the wire moves nothing.
    # `curvenet check` reports knots off the surface; a bake is not a linter.
    "ok_knots_far_from_surface.usda": Tolerated((), True, "a wire beyond its drop-off moves nothing"),
    # Two coincident knots that are not merged are two knots: legal, if unusual.
    "ok_duplicate_knots.usda": Tolerated((), False, "coincident, unmerged knots are legal"),
    # No points, no faces: valid USD with nothing to deform.
    "ok_empty_mesh.usda": Tolerated((), False, "an empty mesh is valid USD"),
    # Every point in one place: zero-area faces must not turn into NaNs.
    "ok_degenerate_mesh.usda": Tolerated((), False, "zero-area faces are valid"),
    # The wire shot switched to the profile deformer (layered on skinning, the animator's knot
    # adjustment included): it binds and deforms.
    "ok_profile_deformer.usda": Tolerated((), False, "the profile deformer binds the arm's curvenet"),
    # 512 garbage bytes inside the raw points of the usdc: crate files have no checksum, usd-core
    # reads the same (finite) garbage, and so does the bake.
    "ok_corrupted_point_data.usdc": Tolerated((), False, "undetectable without a checksum"),
    # Weights without indices: UsdSkel cannot skin the mesh and leaves it at rest; so does the
    # bake, and says why (`curvenet check` reports it as not-skinned).
    "joint_weights_without_indices.usda": Tolerated(
        (("/Arm/Mesh", "not skinned", "primvars:skel:jointWeights but not primvars:skel:jointIndices"),),
        False, "UsdSkel skips a prim it cannot skin"),
}


def params(table):
    return [pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=e.xfail))
            if getattr(e, "xfail", None) else name for name, e in table.items()]


def bake(src, out):
    try:
        return subprocess.run([str(cli.binary()), "bake", str(src), "-o", str(out)], capture_output=True,
                              text=True, stdin=subprocess.DEVNULL, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"curvenet bake {src} ran for more than {TIMEOUT} s")


def check_clean_stderr(stderr):
    for bad in ("panicked", "internal error", "stack backtrace", "RUST_BACKTRACE", "openusd::", "/rustc/"):
        assert bad not in stderr, f"{bad!r} on stderr:\n{stderr}"


def stderr_lines(proc):
    return [line for line in proc.stderr.splitlines() if line.strip()]


def expect_refusal(src, tmp_path, needles):
    out = tmp_path / "out.usdc"
    proc = bake(src, out)
    check_clean_stderr(proc.stderr)
    assert proc.returncode == 1, f"exit {proc.returncode}\nstdout: {proc.stdout}\nstderr: {proc.stderr}"
    lines = stderr_lines(proc)
    assert len(lines) == 1, f"{len(lines)} lines on stderr:\n{proc.stderr}"
    line = lines[0]
    head = f"curvenet: error: {src}: "
    assert line.startswith(head), f"{line!r} does not start with {head!r}"
    for needle in needles:  # looked for after the file name, which may contain the same words
        assert needle in line[len(head):], f"{needle!r} not in {line!r}"
    assert proc.stdout == ""
    assert sorted(os.listdir(tmp_path)) == [], "a refused bake leaves nothing in the output directory"
    return line


# --- the corpus itself -------------------------------------------------------------------------

def test_corpus_is_current():
    """The checked-in corpus is what make_corpus.py writes (rerun it after changing it)."""
    assert make_corpus.stale() == []


def test_every_case_has_an_expectation():
    cases = set(make_corpus.CASES)
    expected = set(REFUSED) - {"missing.usda"} | set(DIAGNOSED) | set(TOLERATED)
    assert cases - expected == set(), "corpus files without an expectation here"
    assert expected - cases == set(), "expectations without a corpus file"
    assert not (CORPUS / "missing.usda").exists()
    assert len(cases) >= 30


# --- refused, tolerated, diagnosed -------------------------------------------------------------

@pytest.mark.parametrize("name", params(REFUSED))
def test_refused(name, tmp_path):
    expect_refusal(CORPUS / name, tmp_path, REFUSED[name].needles)


@pytest.mark.parametrize("name", params(DIAGNOSED))
def test_unusable_sublayer_is_reported(name, tmp_path):
    src, out = CORPUS / name, tmp_path / "out.usdc"
    proc = bake(src, out)
    check_clean_stderr(proc.stderr)
    lines = stderr_lines(proc)
    assert len(lines) == 1, f"{len(lines)} lines on stderr, want one naming the sublayer:\n{proc.stderr}"
    for needle in DIAGNOSED[name].needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    if proc.returncode == 0:
        assert lines[0].startswith(f"curvenet: warning: {src}: "), lines[0]
        check_baked(src, out)
    else:
        expect_refusal(src, tmp_path, DIAGNOSED[name].needles)


def baked_points(out, prim="/Arm/Mesh"):
    """{frame: points} of `prim` in the baked layer itself."""
    layer = Sdf.Layer.FindOrOpen(str(out))
    spec = layer.GetAttributeAtPath(f"{prim}.points")
    assert spec is not None, f"{prim}.points is not in {out}"
    return {t: layer.QueryTimeSample(spec.path, t) for t in layer.ListTimeSamplesForPath(spec.path)}


def check_baked(src, out):
    """`out` is a complete bake of `src`: it opens in usd-core over its input, every frame of every
    mesh has finite points, as many as the input's."""
    assert out.exists()
    stage = cli.open_fresh(out)
    source = Usd.Stage.Open(str(src))
    want = cli.frames(source)
    meshes = cli.meshes(stage)
    assert meshes
    for mesh in meshes:
        frames = baked_points(out, mesh.GetPath())
        assert sorted(frames) == want
        n = len(source.GetPrimAtPath(mesh.GetPath()).GetAttribute("points").Get())
        for t, pts in frames.items():
            assert len(pts) == n, f"{mesh.GetPath()} at {t}"
            assert all(math.isfinite(c) for p in pts for c in p), f"{mesh.GetPath()} at {t}"


@pytest.fixture(scope="module")
def skinned_only(tmp_path_factory):
    """The mesh's points as baked with the curvenet's envelope at 0: skinning alone."""
    tmp = tmp_path_factory.mktemp("skinned")
    off = tmp / "envelope_off.usda"
    off.write_text(f'#usda 1.0\n(\n    subLayers = [@{CORPUS / "ok_profile_deformer.usda"}@]\n'
                   '    startTimeCode = 1\n    endTimeCode = 48\n    timeCodesPerSecond = 24\n    framesPerSecond = 24\n)\n'
                   'over "Arm"\n{\n    over "ElbowNet"\n    {\n        float curvenet:envelope = 0\n    }\n}\n')
    out = tmp / "out.usdc"
    proc = bake(off, out)
    assert proc.returncode == 0, proc.stderr
    return baked_points(out)


@pytest.mark.parametrize("name", params(TOLERATED))
def test_tolerated(name, tmp_path, skinned_only):
    case = TOLERATED[name]
    src, out = CORPUS / name, tmp_path / "out.usdc"
    proc = bake(src, out)
    check_clean_stderr(proc.stderr)
    assert proc.returncode == 0, f"{case.why}, yet: {proc.stderr}"
    lines = stderr_lines(proc)
    assert len(lines) == len(case.warnings), proc.stderr
    for line, needles in zip(lines, case.warnings):
        head = f"curvenet: warning: {src}: "
        assert line.startswith(head), f"{line!r} does not start with {head!r}"
        for needle in needles:
            assert needle in line[len(head):], f"{needle!r} not in {line!r}"
    assert sorted(os.listdir(tmp_path)) == ["out.usdc"]
    check_baked(src, out)
    if case.skin_only:
        frames = baked_points(out)
        assert sorted(frames) == sorted(skinned_only)
        for t, pts in frames.items():
            d = max((p - q).GetLength() for p, q in zip(pts, skinned_only[t]))
            assert d < 1e-6, f"frame {t}: the mesh moved {d} beyond skinning"


# --- a bake killed part-way --------------------------------------------------------------------

BIG = dict(points=150_000, frames=200, influences=4, joints=8)  # ~1.5 s for the debug build here


@pytest.fixture(scope="module")
def big_stage(tmp_path_factory):
    """bench/skinning.py's skinned tube, big enough that a bake takes about a second."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("skinning_bench", cli.REPO / "bench" / "skinning.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    path = tmp_path_factory.mktemp("big") / "tube.usdc"
    bench.build_stage(path, BIG["points"], BIG["frames"], BIG["influences"], BIG["joints"])
    return path


PARTIAL = 32 << 20  # bytes of the new layer on disk when the second kill comes


def size(path):
    try:
        return path.stat().st_size
    except FileNotFoundError:  # renamed into place meanwhile
        return 0


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def previous_content(path):
    """What a reader sees in the previous output: the arm mesh's points at a few frames."""
    stage = cli.open_fresh(path)
    attr = stage.GetPrimAtPath("/Arm/Mesh").GetAttribute("points")
    return {t: list(attr.Get(t)) for t in (1, 24, 48)}


def temporaries(directory, name):
    return sorted(p for p in os.listdir(directory) if p != name and p.startswith(f".{name}."))


def start_bake(src, out):
    return subprocess.Popen([str(cli.binary()), "bake", str(src), "-o", str(out)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def kill(proc):
    assert proc.poll() is None, "the bake finished before it could be killed; make BIG bigger"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=TIMEOUT)
    assert proc.returncode == -signal.SIGKILL


def test_killed_bake_leaves_the_previous_output(big_stage, tmp_path):
    """SIGKILL a bake while it evaluates, then while it writes: the output path keeps the previous
    complete layer every time, and a later bake replaces it with a complete one."""
    out = tmp_path / "out.usdc"
    cli.run("bake", cli.EXAMPLE_SHOT, "-o", out)
    before, content = digest(out), previous_content(out)

    # Early, while it evaluates (about 0.6 s of the debug build's 0.9 s here).
    proc = start_bake(big_stage, out)
    time.sleep(0.15)
    kill(proc)
    assert digest(out) == before and previous_content(out) == content

    # While it writes: wait until the temporary file beside the output holds a good part of the
    # new layer (the whole is about 360 MB), then kill.
    proc = start_bake(big_stage, out)
    deadline, partial = time.monotonic() + TIMEOUT, 0
    while partial < PARTIAL:
        assert proc.poll() is None, f"the bake finished before its temporary file grew past {PARTIAL} bytes"
        assert time.monotonic() < deadline
        time.sleep(0.001)
        partial = max([size(tmp_path / t) for t in temporaries(tmp_path, out.name)], default=0)
    kill(proc)
    assert digest(out) == before and previous_content(out) == content, f"killed at {partial} bytes written"
    # SIGKILL leaves no chance to delete the temporary file: it may stay, hidden, beside the output
    # (USD's own SafeOutputFile behaves the same). Anything else in the directory would be a bug.
    assert set(os.listdir(tmp_path)) <= {out.name, *temporaries(tmp_path, out.name)}

    # The stray temporary file does not get in the way of the next bake, which completes.
    clock = time.monotonic()
    cli.run("bake", big_stage, "-o", out)
    took = time.monotonic() - clock
    assert digest(out) != before
    layer = Sdf.Layer.OpenAsAnonymous(str(out))
    points = layer.GetAttributeAtPath("/Bench/Tube.points")
    assert len(layer.ListTimeSamplesForPath(points.path)) == BIG["frames"]
    assert len(layer.QueryTimeSample(points.path, BIG["frames"])) == len(
        Usd.Stage.Open(str(big_stage)).GetPrimAtPath("/Bench/Tube").GetAttribute("points").Get())
    assert took > 0.5, f"a full bake took only {took:.2f} s: the kills above may not have hit a running bake"
