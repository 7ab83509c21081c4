"""Shared set-up for the conformance tests against Pixar's usd-core.

The plugin path must be in the environment before pxr is first imported, so
it is set here, at collection time, ahead of every test module.
"""

import functools
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCHEMA_SOURCE = REPO / "schema" / "schema.usda"
PLUGIN_DIR = REPO / "usd_plugin" / "curvenet" / "resources"
REGEN_SCRIPT = REPO / "tools" / "regen_schema.py"
SCHEMA_TYPES = ("Curvenet", "CurvenetAdjustment")

os.environ["PXR_PLUGINPATH_NAME"] = os.pathsep.join(
    p for p in (str(PLUGIN_DIR), os.environ.get("PXR_PLUGINPATH_NAME")) if p)

from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, UsdValidation, Vt  # noqa: E402


def run_regen(*args):
    """Run tools/regen_schema.py with this interpreter; return the process."""
    return subprocess.run([sys.executable, str(REGEN_SCRIPT), *map(str, args)],
                          capture_output=True, text=True)


@functools.lru_cache(maxsize=None)
def source_layer():
    """The schema source opened as a bare layer: its usdGeom sublayer is not
    composed, so it holds exactly what schema.usda declares. Cached, which
    also keeps the layer (and so its specs) alive."""
    layer = Sdf.Layer.OpenAsAnonymous(str(SCHEMA_SOURCE))
    assert layer, f"cannot open {SCHEMA_SOURCE}"
    return layer


def source_specs():
    """{type name: Sdf.PrimSpec} for the classes declared in the schema source."""
    return {p.name: p for p in source_layer().rootPrims if p.name != "GLOBAL"}


# CI must not pass by skipping: a skipped test is a test that did not run, and a green run with
# skips can hide a broken install (no chromium: the editor's browser tests skip; a binary built
# without OpenSubdiv: the refine tests skip). So any skip fails the run, unless its node id (as
# `-rs` prints it from the repository root: `tests/conformance/test_x.py::test_y`, or the file
# alone for a module skipped whole) is listed here with why skipping it is legitimate in a
# correct CI environment. Empty: none is
# (tests/run_all.sh installs chromium, playwright comes with tests/requirements.txt, and the
# binary under test is built with OpenSubdiv). xfail is not a skip: test_malformed's strict
# xfails record known mishandlings and fail the run once fixed.
ALLOWED_SKIPS: dict[str, str] = {}

_skipped: list[tuple[str, str]] = []


def _skip_reason(report):
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _note_skip(report):
    # An xfail is reported as skipped with `wasxfail`: it is no skip.
    if report.skipped and not hasattr(report, "wasxfail") \
            and report.nodeid not in ALLOWED_SKIPS:
        _skipped.append((report.nodeid, _skip_reason(report)))


def pytest_collectreport(report):
    """A module skipped at collection (`pytest.skip(allow_module_level=True)`, `importorskip`)."""
    _note_skip(report)


def pytest_runtest_logreport(report):
    _note_skip(report)


def pytest_sessionfinish(session, exitstatus):
    """Fails an otherwise passing run that skipped a test not in ALLOWED_SKIPS."""
    if _skipped and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter):
    if _skipped:
        terminalreporter.section("skips fail the conformance run", red=True)
        for nodeid, reason in _skipped:
            terminalreporter.line(f"SKIPPED (not allowed) {nodeid}: {reason}", red=True)
        terminalreporter.line(
            "Install what the skipped tests need (tests/run_all.sh does), or, if a skip is "
            "legitimate, add its node id with the reason to ALLOWED_SKIPS in "
            "tests/conformance/conftest.py.", red=True)


def pytest_generate_tests(metafunc):
    """A test asking for `schema_property` runs once per property declared
    in the schema source, getting (type name, Sdf.PropertySpec)."""
    if "schema_property" in metafunc.fixturenames:
        props = [(t, spec) for t, prim in sorted(source_specs().items())
                 for spec in prim.properties]
        metafunc.parametrize("schema_property", props,
                             ids=[f"{t}.{s.name}" for t, s in props])


@pytest.fixture(scope="session")
def schema_specs():
    specs = source_specs()
    assert sorted(specs) == sorted(SCHEMA_TYPES)
    return specs


def new_stage():
    """An in-memory stage with the metadata Pixar's validators ask for."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.LinearUnits.centimeters)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(1)
    return stage


# A two-joint chain along +x: "root" at the origin, "root/arm" at x = 1.
JOINTS = ["root", "root/arm"]
BIND = [Gf.Matrix4d(1), Gf.Matrix4d().SetTranslate(Gf.Vec3d(1, 0, 0))]
REST_LOCAL = [Gf.Matrix4d(1), Gf.Matrix4d().SetTranslate(Gf.Vec3d(1, 0, 0))]

# One bezier spline from x = 0 to x = 2: knot, tangent, tangent, knot, with
# two influences per point (index, weight) and the arm taking over along it.
NET_POINTS = [(0, 0, 0), (0.5, 0, 0), (1.5, 0, 0), (2, 0, 0)]
NET_SPLINES = [0, 1, 2, 3]
NET_INFLUENCES = [((0, 1.0), (1, 0.0)), ((0, 0.5), (1, 0.5)),
                  ((1, 1.0), (0, 0.0)), ((1, 1.0), (0, 0.0))]


def build_rig(stage, with_animation=True, bind_api=True):
    """Author a small skinned rig; return {role: prim}.

    /Rig (SkelRoot, default prim)
      Skel (Skeleton, two joints; skel:animationSource -> Anim)
      Anim (SkelAnimation: the root moves up by 1, the arm turns 90 degrees
            about +z, both at time 1)
      Body (Mesh, one quad, bound rigidly to the root joint)
      Net  (Curvenet over Body, SkelBindingAPI, two vertex influences each)
      Adjust (CurvenetAdjustment on knot 3 of Net)
    """
    root = UsdSkel.Root.Define(stage, "/Rig")
    stage.SetDefaultPrim(root.GetPrim())

    skel = UsdSkel.Skeleton.Define(stage, "/Rig/Skel")
    skel.CreateJointsAttr(JOINTS)
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray(BIND))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(REST_LOCAL))

    if with_animation:
        anim = UsdSkel.Animation.Define(stage, "/Rig/Anim")
        anim.CreateJointsAttr(JOINTS)
        quat = Gf.Quatf(1, 0, 0, 0)
        turn = Gf.Rotation(Gf.Vec3d(0, 0, 1), 90).GetQuat()
        turn = Gf.Quatf(turn.GetReal(), Gf.Vec3f(turn.GetImaginary()))
        anim.CreateScalesAttr(Vt.Vec3hArray([(1, 1, 1), (1, 1, 1)]))
        tr, rot = anim.CreateTranslationsAttr(), anim.CreateRotationsAttr()
        tr.Set(Vt.Vec3fArray([(0, 0, 0), (1, 0, 0)]), 0)
        tr.Set(Vt.Vec3fArray([(0, 1, 0), (1, 0, 0)]), 1)
        rot.Set(Vt.QuatfArray([quat, quat]), 0)
        rot.Set(Vt.QuatfArray([quat, turn]), 1)
        UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel() \
            .SetTargets([anim.GetPath()])

    mesh = UsdGeom.Mesh.Define(stage, "/Rig/Body")
    mesh.CreatePointsAttr([(0, -1, 0), (2, -1, 0), (2, 1, 0), (0, 1, 0)])
    mesh.CreateFaceVertexCountsAttr([4])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    mesh.CreateExtentAttr(mesh.ComputeExtent(mesh.GetPointsAttr().Get()))
    mesh_binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    mesh_binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    mesh_binding.CreateJointIndicesPrimvar(True, 1).Set([0])
    mesh_binding.CreateJointWeightsPrimvar(True, 1).Set([1.0])
    mesh_binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1))

    net_prim = stage.DefinePrim("/Rig/Net", "Curvenet")
    net = UsdGeom.Points(net_prim)
    net.CreatePointsAttr(NET_POINTS)
    net.CreateWidthsAttr([0.1] * len(NET_POINTS))
    net.CreateExtentAttr(
        UsdGeom.Points.ComputeExtent(NET_POINTS, [0.1] * len(NET_POINTS)))
    net_prim.GetAttribute("curvenet:splineIndices").Set(NET_SPLINES)
    net_prim.GetRelationship("curvenet:surface").SetTargets([mesh.GetPath()])
    indices = [j for infl in NET_INFLUENCES for j, _ in infl]
    weights = [w for infl in NET_INFLUENCES for _, w in infl]
    if bind_api:
        binding = UsdSkel.BindingAPI.Apply(net_prim)
        binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
        binding.CreateJointIndicesPrimvar(False, 2).Set(indices)
        binding.CreateJointWeightsPrimvar(False, 2).Set(weights)
        binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
    else:  # the same data without the API schema, which UsdSkel requires
        api = UsdGeom.PrimvarsAPI(net_prim)
        for name, type_name, value in (
                ("skel:jointIndices", Sdf.ValueTypeNames.IntArray, indices),
                ("skel:jointWeights", Sdf.ValueTypeNames.FloatArray, weights)):
            pv = api.CreatePrimvar(name, type_name, UsdGeom.Tokens.vertex, 2)
            pv.Set(value)

    adjust_prim = stage.DefinePrim("/Rig/Adjust", "CurvenetAdjustment")
    adjust = UsdGeom.Xformable(adjust_prim)
    adjust.AddTranslateOp().Set(Gf.Vec3d(0, 0.1, 0))
    adjust.AddRotateXYZOp().Set(Gf.Vec3f(0, 0, 10))
    adjust.AddScaleOp().Set(Gf.Vec3f(1, 1, 1))
    adjust_prim.GetRelationship("curvenet:adjust:curvenet") \
        .SetTargets([net_prim.GetPath()])
    adjust_prim.GetAttribute("curvenet:adjust:knot").Set(3)

    return {"root": root.GetPrim(), "skel": skel.GetPrim(),
            "mesh": mesh.GetPrim(), "net": net_prim, "adjust": adjust_prim}


def validation_errors(stage):
    """Run every validator registered with usd-core; return (validators, errors)."""
    registry = UsdValidation.ValidationRegistry()
    validators = registry.GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return validators, [e for e in errors if not e.HasNoError()]


def new_bake_findings(source, baked):
    """What Pixar's validators find on the stage `baked` (a bake of the file `source`) that they
    find neither on the source nor on UsdSkel.BakeSkinning's bake of it. Both bakes retype the
    SkelRoot as an Xform, and the prims below it keep SkelBindingAPI applied (deleting it would
    be a finding of its own: a binding property without its API)."""
    _, before = validation_errors(Usd.Stage.Open(str(source)))
    pixar = Usd.Stage.Open(str(source))
    pixar.SetEditTarget(pixar.GetSessionLayer())
    assert UsdSkel.BakeSkinning(pixar.Traverse())
    _, theirs = validation_errors(pixar)
    key = lambda e: (e.GetIdentifier(), e.GetMessage())
    known = {key(e) for e in before + theirs}
    return [e for e in validation_errors(baked)[1] if key(e) not in known]


def describe(errors):
    return "\n".join(f"{e.GetIdentifier()}: {e.GetMessage()}" for e in errors)


# Fixtures: tests reach the helpers above through these, not by importing
# conftest.

@pytest.fixture
def stage():
    return new_stage()


@pytest.fixture
def rig(stage):
    """(stage, prims) for the rig of build_rig()."""
    return stage, build_rig(stage)


@pytest.fixture(scope="session")
def rig_builder():
    return build_rig


@pytest.fixture(scope="session")
def validate():
    return validation_errors


@pytest.fixture(scope="session")
def describe_errors():
    return describe


@pytest.fixture(scope="session")
def regen():
    return run_regen


@pytest.fixture(scope="session")
def paths():
    """Where the schema source, the plugin and the regen script live."""
    from types import SimpleNamespace

    return SimpleNamespace(repo=REPO, schema=SCHEMA_SOURCE, plugin=PLUGIN_DIR,
                           regen=REGEN_SCRIPT)
