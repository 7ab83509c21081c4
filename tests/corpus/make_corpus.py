"""Writes the corpus of malformed inputs that tests/conformance/test_malformed.py feeds to
`curvenet bake` (issue 6, "Robustness").

Every case is one small file (or, for `directory.usda`, a directory) beside this script. Most are
text layers: the arm example (examples/arm/make_arm.py, shot_wire.usda) rebuilt on a coarse
cylinder (6 rings x 8 sides, 56 points) and flattened into one layer, then broken in one place
with usd-core's Sdf API. A few are bytes: the full-size arm flattened to .usdc by usd-core and then
truncated or overwritten, text cut mid-file, wrong magic, garbage. Everything is deterministic (no
randomness, no temporary paths in the output), so regenerating reproduces the checked-in files
byte for byte with the pinned usd-core:

    tools/pyenv.sh tests/corpus/make_corpus.py           # rewrite the corpus
    tools/pyenv.sh tests/corpus/make_corpus.py --check   # exit 1 if the corpus is stale

What each case should make the tool say is the test's business, not this script's: see
tests/conformance/test_malformed.py. The case names here are the file names there.
"""

import argparse
import filecmp
import hashlib
import importlib.util
import io
import math
import os
import shutil
import struct
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
os.environ.setdefault("PXR_PLUGINPATH_NAME", str(REPO / "usd_plugin" / "curvenet" / "resources"))

from pxr import Gf, Sdf, Usd, Vt  # noqa: E402

NAN, INF = math.nan, math.inf
DOC = "curvenet malformed-input corpus: written by tests/corpus/make_corpus.py"

# Prim paths of the base stage (the arm example's).
ROOT, SKEL, MESH, NET, ANIM, ADJUST = (
    "/Arm", "/Arm/Skel", "/Arm/Mesh", "/Arm/ElbowNet", "/Arm/Anim", "/Arm/ElbowTopAdjust")
JI, JW = "primvars:skel:jointIndices", "primvars:skel:jointWeights"

# Files in this directory that are not corpus cases.
NOT_CASES = {"make_corpus.py", "__pycache__"}


def _make_arm_module():
    spec = importlib.util.spec_from_file_location("make_arm", REPO / "examples" / "arm" / "make_arm.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _flatten(stage_path):
    layer = Usd.Stage.Open(str(stage_path)).Flatten()
    layer.documentation = DOC  # Flatten() records the (temporary) source path here
    return layer


_BASES = {}


def base(kind="mini"):
    """A fresh anonymous copy of a base layer: "mini" is the arm's wire shot on a coarse cylinder,
    "arm" the example's own wire shot; both flattened."""
    if kind not in _BASES:
        if kind == "arm":
            _BASES[kind] = _flatten(REPO / "examples" / "arm" / "shot_wire.usda")
        else:
            arm = _make_arm_module()
            arm.RINGS, arm.SIDES = 6, 8
            with tempfile.TemporaryDirectory() as d:
                d = Path(d)
                points = arm.write_model(d / "model.usda")
                arm.write_rig(d / "rig.usda", points)
                arm.write_anim(d / "anim.usda")
                arm.write_wire_shot(d / "anim_wire.usda", d / "shot_wire.usda")
                _BASES[kind] = _flatten(d / "shot_wire.usda")
    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.TransferContent(_BASES[kind])
    return layer


def usdc_bytes(layer):
    """`layer` as usdc bytes, written by usd-core."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "layer.usdc"
        layer.Export(str(path))
        return path.read_bytes()


def usda_bytes(layer):
    return layer.ExportToString().encode()


def garbage(n, seed):
    """n deterministic pseudo-random bytes."""
    out, block = b"", seed.encode()
    while len(out) < n:
        block = hashlib.sha256(block).digest()
        out += block
    return out[:n]


# --- Sdf helpers ------------------------------------------------------------------------------

def prim(layer, path):
    spec = layer.GetPrimAtPath(path)
    assert spec, path
    return spec


def attr(layer, prim_path, name):
    spec = layer.GetAttributeAtPath(f"{prim_path}.{name}")
    assert spec, f"{prim_path}.{name}"
    return spec


def get(layer, prim_path, name):
    return attr(layer, prim_path, name).default


def put(layer, prim_path, name, value):
    attr(layer, prim_path, name).default = value


def retype(layer, prim_path, name, type_name, value, variability=None):
    """Re-declares `prim_path.name` with another type (keeping interpolation and elementSize)."""
    spec = prim(layer, prim_path)
    old = spec.properties[name]
    keep = {k: old.GetInfo(k) for k in ("interpolation", "elementSize") if old.HasInfo(k)}
    variability = old.variability if variability is None else variability
    spec.RemoveProperty(old)
    new = Sdf.AttributeSpec(spec, name, type_name, variability)
    new.default = value
    for k, v in keep.items():
        new.SetInfo(k, v)
    return new


def add_attr(layer, prim_path, name, type_name, value, uniform=False):
    variability = Sdf.VariabilityUniform if uniform else Sdf.VariabilityVarying
    spec = Sdf.AttributeSpec(prim(layer, prim_path), name, type_name, variability)
    spec.default = value
    return spec


def retarget(layer, prim_path, rel, *targets):
    spec = layer.GetRelationshipAtPath(f"{prim_path}.{rel}")
    assert spec, f"{prim_path}.{rel}"
    spec.targetPathList.explicitItems = [Sdf.Path(t) for t in targets]


def translate(layer, prim_path, value):
    """Gives `prim_path` a translate op with `value`."""
    add_attr(layer, prim_path, "xformOp:translate", Sdf.ValueTypeNames.Double3, Gf.Vec3d(*value))
    add_attr(layer, prim_path, "xformOpOrder", Sdf.ValueTypeNames.TokenArray,
             Vt.TokenArray(["xformOp:translate"]), uniform=True)


def edit_array(layer, prim_path, name, index, value):
    values = list(get(layer, prim_path, name))
    values[index] = value
    put(layer, prim_path, name, type(get(layer, prim_path, name))(values))


def edit_sample(layer, prim_path, name, sample, index, value):
    spec = attr(layer, prim_path, name)
    t = sorted(spec.GetInfo("timeSamples").keys())[sample]
    values = list(layer.QueryTimeSample(spec.path, t))
    values[index] = value
    layer.SetTimeSample(spec.path, t, type(layer.QueryTimeSample(spec.path, t))(values))


# --- the cases --------------------------------------------------------------------------------

CASES = {}


def case(name):
    """Registers a writer: a function returning the file's bytes (or None for a directory)."""
    def register(f):
        assert name not in CASES, name
        CASES[name] = f
        return f
    return register


def mini(edit):
    """A case that is the mini arm with `edit(layer)` applied, as usda text."""
    def write():
        layer = base()
        edit(layer)
        return usda_bytes(layer)
    return write


def text_case(name, edit):
    case(name)(mini(edit))


# Files and formats.

@case("directory.usda")
def _():
    return None  # a directory; make() puts a README in it so that git keeps it


case("empty.usda")(lambda: b"")
case("empty.usdc")(lambda: b"")
case("header_only.usda")(lambda: b"#usda 1.0\n")


@case("truncated_mid_file.usda")
def _():
    text = usda_bytes(base())
    return text[: len(text) // 2]


@case("truncated_mid_prim.usda")
def _():
    """Cut after the Mesh's faceVertexCounts line: its braces (and the root prim's) never close."""
    text = usda_bytes(base())
    at = text.index(b"faceVertexCounts")
    return text[: text.index(b"\n", at) + 1]


@case("garbage_after_header.usda")
def _():
    return b"#usda 1.0\n" + garbage(2048, "usda")


@case("binary_garbage.usda")
def _():
    return garbage(4096, "binary")


@case("text_as_usdc.usdc")
def _():
    """A usda text layer named .usdc: the crate reader sees the wrong magic."""
    return usda_bytes(base())


@case("wrong_magic.usdc")
def _():
    data = usdc_bytes(base("arm"))
    assert data.startswith(b"PXR-USDC")
    return b"PXR-USDX" + data[8:]


@case("truncated_half.usdc")
def _():
    data = usdc_bytes(base("arm"))
    return data[: len(data) // 2]


@case("truncated_header.usdc")
def _():
    return usdc_bytes(base("arm"))[:20]


@case("truncated_toc.usdc")
def _():
    """The table of contents is at the end of a crate file: lose its last bytes."""
    return usdc_bytes(base("arm"))[:-7]


def crate_sections(data):
    """{name: (start, size)} from a crate file's table of contents."""
    toc = int.from_bytes(data[16:24], "little")
    count = int.from_bytes(data[toc:toc + 8], "little")
    sections = {}
    for i in range(count):
        entry = data[toc + 8 + 32 * i: toc + 40 + 32 * i]
        name = entry[:16].rstrip(b"\0").decode()
        sections[name] = (int.from_bytes(entry[16:24], "little"), int.from_bytes(entry[24:32], "little"))
    return sections


def corrupt_section(name, keep=0):
    """The arm's usdc with section `name` overwritten by garbage after its first `keep` bytes."""
    def write():
        data = bytearray(usdc_bytes(base("arm")))
        start, size = crate_sections(data)[name]
        data[start + keep: start + size] = garbage(size - keep, f"usdc-{name}-{keep}")
        return bytes(data)
    return write


# The structural sections, garbage from their first byte (element counts included) or after the
# 8-byte count (compressed payload only).
for _section in ("TOKENS", "FIELDS", "FIELDSETS", "PATHS", "SPECS"):
    case(f"corrupted_{_section.lower()}.usdc")(corrupt_section(_section))
    case(f"corrupted_{_section.lower()}_payload.usdc")(corrupt_section(_section, keep=8))


def array_count(count):
    """The arm's usdc with the element count stored before the mesh's raw points (888 of them,
    the first (0, 0.25, 0)) replaced by `count`."""
    def write():
        data = bytearray(usdc_bytes(base("arm")))
        head = (888).to_bytes(8, "little") + struct.pack("<3f", 0, 0.25, 0)
        at = data.index(head)
        assert data.find(head, at + 1) < 0
        data[at: at + 8] = count.to_bytes(8, "little")
        return bytes(data)
    return write


case("array_count_huge.usdc")(array_count(2 ** 61))
case("array_count_past_end.usdc")(array_count(100_000))
case("array_count_short.usdc")(array_count(887))


@case("ok_corrupted_point_data.usdc")
def _():
    """512 garbage bytes in the middle of the file, which is the mesh's raw (uncompressed) points:
    crate files carry no checksum, so neither usd-core nor curvenet can tell."""
    data = bytearray(usdc_bytes(base("arm")))
    mid = len(data) // 2
    data[mid: mid + 512] = garbage(512, "usdc-middle")
    return bytes(data)


@case("corrupted_toc_offset.usdc")
def _():
    """The bootstrap header's TOC offset (bytes 16..24) points far beyond the end of the file."""
    data = bytearray(usdc_bytes(base("arm")))
    data[16:24] = (2 ** 62).to_bytes(8, "little")
    return bytes(data)


@case("corrupted_sections.usdc")
def _():
    """Every byte of the table of contents, at the end of the file, flipped."""
    data = bytearray(usdc_bytes(base("arm")))
    toc = int.from_bytes(data[16:24], "little")
    for i in range(toc, len(data)):
        data[i] ^= 0x5A
    return bytes(data)


def usdz_bytes(name, payload):
    """A zip of one stored member `name` whose data starts on a 64-byte boundary, like a usdz."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
        pad = -(30 + len(name) + 4) % 64  # one padding extra field (id 0x1986, as USD writes)
        info.extra = struct.pack("<HH", 0x1986, pad) + b"\0" * pad
        z.writestr(info, payload)
    return buf.getvalue()


@case("garbage.usdz")
def _():
    return garbage(4096, "usdz")


@case("zip_of_garbage.usdz")
def _():
    """A well-formed package whose one member is a .usdc full of garbage."""
    return usdz_bytes("arm.usdc", b"PXR-USDC" + garbage(4088, "usdz-member"))


@case("truncated_half.usdz")
def _():
    data = usdz_bytes("arm.usdc", usdc_bytes(base("arm")))
    return data[: len(data) // 2]


@case("no_mesh.usda")
def _():
    layer = Sdf.Layer.CreateAnonymous(".usda")
    Sdf.PrimSpec(layer, "World", Sdf.SpecifierDef, "Xform")
    layer.defaultPrim = "World"
    layer.startTimeCode, layer.endTimeCode = 1, 10
    return usda_bytes(layer)


@case("only_skeleton.usda")
def _():
    """The arm without its Mesh: a skeleton, an animation, a curvenet with a dangling surface."""
    layer = base()
    del prim(layer, ROOT).nameChildren["Mesh"]
    return usda_bytes(layer)


# Wrong attribute types.

text_case("points_as_float_array.usda", lambda l: retype(
    l, MESH, "points", Sdf.ValueTypeNames.FloatArray, Vt.FloatArray([c for p in get(l, MESH, "points") for c in p])))
text_case("face_vertex_indices_as_float_array.usda", lambda l: retype(
    l, MESH, "faceVertexIndices", Sdf.ValueTypeNames.FloatArray, Vt.FloatArray(list(get(l, MESH, "faceVertexIndices")))))
text_case("skeleton_joints_as_string.usda", lambda l: retype(
    l, SKEL, "joints", Sdf.ValueTypeNames.String, "shoulder shoulder/elbow shoulder/elbow/wrist"))
text_case("animation_joints_as_string.usda", lambda l: retype(
    l, ANIM, "joints", Sdf.ValueTypeNames.String, "shoulder shoulder/elbow"))
text_case("joint_weights_as_int_array.usda", lambda l: retype(
    l, MESH, JW, Sdf.ValueTypeNames.IntArray, Vt.IntArray([round(w) for w in get(l, MESH, JW)])))
text_case("joint_indices_as_float_array.usda", lambda l: retype(
    l, MESH, JI, Sdf.ValueTypeNames.FloatArray, Vt.FloatArray(list(get(l, MESH, JI)))))
text_case("bind_transforms_as_matrix3d_array.usda", lambda l: retype(
    l, SKEL, "bindTransforms", Sdf.ValueTypeNames.Matrix3dArray, Vt.Matrix3dArray([Gf.Matrix3d(1)] * 3)))
text_case("spline_indices_as_float_array.usda", lambda l: retype(
    l, NET, "curvenet:splineIndices", Sdf.ValueTypeNames.FloatArray,
    Vt.FloatArray(list(get(l, NET, "curvenet:splineIndices")))))
text_case("basis_unknown_token.usda", lambda l: add_attr(
    l, NET, "curvenet:basis", Sdf.ValueTypeNames.Token, "bspline", uniform=True))
text_case("deformer_unknown_token.usda", lambda l: put(l, NET, "curvenet:deformer", "lattice"))
text_case("dropoff_as_string.usda", lambda l: retype(
    l, NET, "curvenet:wire:dropoffDistance", Sdf.ValueTypeNames.String, "0.35"))
text_case("adjustment_knot_as_float.usda", lambda l: retype(
    l, ADJUST, "curvenet:adjust:knot", Sdf.ValueTypeNames.Float, 0.0))


# Missing or dangling relationships.

text_case("skeleton_rel_to_nothing.usda", lambda l: retarget(l, MESH, "skel:skeleton", "/Arm/NoSuchSkel"))
text_case("skeleton_rel_to_mesh.usda", lambda l: retarget(l, MESH, "skel:skeleton", MESH))
text_case("skeleton_rel_to_property.usda", lambda l: retarget(l, MESH, "skel:skeleton", SKEL + ".joints"))
text_case("curvenet_skeleton_rel_to_nothing.usda", lambda l: retarget(l, NET, "skel:skeleton", "/Arm/NoSuchSkel"))
text_case("animation_source_to_nothing.usda", lambda l: retarget(l, SKEL, "skel:animationSource", "/Arm/NoSuchAnim"))
text_case("animation_source_to_mesh.usda", lambda l: retarget(l, SKEL, "skel:animationSource", MESH))
text_case("surface_to_nothing.usda", lambda l: retarget(l, NET, "curvenet:surface", "/Arm/NoSuchMesh"))
text_case("surface_to_skeleton.usda", lambda l: retarget(l, NET, "curvenet:surface", SKEL))
text_case("surface_two_targets.usda", lambda l: retarget(l, NET, "curvenet:surface", MESH, MESH + "2"))


@case("wire_without_surface.usda")
def _():
    layer = base()
    spec = prim(layer, NET)
    spec.RemoveProperty(spec.properties["curvenet:surface"])
    return usda_bytes(layer)


@case("adjustment_without_curvenet.usda")
def _():
    layer = base()
    spec = prim(layer, ADJUST)
    spec.RemoveProperty(spec.properties["curvenet:adjust:curvenet"])
    return usda_bytes(layer)


text_case("adjustment_to_mesh.usda", lambda l: retarget(l, ADJUST, "curvenet:adjust:curvenet", MESH))
# In the ring's splines [0, 4, 5, 1, ...], index 4 is knot 0's tangent handle.
text_case("adjustment_knot_is_tangent.usda", lambda l: put(l, ADJUST, "curvenet:adjust:knot", 4))
text_case("adjustment_knot_out_of_range.usda", lambda l: put(l, ADJUST, "curvenet:adjust:knot", 99))
text_case("adjustment_knot_negative.usda", lambda l: put(l, ADJUST, "curvenet:adjust:knot", -2))


# Joints the skeleton does not have.

text_case("animation_joint_unknown.usda", lambda l: put(
    l, ANIM, "joints", Vt.TokenArray(["shoulder", "shoulder/knee"])))
text_case("mesh_skel_joints_unknown.usda", lambda l: add_attr(
    l, MESH, "skel:joints", Sdf.ValueTypeNames.TokenArray,
    Vt.TokenArray(["shoulder", "shoulder/elbow", "hip"]), uniform=True))
text_case("joint_index_out_of_range.usda", lambda l: edit_array(l, MESH, JI, 5, 7))
text_case("joint_index_negative.usda", lambda l: edit_array(l, MESH, JI, 5, -1))


# NaN and infinity.

text_case("points_nan.usda", lambda l: edit_array(l, MESH, "points", 5, Gf.Vec3f(NAN, 0, 0)))
text_case("curvenet_points_inf.usda", lambda l: edit_array(l, NET, "points", 2, Gf.Vec3f(0, INF, 0)))
text_case("mesh_translate_nan.usda", lambda l: translate(l, MESH, (NAN, 0, 0)))
text_case("skeleton_translate_inf.usda", lambda l: translate(l, SKEL, (0, INF, 0)))
text_case("root_translate_nan.usda", lambda l: translate(l, ROOT, (0, 0, NAN)))
text_case("adjustment_translate_nan.usda", lambda l: l.SetTimeSample(
    attr(l, ADJUST, "xformOp:translate").path, 24, Gf.Vec3d(0, NAN, 0)))
text_case("bind_transforms_nan.usda", lambda l: edit_array(
    l, SKEL, "bindTransforms", 1, Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(NAN, 0, 0))))
text_case("rest_transforms_inf.usda", lambda l: edit_array(
    l, SKEL, "restTransforms", 2, Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(INF, 0, 0))))
text_case("geom_bind_transform_nan.usda", lambda l: put(
    l, MESH, "primvars:skel:geomBindTransform", Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, NAN, 0))))
text_case("joint_weights_nan.usda", lambda l: edit_array(l, MESH, JW, 3, NAN))
text_case("curvenet_joint_weights_inf.usda", lambda l: edit_array(l, NET, JW, 0, INF))
text_case("animation_rotation_nan.usda", lambda l: edit_sample(
    l, ANIM, "rotations", 3, 1, Gf.Quatf(NAN, 0, 0, 0)))
text_case("animation_translation_inf.usda", lambda l: put(
    l, ANIM, "translations", Vt.Vec3fArray([Gf.Vec3f(0, 0, 0), Gf.Vec3f(INF, 0, 0)])))
text_case("animation_scale_nan.usda", lambda l: put(
    l, ANIM, "scales", Vt.Vec3hArray([Gf.Vec3h(1, 1, 1), Gf.Vec3h(1, NAN, 1)])))
text_case("wire_dropoff_nan.usda", lambda l: put(l, NET, "curvenet:wire:dropoffDistance", NAN))


def _skeleton_nan_at_frame_30(layer):
    """Frames 1..29 and 31..48 are fine; frame 30 is not, so the bake fails part-way."""
    translate(layer, SKEL, (0, 0, 0))
    path = attr(layer, SKEL, "xformOp:translate").path
    for t, v in ((1, (0, 0, 0)), (29, (0, 0, 0)), (30, (NAN, 0, 0)), (31, (0, 0, 0)), (48, (0, 0, 0))):
        layer.SetTimeSample(path, t, Gf.Vec3d(*v))


text_case("skeleton_translate_nan_at_frame_30.usda", _skeleton_nan_at_frame_30)


def _rotations_as_float3(layer):
    spec = attr(layer, ANIM, "rotations")
    samples = {t: layer.QueryTimeSample(spec.path, t) for t in layer.ListTimeSamplesForPath(spec.path)}
    new = retype(layer, ANIM, "rotations", Sdf.ValueTypeNames.Float3Array, None)
    new.ClearDefaultValue()
    for t, quats in samples.items():
        layer.SetTimeSample(new.path, t, Vt.Vec3fArray([Gf.Vec3f(q.GetImaginary()) for q in quats]))


text_case("animation_rotations_as_float3_array.usda", _rotations_as_float3)
text_case("animation_rotations_wrong_length.usda", lambda l: l.SetTimeSample(
    attr(l, ANIM, "rotations").path, 5, Vt.QuatfArray([Gf.Quatf(1, 0, 0, 0)])))


# Influence arrays of the wrong shape.

text_case("joint_weights_shorter_than_indices.usda", lambda l: put(
    l, MESH, JW, Vt.FloatArray(list(get(l, MESH, JW))[:-3])))


def _drop_last_point_influences(layer):
    for name in (JI, JW):
        values = get(layer, MESH, name)
        put(layer, MESH, name, type(values)(list(values)[:-2]))


text_case("influences_shorter_than_points.usda", _drop_last_point_influences)
text_case("element_size_zero.usda", lambda l: [attr(l, MESH, n).SetInfo("elementSize", 0) for n in (JI, JW)])
text_case("element_size_negative.usda", lambda l: [attr(l, MESH, n).SetInfo("elementSize", -2) for n in (JI, JW)])
text_case("element_size_mismatch.usda", lambda l: attr(l, MESH, JW).SetInfo("elementSize", 1))
text_case("joint_weights_without_indices.usda", lambda l: prim(l, MESH).RemoveProperty(
    prim(l, MESH).properties[JI]))
text_case("influences_uniform_interpolation.usda", lambda l: [
    attr(l, MESH, n).SetInfo("interpolation", "uniform") for n in (JI, JW)])


# Face topology.

text_case("face_index_out_of_range.usda", lambda l: edit_array(l, MESH, "faceVertexIndices", 7, 100000))
text_case("face_index_negative.usda", lambda l: edit_array(l, MESH, "faceVertexIndices", 7, -3))
# Counts are rewritten so that they still sum to the number of indices: only the named fault remains.
text_case("face_count_two.usda", lambda l: put(
    l, MESH, "faceVertexCounts", Vt.IntArray([2, 2] + list(get(l, MESH, "faceVertexCounts"))[1:])))
text_case("face_count_negative.usda", lambda l: put(
    l, MESH, "faceVertexCounts", Vt.IntArray([-4, 12] + list(get(l, MESH, "faceVertexCounts"))[2:])))
text_case("face_counts_sum_mismatch.usda", lambda l: put(
    l, MESH, "faceVertexCounts", Vt.IntArray(list(get(l, MESH, "faceVertexCounts"))[:-1])))


# Curvenet spline indices.

text_case("spline_index_out_of_range.usda", lambda l: edit_array(
    l, NET, "curvenet:splineIndices", 6, len(get(l, NET, "points"))))
text_case("spline_index_negative.usda", lambda l: edit_array(l, NET, "curvenet:splineIndices", 6, -1))
text_case("spline_indices_not_multiple_of_4.usda", lambda l: put(
    l, NET, "curvenet:splineIndices", Vt.IntArray(list(get(l, NET, "curvenet:splineIndices"))[:-1])))


# Wire deformer parameters.

text_case("wire_dropoff_zero.usda", lambda l: put(l, NET, "curvenet:wire:dropoffDistance", 0.0))
text_case("wire_dropoff_negative.usda", lambda l: put(l, NET, "curvenet:wire:dropoffDistance", -0.35))


# Profile deformer parameters and binding (the wire shot switched to the profile deformer).

def _profile(layer):
    put(layer, NET, "curvenet:deformer", "profile")


def _profile_with(edit):
    def case(layer):
        _profile(layer)
        edit(layer)
    return case


text_case("profile_dropoff_negative.usda", _profile_with(lambda l: add_attr(
    l, NET, "curvenet:profile:dropoffDistance", Sdf.ValueTypeNames.Float, -1.0)))
text_case("profile_samples_per_spline_zero.usda", _profile_with(lambda l: add_attr(
    l, NET, "curvenet:samplesPerSpline", Sdf.ValueTypeNames.Int, 0, uniform=True)))
text_case("profile_knots_far_from_surface.usda", _profile_with(lambda l: put(
    l, NET, "points", Vt.Vec3fArray([p + Gf.Vec3f(0, 5, 0) for p in get(l, NET, "points")]))))
text_case("wire_spline_dropoffs_wrong_length.usda", lambda l: add_attr(
    l, NET, "curvenet:wire:splineDropoffDistances", Sdf.ValueTypeNames.FloatArray, Vt.FloatArray([0.3, 0.3])))


# Stage metadata: the frame range and time scale.

def metadata(**fields):
    def edit(layer):
        for k, v in fields.items():
            setattr(layer, k, v)
    return edit


text_case("end_time_code_huge.usda", metadata(endTimeCode=1e15))
text_case("end_time_code_overflow.usda", metadata(endTimeCode=1e19))
text_case("end_time_code_inf.usda", metadata(endTimeCode=INF))
text_case("end_time_code_nan.usda", metadata(endTimeCode=NAN))
text_case("time_range_reversed.usda", metadata(startTimeCode=48, endTimeCode=1))
text_case("time_codes_per_second_zero.usda", metadata(timeCodesPerSecond=0))
text_case("time_codes_per_second_nan.usda", metadata(timeCodesPerSecond=NAN))


# Composition: sublayers that are missing, unreadable or cyclic, and reference cycles.

def sublayers(*paths, content=True):
    def write():
        layer = base() if content else Sdf.Layer.CreateAnonymous(".usda")
        layer.subLayerPaths = list(paths) + list(layer.subLayerPaths)
        if not content:
            layer.startTimeCode, layer.endTimeCode = 1, 4
        return usda_bytes(layer)
    return write


case("missing_sublayer.usda")(sublayers("./no_such_layer.usda", content=False))
case("missing_sublayer_with_content.usda")(sublayers("./no_such_layer.usda"))
case("garbage_sublayer_with_content.usda")(sublayers("./binary_garbage.usda"))
case("sublayer_cycle.usda")(sublayers("./sublayer_cycle.usda", content=False))


@case("reference_cycle.usda")
def _():
    layer = Sdf.Layer.CreateAnonymous(".usda")
    a = Sdf.PrimSpec(layer, "A", Sdf.SpecifierDef, "Xform")
    b = Sdf.PrimSpec(layer, "B", Sdf.SpecifierDef, "Mesh")
    a.referenceList.explicitItems = [Sdf.Reference(primPath="/B")]
    b.referenceList.explicitItems = [Sdf.Reference(primPath="/A")]
    return usda_bytes(layer)


# Not errors for a bake (see the test for what should happen instead).

def _empty_curvenet(layer):
    put(layer, NET, "curvenet:splineIndices", Vt.IntArray())


# The animator's adjustment then names a knot that no longer exists: an error.
text_case("adjustment_on_empty_curvenet.usda", _empty_curvenet)


def _empty_curvenet_alone(layer):
    """A wire curvenet with no splines and nothing adjusting it."""
    _empty_curvenet(layer)
    del prim(layer, ROOT).nameChildren["ElbowTopAdjust"]


text_case("ok_empty_curvenet.usda", _empty_curvenet_alone)


def _knots_far(layer):
    put(layer, NET, "points", Vt.Vec3fArray([p + Gf.Vec3f(0, 5, 0) for p in get(layer, NET, "points")]))


text_case("ok_knots_far_from_surface.usda", _knots_far)


def _duplicate_knots(layer):
    """The top splines end on a copy of the ring's top knot (a new last point, at the position of
    point 0) instead of sharing index 0: two coincident, unmerged knots."""
    points = list(get(layer, NET, "points"))
    put(layer, NET, "points", Vt.Vec3fArray(points + [points[0]]))
    idx = [len(points) if i == 0 and s >= 16 else i for s, i in enumerate(get(layer, NET, "curvenet:splineIndices"))]
    put(layer, NET, "curvenet:splineIndices", Vt.IntArray(idx))
    for name in (JI, JW, "widths"):
        values = list(get(layer, NET, name))
        n = len(values) // len(points)
        put(layer, NET, name, type(get(layer, NET, name))(values + values[:n]))


text_case("ok_duplicate_knots.usda", _duplicate_knots)
text_case("ok_profile_deformer.usda", lambda l: put(l, NET, "curvenet:deformer", "profile"))


def _empty_mesh(layer):
    """No points and no faces (and so no influences): valid USD, with nothing to deform."""
    for name in ("points", "faceVertexCounts", "faceVertexIndices", JI, JW, "extent"):
        put(layer, MESH, name, type(get(layer, MESH, name))())


text_case("ok_empty_mesh.usda", _empty_mesh)
text_case("ok_degenerate_mesh.usda", lambda l: put(
    l, MESH, "points", Vt.Vec3fArray([get(l, MESH, "points")[0]] * len(get(l, MESH, "points")))))


# --- writing ----------------------------------------------------------------------------------

def make(into):
    """Writes every case into directory `into`; returns the names written."""
    into = Path(into)
    for name, write in CASES.items():
        path = into / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
        data = write()
        if data is None:
            path.mkdir()
            (path / "README").write_text(
                "A directory named like a layer: `curvenet bake` must refuse it in one line.\n")
        else:
            path.write_bytes(data)
    return sorted(CASES)


def stale(into=HERE):
    """The names whose checked-in file differs from a fresh generation, plus strays and missing."""
    with tempfile.TemporaryDirectory() as d:
        make(d)
        fresh = {p.name for p in Path(d).iterdir()}
        present = {p.name for p in Path(into).iterdir()} - NOT_CASES
        bad = sorted(present ^ fresh)
        for name in sorted(fresh & present):
            a, b = Path(d) / name, Path(into) / name
            if a.is_dir():
                same = b.is_dir() and not filecmp.dircmp(a, b).diff_files and \
                    sorted(os.listdir(a)) == sorted(os.listdir(b))
            else:
                same = b.is_file() and a.read_bytes() == b.read_bytes()
            if not same:
                bad.append(name)
        return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="report stale files and exit 1; write nothing")
    args = ap.parse_args()
    if args.check:
        bad = stale()
        for name in bad:
            print(f"stale: {name}")
        return 1 if bad else 0
    names = make(HERE)
    print(f"wrote {len(names)} cases to {HERE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
