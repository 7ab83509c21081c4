"""`curvenet refine`: a uniformly refined cage as a layer over the stage, read back by usd-core.

The whole file is skipped when the binary under test was built without OpenSubdiv: such a
build answers `curvenet refine` with exit code 2 and a message naming the `opensubdiv` feature
(whatever the other arguments), which is what `_has_opensubdiv` looks for. The skip fails the
conformance run (conftest.py allows none): tests/run_all.sh builds the binary with OpenSubdiv.
"""

import json
import shutil

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

import curvenet_cli as cli


def _has_opensubdiv():
    proc = cli.run("refine", "no-such-stage.usda", "--level", "1", "-o", "no-such-out.usda",
                   check=False)
    return not (proc.returncode == 2 and "opensubdiv" in proc.stderr)


pytestmark = pytest.mark.skipif(not _has_opensubdiv(),
                                reason="curvenet was built without the opensubdiv feature")

CREASE_SHARPNESS = 2.5


def write_cube(path):
    """The 8-point, 6-quad Catmull-Clark cube with a semi-sharp crease along two edges, a corner,
    vertex / uniform / face-varying primvars, normals, and a second points sample at time 1
    (the cube scaled by 2)."""
    stage = Usd.Stage.CreateNew(str(path))
    mesh = UsdGeom.Mesh.Define(stage, "/Cube")
    pts = [Gf.Vec3f(x, y, z) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    mesh.CreatePointsAttr(Vt.Vec3fArray(pts))
    mesh.GetPointsAttr().Set(Vt.Vec3fArray([p * 2 for p in pts]), 1.0)
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr([i for f in faces for i in f])
    mesh.CreateSubdivisionSchemeAttr("catmullClark")
    mesh.CreateCreaseIndicesAttr([0, 1, 3])
    mesh.CreateCreaseLengthsAttr([3])
    mesh.CreateCreaseSharpnessesAttr([CREASE_SHARPNESS])
    mesh.CreateCornerIndicesAttr([6])
    mesh.CreateCornerSharpnessesAttr([10.0])
    mesh.CreateNormalsAttr(Vt.Vec3fArray([p.GetNormalized() for p in pts]))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    pv = UsdGeom.PrimvarsAPI(mesh)
    pv.CreatePrimvar("temperature", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex).Set(
        Vt.FloatArray([p[0] for p in pts]))
    pv.CreatePrimvar("faceId", Sdf.ValueTypeNames.IntArray, UsdGeom.Tokens.uniform).Set(Vt.IntArray(range(6)))
    pv.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying).Set(
        Vt.Vec2fArray([Gf.Vec2f(i % 2, i // 2 % 2) for i in range(24)]))
    stage.SetDefaultPrim(mesh.GetPrim())
    stage.GetRootLayer().Save()
    return path


def edges(counts, indices):
    out, at = set(), 0
    for n in counts:
        f = indices[at:at + n]
        out.update(tuple(sorted((f[i], f[(i + 1) % n]))) for i in range(n))
        at += n
    return out


@pytest.fixture
def cube(tmp_path):
    return write_cube(tmp_path / "cube.usda")


def refine(stage, level, out, *extra):
    proc = cli.run("refine", stage, "--level", level, "-o", out, "--json", *extra)
    return json.loads(proc.stdout), proc.stderr


@pytest.mark.parametrize("level", [1, 2, 3])
def test_cube_refines_to_the_predicted_topology(cube, tmp_path, level):
    out = tmp_path / f"cube_l{level}.usda"
    report, _ = refine(cube, level, out)
    src_stage = Usd.Stage.Open(str(cube))
    src = UsdGeom.Mesh(src_stage.GetPrimAtPath("/Cube"))
    v = len(src.GetPointsAttr().Get())
    counts, indices = list(src.GetFaceVertexCountsAttr().Get()), list(src.GetFaceVertexIndicesAttr().Get())
    e, f = len(edges(counts, indices)), len(counts)
    for _ in range(level):  # Catmull-Clark on a closed quad mesh: V' = V + E + F, E' = 2E + 4F
        v, e, f = v + e + f, 2 * e + 4 * f, 4 * f
    stage = cli.open_fresh(out)  # kept: a prim does not keep its stage alive
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Cube"))
    pts = mesh.GetPointsAttr().Get()
    assert len(mesh.GetFaceVertexCountsAttr().Get()) == f == 6 * 4 ** level
    assert len(pts) == v
    assert max(mesh.GetFaceVertexIndicesAttr().Get()) == v - 1
    assert mesh.GetSubdivisionSchemeAttr().Get() == "catmullClark"
    assert report["meshes"][0]["points"] == v and report["meshes"][0]["faces"] == f
    # Positions are linear in the cage: the cage scaled by 2 at time 1 refines to twice the points.
    assert cli.max_distance([Gf.Vec3d(p) * 2 for p in pts],
                            [Gf.Vec3d(p) for p in mesh.GetPointsAttr().Get(1.0)]) < 1e-5
    lo, hi = mesh.GetExtentAttr().Get()
    assert all(lo[i] <= min(p[i] for p in pts) + 1e-6 and hi[i] >= max(p[i] for p in pts) - 1e-6
               for i in range(3))


def test_primvars_follow_the_points_or_are_blocked_with_a_warning(cube, tmp_path):
    out = tmp_path / "cube_l2.usda"
    report, stderr = refine(cube, 2, out)
    stage = cli.open_fresh(out)  # kept: a prim does not keep its stage alive
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Cube"))
    n, faces = len(mesh.GetPointsAttr().Get()), len(mesh.GetFaceVertexCountsAttr().Get())
    pv = UsdGeom.PrimvarsAPI(mesh)
    temp = pv.GetPrimvar("temperature").ComputeFlattened()
    assert len(temp) == n
    # The temperature is the cage's x, and the scheme's weights are affine: it is the refined x.
    pts = mesh.GetPointsAttr().Get()
    assert max(abs(t - p[0]) for t, p in zip(temp, pts)) < 1e-5
    face_id = pv.GetPrimvar("faceId").ComputeFlattened()
    assert len(face_id) == faces and sorted(set(face_id)) == list(range(6))
    normals = mesh.GetNormalsAttr().Get()
    assert len(normals) == n and all(abs(v.GetLength() - 1) < 1e-5 for v in normals)
    # Face-varying UVs cannot follow yet: blocked, reported on stderr and in the JSON.
    assert not pv.GetPrimvar("st").HasValue()
    assert "primvars:st" in stderr and "blocked" in stderr
    blocked = report["meshes"][0]["blocked"]
    assert [b["property"] for b in blocked] == ["primvars:st"]
    assert set(report["meshes"][0]["refined"]) >= {"normals", "primvars:temperature", "primvars:faceId"}
    # Nothing left behind whose length disagrees with the points.
    for p in pv.GetPrimvarsWithValues():
        if p.GetInterpolation() in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.varying):
            assert len(p.ComputeFlattened()) == n * p.GetElementSize(), p.GetName()


def test_a_uniform_primvar_of_the_wrong_length_is_blocked(cube, tmp_path):
    stage = Usd.Stage.Open(str(cube))
    UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/Cube")).GetPrimvar("faceId").Set(Vt.IntArray(range(4)))
    stage.GetRootLayer().Save()
    out = tmp_path / "cube_l1.usda"
    report, stderr = refine(cube, 1, out)
    blocked = {b["property"] for b in report["meshes"][0]["blocked"]}
    assert "primvars:faceId" in blocked and "primvars:faceId" in stderr
    refined = cli.open_fresh(out)
    assert not UsdGeom.PrimvarsAPI(refined.GetPrimAtPath("/Cube")).GetPrimvar("faceId").HasValue()


def test_creases_are_carried_with_their_refined_sharpness(cube, tmp_path):
    for level in (1, 2):
        out = tmp_path / f"crease_l{level}.usda"
        report, _ = refine(cube, level, out)
        stage = cli.open_fresh(out)
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Cube"))
        lengths = list(mesh.GetCreaseLengthsAttr().Get())
        sharp = list(mesh.GetCreaseSharpnessesAttr().Get())
        # Each crease edge is split in two per level, and OpenSubdiv takes one off its sharpness.
        assert len(lengths) == 2 * 2 ** level == report["meshes"][0]["creaseEdges"]
        assert all(s == pytest.approx(CREASE_SHARPNESS - level) for s in sharp)
        idx = mesh.GetCreaseIndicesAttr().Get()
        assert len(idx) == sum(lengths) and max(idx) < len(mesh.GetPointsAttr().Get())
        corners = mesh.GetCornerIndicesAttr().Get()
        assert len(corners) == 1 and mesh.GetCornerSharpnessesAttr().Get()[0] == pytest.approx(10.0)


def nearest(a, b):
    """For each point of a, the distance to the nearest of b; the largest of those."""
    bs = [Gf.Vec3d(q) for q in b]
    return max(min((Gf.Vec3d(p) - q).GetLength() for q in bs) for p in a)


def test_refined_cages_converge_on_the_limit_surface(cube, tmp_path):
    """Each level's points lie closer to the next level's: the cages close in on one surface."""
    pts = {}
    for level in (2, 3, 4):
        out = tmp_path / f"conv_l{level}.usdc"
        refine(cube, level, out)
        stage = cli.open_fresh(out)
        pts[level] = UsdGeom.Mesh(stage.GetPrimAtPath("/Cube")).GetPointsAttr().Get()
    d23, d34 = nearest(pts[2], pts[3]), nearest(pts[3], pts[4])
    assert 0 < d34 < d23


def test_refined_skinned_mesh_bakes_like_usdskel(tmp_path):
    out = tmp_path / "arm_refined.usda"
    report, _ = refine(cli.SKIN_SHOT, 1, out, "--mesh", "/Arm/Mesh")
    m = report["meshes"][0]
    assert {"primvars:skel:jointIndices", "primvars:skel:jointWeights"} <= set(m["refined"])
    stage = cli.open_fresh(out)
    mesh = stage.GetPrimAtPath("/Arm/Mesh")
    n = len(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    assert n == m["points"] > m["cagePoints"]
    binding = UsdSkel.BindingAPI(mesh)
    k = binding.GetJointIndicesPrimvar().GetElementSize()
    assert len(binding.GetJointIndicesAttr().Get()) == len(binding.GetJointWeightsAttr().Get()) == n * k
    baked = tmp_path / "arm_refined_baked.usdc"
    cli.run("bake", out, "-o", baked)
    ours = Usd.Stage.Open(str(baked))
    theirs = Usd.Stage.Open(str(out))
    theirs.SetEditTarget(theirs.GetSessionLayer())
    assert UsdSkel.BakeSkinning(theirs.Traverse())
    tol = 1e-5 * cli.diagonal(cli.world_points(stage, "/Arm/Mesh", Usd.TimeCode.Default()))
    moved = 0.0
    for t in cli.frames(stage):
        a, b = cli.world_points(ours, "/Arm/Mesh", t), cli.world_points(theirs, "/Arm/Mesh", t)
        assert len(a) == n
        assert cli.max_distance(a, b) <= tol, t
        moved = max(moved, cli.max_distance(a, cli.world_points(stage, "/Arm/Mesh", Usd.TimeCode.Default())))
    assert moved > 100 * tol, "the refined arm actually bends"


@pytest.mark.parametrize("level", [1, 2])
def test_cesium_man_refines_with_its_sixteen_influence_channels(tmp_path, level):
    """CesiumMan's skin has 4 influences per point (16 floats with their weights): OpenSubdiv's C
    shim refines at most 4 floats at a time and used to abort the process (SIGABRT) on it."""
    from test_authoring import MESH
    out = tmp_path / f"cesium_l{level}.usdc"
    report, _ = refine(cli.ASSETS / "CesiumMan.usdz", level, out, "--mesh", MESH)
    stage = cli.open_fresh(out)
    mesh = stage.GetPrimAtPath(MESH)
    n = len(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    assert n == report["meshes"][0]["points"] > report["meshes"][0]["cagePoints"]
    binding = UsdSkel.BindingAPI(mesh)
    k = binding.GetJointIndicesPrimvar().GetElementSize()
    weights = binding.GetJointWeightsAttr().Get()
    assert len(binding.GetJointIndicesAttr().Get()) == len(weights) == n * k
    sums = [sum(weights[i * k:(i + 1) * k]) for i in range(n)]
    assert max(abs(s - 1) for s in sums) < 1e-4, "refined weights still add up to one"
    # usd-core skins the refined character: every frame, finite.
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())


def test_refuses_to_write_over_its_input(cube):
    before = cube.read_bytes()
    proc = cli.run("refine", cube, "--level", "1", "-o", cube, check=False)
    assert proc.returncode == 2
    assert "input" in proc.stderr and str(cube.name) in proc.stderr
    assert cube.read_bytes() == before


def test_bad_requests_name_what_is_wrong(cube, tmp_path):
    proc = cli.run("refine", cube, "--level", "1", "-o", tmp_path / "x.usda", "--mesh", "/Nope",
                   check=False)
    assert proc.returncode == 1 and "/Nope" in proc.stderr and "not a Mesh" in proc.stderr
    # The arm's mesh is authored with subdivisionScheme = none: nothing to refine by default.
    proc = cli.run("refine", cli.EXAMPLE_SHOT, "--level", "1", "-o", tmp_path / "y.usda", check=False)
    assert proc.returncode == 1 and "--mesh" in proc.stderr
    proc = cli.run("refine", cube, "--level", "99", "-o", tmp_path / "z.usda", check=False)
    assert proc.returncode == 2 and "--level" in proc.stderr
    assert not any(tmp_path.glob("[xyz].usda"))


def test_output_sublayers_the_input_relatively(cube, tmp_path):
    sub = tmp_path / "out"
    sub.mkdir()
    report, _ = refine(cube, 1, sub / "cube_l1.usda")
    assert report["sublayer"] == "../cube.usda"
    moved = tmp_path / "moved"
    shutil.copytree(tmp_path, moved, ignore=shutil.ignore_patterns("moved"))
    stage = Usd.Stage.Open(str(moved / "out" / "cube_l1.usda"))
    assert len(UsdGeom.Mesh(stage.GetPrimAtPath("/Cube")).GetFaceVertexCountsAttr().Get()) == 24
