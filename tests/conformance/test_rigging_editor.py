"""Issue 19's scenario in the real browser: CesiumMan opened as it is handed over (the .usdz, edits
to a new rig layer), a curvenet created by clicking Create with the panel's proposal (nothing
typed), knots drawn by clicking the draw tool down the front of the left thigh and shin, Esc.
Then: check finds nothing, the knots are bound by the skin, and at a bent frame the mesh the page
shows is exactly the skinning-only mesh beyond the curvenet's reach, while the touched-points
overlay shows the leg changed. Screenshots in target/test-artifacts/editor/ (rigging-*.png)."""

import shutil
import subprocess
import urllib.parse

import numpy as np
import pytest
from pxr import Usd, UsdGeom, UsdSkel

import curvenet_cli as cli
from test_authoring import MESH, ROOT
from test_editor import ARGS, CHROMIUM, click_world, shot, state, sync_api
from test_rigging import far_points, first_hit, sha, triangles, world

# The frame CesiumMan's left knee bends most in its walk (about 117 degrees).
BENT = 10
# Heights (world Y, at rest) of the clicks down the front of the left leg: mid-thigh to mid-shin,
# the knee (0.35) between.
HEIGHTS = (0.56, 0.46, 0.36, 0.26, 0.16)
LONG = 180_000  # ms: a shared 2-core machine under load, SwiftShader, re-binding after each edit

API = """async ([method, path, body]) => {
  const r = await fetch(path, {method, headers: {'X-Curvenet-Token':
    document.querySelector('meta[name=curvenet-token]').content}, body: body ? JSON.stringify(body) : undefined});
  const data = await (path === '/api/layer' ? r.text() : r.json());
  if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${JSON.stringify(data)}`);
  return data;
}"""


def call(page, method, path, body=None):
    """The editor's API as the page calls it, with the session token the page carries."""
    return page.evaluate(API, [method, path, body])


def idle(page):
    page.wait_for_function("curvenetTest.state().ready && !curvenetTest.state().busy", timeout=LONG)


@pytest.fixture
def cesium(tmp_path):
    asset = tmp_path / "CesiumMan.usdz"
    shutil.copy(cli.ASSETS / "CesiumMan.usdz", asset)
    return tmp_path, asset


@pytest.fixture
def page(cesium):
    tmp, asset = cesium
    proc = subprocess.Popen(
        [str(cli.binary()), "edit", asset.name, "--layer", "rig.usda", "--no-open", "--port", "0"],
        cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
    try:
        url = proc.stdout.readline().strip()
        assert url, "curvenet edit did not start"
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.set_default_timeout(LONG)
            page.goto(url, timeout=LONG)
            page.wait_for_function("window.curvenetTest && window.curvenetTest.state().ready", timeout=LONG)
            yield page
            browser.close()
    finally:
        proc.kill()
        proc.wait()


def front_of_left_leg(stage):
    """Points on the front of the left leg at rest (the pose the draw tool shows), one per height:
    where a ray from in front of the leg, through the leg's middle, first meets the mesh."""
    pts, tris = world(stage, MESH), triangles(stage, MESH)
    leg = pts[(pts[:, 0] > 0.03) & (pts[:, 1] > 0.1) & (pts[:, 1] < 0.6)]
    x = float(np.median(leg[:, 0]))
    return [first_hit(np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), pts, tris) for y in HEIGHTS]


def test_a_curvenet_drawn_down_cesium_mans_left_leg_with_the_defaults_changes_the_leg_and_nothing_else(
        page, cesium):
    tmp, asset = cesium
    before = sha(asset)
    stage = Usd.Stage.Open(str(asset))
    diag = cli.diagonal([tuple(p) for p in world(stage, MESH)])

    # Create, as proposed: a free name under the SkelRoot, preceding on the skinned mesh.
    net = f"{ROOT}/Curvenet1"
    page.wait_for_function(f"document.querySelector('#new-path').value === '{net}'")
    assert page.input_value("#new-mesh") == MESH
    assert page.input_value("#new-rest-pose") == "preceding"
    page.click("#create")
    page.wait_for_function(f"curvenetTest.state().curvenets.some(n => n.path === '{net}')")
    idle(page)
    assert state(page)["active"] == net
    shot(page, "rigging-created")

    # Draw: a click per point down the front of the left leg, each after the last was drawn.
    page.check("input[name=tool][value=draw]")
    targets = front_of_left_leg(stage)
    count = f"curvenetTest.state().curvenets.find(n => n.path === '{net}').splines"
    for i, p in enumerate(targets):
        click_world(page, p)
        if i:
            page.wait_for_function(f"{count} === {i}")
        idle(page)
    page.keyboard.press("Escape")
    assert state(page)["lastError"] in (None, ""), state(page)
    knots = page.evaluate(f"curvenetTest.knots('{net}')")  # the draw tool shows the rest pose
    assert len(knots) == len(targets), knots
    for p in targets:  # each knot where its click was: the front of the leg was visible there
        nearest = min(np.linalg.norm(np.array(k["world"]) - p) for k in knots)
        assert nearest < 0.01 * diag, (p, knots)
    shot(page, "rigging-drawn")

    # Check: nothing to report (the pending state, live).
    page.wait_for_function("document.querySelector('#check').textContent === 'no problems found'")

    # Bound by the skin: every knot bound, and by the draw tool alone (no bind in the history).
    scene = call(page, "GET", "/api/scene?meshes=0")
    drawn = next(n for n in scene["curvenets"] if n["path"] == net)
    assert all(drawn["bound"]) and len(drawn["bound"]) == 3 * len(targets) - 2, drawn["bound"]
    history = call(page, "GET", "/api/status")["history"]
    assert [h["op"] for h in history] == ["create"] + ["draw"] * (len(targets) - 1), history

    # At the frame the knee bends most, with the touched-points overlay on.
    page.check("input[name=tool][value=select]")
    page.evaluate(f"curvenetTest.showTime({BENT})")
    page.wait_for_function(f"curvenetTest.state().shownTime === {BENT}")
    idle(page)
    page.check("#show-touched")
    page.wait_for_function(f"(t => t.time === {BENT} && t.meshes.length === 1)(curvenetTest.touched())")
    touched = page.evaluate("curvenetTest.touched()")["meshes"][0]
    assert touched["path"] == MESH
    values = np.array(touched["values"])
    shown = np.array(page.evaluate(f"curvenetTest.meshPoints('{MESH}')")).reshape(-1, 3)
    page.keyboard.press("f")
    shot(page, "rigging-touched")

    # The reach the server computes (the deformer's), and the documented one from the saved curves.
    reach = call(page, "GET", "/api/reach?curvenet=" + urllib.parse.quote(net))
    assert reach["reach"] == "derived" and reach["mesh"] == MESH, {k: reach[k] for k in reach if k != "inside"}
    inside = np.zeros(len(values), bool)
    runs = reach["inside"]
    for start, length in zip(runs[::2], runs[1::2]):
        inside[start:start + length] = True
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy")
    assert sha(asset) == before, "the asset itself is never rewritten"
    composed = cli.open_fresh(tmp / "rig.stage.usda")
    far = far_points(composed, [net])
    print(f"{inside.sum()} points inside the reach (radius {reach['radius']:.4f}), "
          f"{far.sum()} of {len(far)} beyond it by the saved curves; "
          f"largest move {values.max() / diag:.2e} D")
    assert not (far & inside).any(), "a point beyond the documented reach is inside the deformer's"
    assert far.sum() > 0.5 * len(far), far.sum()

    # Beyond the reach: the shown mesh is the skinning-only mesh, bit for bit (the overlay's
    # |deformed - skinning| is 0), and what usd-core's UsdSkel skins.
    assert (values[~inside] == 0).all(), f"{(values[~inside] != 0).sum()} points moved beyond the reach"
    skin = Usd.Stage.Open(str(asset))
    skin.SetEditTarget(skin.GetSessionLayer())
    assert UsdSkel.BakeSkinning(skin.Traverse())
    usd = np.array(UsdGeom.Mesh(skin.GetPrimAtPath(MESH)).GetPointsAttr().Get(BENT))
    local = np.array(UsdGeom.Mesh(skin.GetPrimAtPath(MESH)).GetPointsAttr().Get())
    local_diag = np.linalg.norm(local.max(0) - local.min(0))
    worst_far = np.linalg.norm(shown[far] - usd[far], axis=1).max()
    worst_near = np.linalg.norm(shown[~far] - usd[~far], axis=1).max()
    print(f"against usd-core's skinning at frame {BENT}: beyond the reach {worst_far / local_diag:.2e} D, "
          f"within it {worst_near / local_diag:.2e} D; {(values > 0).sum()} points moved")
    assert worst_far <= 1e-6 * local_diag, f"beyond the reach the mesh is {worst_far / local_diag:.2e} D off UsdSkel"

    # And the leg did change: the curvenet adds something near its curves, less than check's
    # 1 % of the diagonal (the curves follow the skin they are bound by).
    assert values.max() > 0, "the curvenet changed nothing"
    assert values.max() < touched["limit"], values.max() / touched["diagonal"]
    moved = values > 0
    assert inside[moved].all()

    # Bound by the skin exactly: binding every knot by the skin again changes nothing.
    layer = call(page, "GET", "/api/layer")
    call(page, "POST", "/api/op", {"op": "bind-skin", "curvenet": net, "knots": []})
    assert call(page, "GET", "/api/layer") == layer
