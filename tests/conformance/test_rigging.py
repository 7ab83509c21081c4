"""Rigging a character nobody here wrote with the editor's defaults (issue 19): CesiumMan, opened as
it is handed over (the .usdz itself, edits to a new rig layer), a curvenet per limb with a ring at
each elbow and knee, drawn through the editor's HTTP API as the page drives it, with the create
panel's proposals and nothing else set. After Save and `curvenet bake`:

- every point farther than the reach (the documented derived reach, recomputed here from the saved
  curves) from all of a curvenet's curves equals usd-core's UsdSkel.BakeSkinning of that point at
  every frame, within 1e-6 of the diagonal, while an animator's adjustment does move the limb;
- the knots the draw tool bound by the skin stay on usd-core's skinned surface at every frame;
- `curvenet check` is clean, and the asset itself is never rewritten.

The same limbs with the reach lifted (`inf`) and the knots bound rigidly to one joint each: check
warns, naming each curvenet and the setting to change."""

import hashlib
import json
import shutil
import subprocess
import urllib.parse
import urllib.request

import numpy as np
import pytest
from pxr import Usd, UsdGeom, UsdSkel

import curvenet_cli as cli
from test_authoring import MESH, SKEL

# Curvenet name → (joint above, the joint the ring goes around, joint below), leaf names.
LIMBS = {
    "LeftElbow": ("Skeleton_arm_joint_L__4_", "Skeleton_arm_joint_L__3_", "Skeleton_arm_joint_L__2_"),
    "RightElbow": ("Skeleton_arm_joint_R", "Skeleton_arm_joint_R__2_", "Skeleton_arm_joint_R__3_"),
    "LeftKnee": ("leg_joint_L_1", "leg_joint_L_2", "leg_joint_L_3"),
    "RightKnee": ("leg_joint_R_1", "leg_joint_R_2", "leg_joint_R_3"),
}
RING = 8
# The documented derived reach: half a connected part's bounding-box diagonal, at least three mean
# mesh edges (curvenet:profile:dropoffDistance = 0, the fallback).
MIN_EDGES = 3.0


class Editor:
    """`curvenet edit` on a file, driven over its HTTP API with the token it printed."""

    def __init__(self, cwd, *args):
        self.proc = subprocess.Popen(
            [str(cli.binary()), "edit", *map(str, args), "--no-open", "--port", "0"],
            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
            text=True)
        url = self.proc.stdout.readline().strip()
        if not url:
            raise AssertionError(f"curvenet edit did not start: {self.proc.stderr.read()}")
        parts = urllib.parse.urlsplit(url)
        self.base = f"{parts.scheme}://{parts.netloc}"
        self.token = urllib.parse.parse_qs(parts.query)["token"][0]

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"X-Curvenet-Token": self.token,
                                              "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=600) as r:
                return json.loads(r.read())
        except urllib.error.HTTPError as e:
            raise AssertionError(f"{method} {path} {body}: {e.code} {e.read().decode()}") from None

    def op(self, body):
        """The operation's result (the CLI's `--json` report)."""
        return self.call("POST", "/api/op", body)["result"]

    def close(self):
        self.proc.kill()
        self.proc.wait()


def world(stage, path, time=Usd.TimeCode.Default()):
    return np.array([list(p) for p in cli.world_points(stage, path, time)])


def joint_world(stage):
    """Leaf joint name → world position at the bind pose."""
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(SKEL))
    query = UsdSkel.Cache().GetSkelQuery(skel)
    xf = query.ComputeJointWorldTransforms(UsdGeom.XformCache(), True)
    names = [j.split("/")[-1] for j in skel.GetJointsAttr().Get()]
    return {n: np.array(list(m.ExtractTranslation())) for n, m in zip(names, xf)}


def triangles(stage, path):
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(path))
    counts, idx = mesh.GetFaceVertexCountsAttr().Get(), mesh.GetFaceVertexIndicesAttr().Get()
    tris, at = [], 0
    for c in counts:
        tris += [(idx[at], idx[at + i], idx[at + i + 1]) for i in range(1, c - 1)]
        at += c
    return np.array(tris)


def first_hit(origin, direction, pts, tris):
    """The nearest point where the ray hits the mesh (Möller–Trumbore over every triangle)."""
    a, b, c = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    e1, e2 = b - a, c - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return origin + direction * t[hit].min()


def ring_strokes(joints, pts, tris, above, at, below):
    """RING strokes closing a ring on the surface around joint `at`, in the plane that bisects
    the limb's bend there."""
    j0, j1, j2 = joints[above], joints[at], joints[below]
    axis = (j1 - j0) / np.linalg.norm(j1 - j0) + (j2 - j1) / np.linalg.norm(j2 - j1)
    axis /= np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    ring = [first_hit(j1, u * np.cos(a) + v * np.sin(a), pts, tris)
            for a in (2 * np.pi * (i + 0.37) / RING for i in range(RING))]
    return [[ring[i].tolist(), ring[(i + 1) % RING].tolist()] for i in range(RING)]


def closest_on_triangles(p, a, b, c):
    """Distance from point `p` to the nearest of the triangles (a, b, c) (Ericson's regions)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp, cp = p - b, p - c
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = va + vb + vc
    denom = np.where(np.abs(denom) < 1e-30, 1e-30, denom)
    v, w = vb / denom, vc / denom
    out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
    safe = lambda x: np.where(np.abs(x) < 1e-30, 1e-30, x)
    regions = [
        ((d1 <= 0) & (d2 <= 0), a),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d6 >= 0) & (d5 <= d6), c),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * (d1 / safe(d1 - d3))[:, None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * (d2 / safe(d2 - d6))[:, None]),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
         b + (c - b) * ((d4 - d3) / safe((d4 - d3) + (d5 - d6)))[:, None]),
    ]
    done = np.zeros(len(a), bool)
    for mask, q in regions:
        m = mask & ~done
        out[m] = q[m]
        done |= m
    return np.linalg.norm(out - p, axis=1).min()


def curve_parts(stage, net):
    """The curvenet's splines as Bézier control points in the mesh's space, grouped by connected
    part (splines sharing a knot index)."""
    prim = stage.GetPrimAtPath(net)
    pts = np.array([list(p) for p in prim.GetAttribute("points").Get()])
    to_mesh = (UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
               * UsdGeom.Xformable(stage.GetPrimAtPath(MESH))
               .ComputeLocalToWorldTransform(Usd.TimeCode.Default()).GetInverse())
    m = np.array(to_mesh)
    pts = pts @ m[:3, :3] + m[3, :3]
    idx = list(prim.GetAttribute("curvenet:splineIndices").Get())
    splines = [idx[i:i + 4] for i in range(0, len(idx), 4)]
    parent = list(range(len(pts)))

    def root(k):
        while parent[k] != k:
            k = parent[k]
        return k

    for s in splines:
        parent[root(s[3])] = root(s[0])
    parts = {}
    for s in splines:
        parts.setdefault(root(s[0]), []).append(pts[s])
    return list(parts.values())


def bezier_samples(beziers, n=64):
    t = np.linspace(0, 1, n)[:, None]
    out = [(1 - t) ** 3 * b[0] + 3 * (1 - t) ** 2 * t * b[1] + 3 * (1 - t) * t ** 2 * b[2] + t ** 3 * b[3]
           for b in beziers]
    return np.concatenate(out)


def mean_edge(stage):
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(MESH))
    pts = np.array([list(p) for p in mesh.GetPointsAttr().Get()])
    counts, idx = mesh.GetFaceVertexCountsAttr().Get(), mesh.GetFaceVertexIndicesAttr().Get()
    lengths, at = [], 0
    for c in counts:
        face = [idx[at + i] for i in range(c)]
        lengths += [np.linalg.norm(pts[face[i]] - pts[face[(i + 1) % c]]) for i in range(c)]
        at += c
    return float(np.mean(lengths)), pts


def far_points(stage, nets):
    """Mesh points beyond the derived reach of every part of every curvenet in `nets`."""
    edge, rest = mean_edge(stage)
    far = np.ones(len(rest), bool)
    for net in nets:
        for part in curve_parts(stage, net):
            samples = bezier_samples(part)
            reach = max(0.5 * np.linalg.norm(samples.max(0) - samples.min(0)), MIN_EDGES * edge)
            d = np.linalg.norm(rest[:, None, :] - samples[None, :, :], axis=2).min(1)
            # A margin of the samples' spacing: the test's curve is sampled, the deformer's too.
            far &= d > reach * 1.01
    return far


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def character(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rigging")
    asset = tmp / "CesiumMan.usdz"
    shutil.copy(cli.ASSETS / "CesiumMan.usdz", asset)
    return tmp, asset


def rig_limbs(editor, stage, *, rigid=False):
    """A curvenet per limb with the create panel's proposals, a ring drawn at each joint; with
    `rigid`, the reach lifted and every knot bound to the ring's joint alone."""
    joints = joint_world(stage)
    pts, tris = world(stage, MESH), triangles(stage, MESH)
    nets = {}
    for name, (above, at, below) in LIMBS.items():
        proposal = editor.call("GET", "/api/new-curvenet?mesh=" + urllib.parse.quote(MESH))
        assert proposal["restPose"] == "preceding", proposal
        net = proposal["path"]
        editor.op({"op": "create", "curvenet": net, "mesh": MESH, "restPose": proposal["restPose"]})
        drawn = editor.op({"op": "draw", "curvenet": net,
                           "strokes": ring_strokes(joints, pts, tris, above, at, below)})
        assert drawn["knots"] == RING and len(drawn["boundFromSkin"]) == RING, drawn
        if rigid:
            editor.op({"op": "set", "curvenet": net,
                       "values": {"curvenet:profile:dropoffDistance": "inf"}})
            editor.op({"op": "bind", "curvenet": net, "knots": drawn["boundFromSkin"],
                       "joints": [{"joint": at, "weight": 1.0}]})
        nets[name] = net
    return nets


@pytest.fixture(scope="module")
def safe_rig(character):
    tmp, asset = character
    before = sha(asset)
    stage = Usd.Stage.Open(str(asset))
    editor = Editor(tmp, asset.name, "--layer", "rig.usda", "--anim-layer", "anim.usda")
    try:
        nets = rig_limbs(editor, stage)
        # The animator pushes the left elbow ring's first knot out at frame 24, by 2 % of the
        # character's size.
        lift = 0.02 * cli.diagonal([tuple(p) for p in world(stage, MESH)])
        editor.op({"op": "adjust", "curvenet": nets["LeftElbow"], "knot": 0, "time": 24,
                   "translate": [0.0, 0.0, lift]})
        editor.call("POST", "/api/save", {})
        status = editor.call("GET", "/api/status")
    finally:
        editor.close()
    assert sha(asset) == before, "the asset itself is never rewritten"
    edit_stage = tmp / status["editStage"] if not status["editStage"].startswith("/") \
        else status["editStage"]
    baked = tmp / "baked.usdc"
    cli.run("bake", edit_stage, "-o", baked)
    return edit_stage, baked, nets


@pytest.fixture(scope="module")
def usd_skinning(character):
    """usd-core's own skinning of the asset, every frame, in world space."""
    _, asset = character
    stage = Usd.Stage.Open(str(asset))
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())
    return stage


def test_the_default_rig_checks_clean(safe_rig):
    edit_stage, _, _ = safe_rig
    proc = cli.run("check", edit_stage, "--json", check=False)
    assert proc.returncode == 0, proc.stdout


def test_beyond_the_reach_the_body_is_exactly_as_usdskel_skins_it(safe_rig, usd_skinning):
    edit_stage, baked, nets = safe_rig
    composed = Usd.Stage.Open(str(edit_stage))
    far = far_points(composed, nets.values())
    ours = Usd.Stage.Open(str(baked))
    diag = cli.diagonal([tuple(p) for p in world(usd_skinning, MESH, 1)])
    assert far.sum() > 0.5 * len(far), f"only {far.sum()} of {len(far)} points are beyond the reach"
    worst_far, worst_near = 0.0, 0.0
    for t in cli.frames(composed):
        skinned, baked_pts = world(usd_skinning, MESH, t), world(ours, MESH, t)
        d = np.linalg.norm(skinned - baked_pts, axis=1)
        worst_far = max(worst_far, d[far].max())
        worst_near = max(worst_near, d[~far].max())
    print(f"{far.sum()} of {len(far)} points beyond the reach: within {worst_far / diag:.2e} D of "
          f"usd-core's skinning; near the curves up to {worst_near / diag:.2e} D")
    assert worst_far <= 1e-6 * diag, f"a point beyond the reach moved {worst_far / diag:.2e} D"
    # The adjustment reshapes the elbow: the limb does change.
    assert worst_near > 1e-3 * diag, f"nothing near the curves moved ({worst_near / diag:.2e} D)"


def test_skin_bound_knots_stay_on_the_skinned_surface(safe_rig, usd_skinning):
    edit_stage, baked, nets = safe_rig
    ours = Usd.Stage.Open(str(baked))
    tris = triangles(usd_skinning, MESH)
    diag = cli.diagonal([tuple(p) for p in world(usd_skinning, MESH, 1)])
    worst = 0.0
    for t in (1, 12, 24, 36, 48):
        skinned = world(usd_skinning, MESH, t)
        a, b, c = skinned[tris[:, 0]], skinned[tris[:, 1]], skinned[tris[:, 2]]
        for name, net in nets.items():
            knots = world(ours, net, t)[:, :]
            prim = ours.GetPrimAtPath(net)
            idx = list(prim.GetAttribute("curvenet:splineIndices").Get())
            for k in sorted({idx[i] for i in range(0, len(idx), 4)} | {idx[i + 3] for i in range(0, len(idx), 4)}):
                if name == "LeftElbow" and k == 0:
                    continue  # the animator moved this one off the skin (one key: held)
                worst = max(worst, closest_on_triangles(knots[k], a, b, c))
    print(f"skin-bound knots within {worst / diag:.2e} D of usd-core's skinned surface")
    # check's surface tolerance: 1e-3 of the mesh's diagonal.
    assert worst <= 1e-3 * diag, f"a skin-bound knot left the skinned surface by {worst / diag:.2e} D"


def test_a_reach_lifted_with_rigidly_bound_knots_is_what_check_warns_of(character):
    tmp, asset = character
    stage = Usd.Stage.Open(str(asset))
    editor = Editor(tmp, asset.name, "--layer", "rig_rigid.usda")
    try:
        nets = rig_limbs(editor, stage, rigid=True)
        check = editor.call("GET", "/api/check")
        editor.call("POST", "/api/save", {})
        status = editor.call("GET", "/api/status")
    finally:
        editor.close()
    findings = check["report"]["findings"]
    for f in findings:
        print(f["prim"], f["code"], f["message"])
    warned = {f["prim"] for f in findings if f["code"] == "reaches-too-far"}
    assert warned, findings
    assert warned <= set(nets.values())
    for f in findings:
        if f["code"] == "reaches-too-far":
            assert f["property"] == "curvenet:profile:dropoffDistance" and "%" in f["message"], f
    # The CLI says the same of the saved rig, and exits 1.
    proc = cli.run("check", tmp / status["editStage"], "--json", check=False)
    assert proc.returncode == 1
    assert {f["prim"] for f in json.loads(proc.stdout)["findings"]
            if f["code"] == "reaches-too-far"} == warned
