"""`curvenet edit` in a real browser: Playwright driving Debian's chromium (WebGL through
SwiftShader) on a copy of the arm example. Clicks go to screen positions the page's test hook
projects from world points. Screenshots are kept in target/test-artifacts/editor/."""

import shutil
import subprocess
from pathlib import Path

import pytest
from pxr import Usd, UsdGeom

from curvenet_cli import EXAMPLE_SHOT, REPO, binary, open_fresh

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]
ARTIFACTS = REPO / "target" / "test-artifacts" / "editor"

sync_api = pytest.importorskip("playwright.sync_api")
if not CHROMIUM.exists():
    pytest.skip("Debian's chromium is not installed (apt-get install chromium)",
                allow_module_level=True)


@pytest.fixture
def arm(tmp_path):
    for p in EXAMPLE_SHOT.parent.iterdir():
        if p.is_file():
            shutil.copy(p, tmp_path / p.name)
    return tmp_path


@pytest.fixture
def editor(arm):
    """`curvenet edit` on the copy; yields its URL (the first line it prints)."""
    proc = subprocess.Popen(
        [str(binary()), "edit", "shot.usda", "--layer", "rig.usda", "--no-open", "--port", "0"],
        cwd=arm, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
        text=True)
    try:
        yield proc.stdout.readline().strip()
    finally:
        proc.kill()
        proc.wait()


@pytest.fixture
def page(editor):
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        page.goto(editor)
        page.wait_for_function("window.curvenetTest && window.curvenetTest.state().ready",
                               timeout=60_000)
        yield page
        browser.close()


def shot(page, name):
    """Saves a screenshot and checks the mesh covers a fair share of the canvas."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"))
    coverage = page.evaluate("curvenetTest.coverage()")
    assert coverage > 0.03, f"{name}: the canvas is nearly blank ({coverage:.3f} covered)"


def click_world(page, point, shift=False):
    x, y = page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", list(point))
    if shift:
        page.keyboard.down("Shift")
    page.mouse.click(x, y)
    if shift:
        page.keyboard.up("Shift")


def state(page):
    return page.evaluate("curvenetTest.state()")


def test_viewport_shows_the_baked_deformation(page, arm):
    shot(page, "opened")
    page.evaluate("curvenetTest.showTime(24)")
    page.wait_for_function("curvenetTest.state().shownTime === 24")
    shot(page, "frame24")
    shown = page.evaluate("curvenetTest.meshPoints('/Arm/Mesh')")
    out = arm / "baked.usda"
    subprocess.run([str(binary()), "bake", str(arm / "shot.usda"), "-o", str(out),
                    "--frames", "24:24"], check=True, capture_output=True)
    stage = Usd.Stage.Open(str(out))  # kept: a prim outlives no stage
    baked = UsdGeom.Mesh(stage.GetPrimAtPath("/Arm/Mesh")).GetPointsAttr().Get(24)
    assert len(shown) == 3 * len(baked)
    worst = max(abs(shown[3 * i + k] - p[k]) for i, p in enumerate(baked) for k in range(3))
    assert worst < 1e-5, f"viewport differs from the bake at frame 24 by {worst}"


def test_draw_bind_save_and_a_refused_bind(page, arm):
    rig = arm / "rig.usda"
    net = "/Arm/ElbowNet"
    before = next(n for n in state(page)["curvenets"] if n["path"] == net)
    page.check("input[name=tool][value=draw]")
    a, b = (0.6, 0.0, 0.25), (1.2, 0.0, 0.25)
    click_world(page, a)
    click_world(page, b)
    page.wait_for_function(
        f"curvenetTest.state().curvenets.find(n => n.path === '{net}').splines === {before['splines'] + 1}")
    assert state(page)["dirty"]
    shot(page, "drawn")
    # Select the new spline's two knots (the ones nearest the clicks) and bind them.
    page.check("input[name=tool][value=select]")
    knots = page.evaluate(f"curvenetTest.knots('{net}')")
    near = [min(knots, key=lambda k: sum((k["world"][i] - p[i]) ** 2 for i in range(3)))
            for p in (a, b)]
    # Draw mode shows the rest pose; select mode the frame: click where each knot is now.
    click_world(page, near[0]["world"])
    click_world(page, near[1]["world"], shift=True)
    assert len(state(page)["selected"]) == 2, state(page)
    page.fill("#joint", "shoulder")
    page.click("#bind")
    page.wait_for_function("document.querySelector('#message').className === 'ok'")
    # A joint the skeleton lacks: the one-line message shows, nothing changes.
    page.fill("#joint", "no/such/joint")
    page.click("#bind")
    page.wait_for_function("document.querySelector('#message').textContent.includes('no/such/joint')")
    assert "\n" not in page.text_content("#message")
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    assert [op["op"] for op in status["history"]] == ["draw", "bind"], status
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false")
    shot(page, "saved")
    # usd-core: the new knots lie on the mesh and are bound to the shoulder.
    stage = open_fresh(arm / "shot.usda")
    prim = stage.GetPrimAtPath(net)
    points = UsdGeom.Points(prim).GetPointsAttr().Get()
    splines = prim.GetAttribute("curvenet:splineIndices").Get()
    assert len(splines) == 4 * (before["splines"] + 1)
    joints = list(prim.GetAttribute("skel:joints").Get())
    indices = prim.GetAttribute("primvars:skel:jointIndices").Get()
    weights = prim.GetAttribute("primvars:skel:jointWeights").Get()
    per = len(indices) // len(points)
    for k in near:
        p = points[k["index"]]
        assert abs((p[1] ** 2 + p[2] ** 2) ** 0.5 - 0.25) < 0.01, f"knot {k} is off the arm"
        infl = {joints[indices[k["index"] * per + j]]: weights[k["index"] * per + j]
                for j in range(per) if weights[k["index"] * per + j] > 0}
        assert infl == {"shoulder": 1.0}, infl


def test_split_a_curve_by_clicking_it_then_undo(page, arm):
    net = "/Arm/ElbowNet"
    on_disk = (arm / "rig.usda").read_bytes()
    count = f"curvenetTest.state().curvenets.find(n => n.path === '{net}').splines"
    before = page.evaluate(count)
    samples = page.evaluate(f"curvenetTest.splines('{net}')")
    click_world(page, samples[0][len(samples[0]) // 2])
    assert state(page)["spline"] == {"net": net, "index": 0}, state(page)
    page.click("#split")
    page.wait_for_function(f"{count} === {before + 1}")
    assert state(page)["dirty"]
    shot(page, "split")
    page.click("#undo")
    page.wait_for_function(f"{count} === {before} && curvenetTest.state().dirty === false")
    assert (arm / "rig.usda").read_bytes() == on_disk


def test_drag_a_knot_to_slide_it_then_undo(page, arm):
    net = "/Arm/ElbowNet"
    knots = page.evaluate(f"curvenetTest.knots('{net}')")
    # A knot on the side facing the camera (+z), dragged 0.1 along the arm.
    knot = max(knots, key=lambda k: k["world"][2])
    start = knot["world"]
    goal = [start[0] + 0.1, start[1], start[2]]
    sx, sy = page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", start)
    gx, gy = page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", goal)
    page.mouse.move(sx, sy)
    page.mouse.down()
    page.mouse.move(gx, gy, steps=5)
    page.mouse.up()
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    moved = next(k for k in page.evaluate(f"curvenetTest.knots('{net}')")
                 if k["index"] == knot["index"])
    assert abs(moved["world"][0] - goal[0]) < 0.03, (start, moved)
    assert abs((moved["world"][1] ** 2 + moved["world"][2] ** 2) ** 0.5 - 0.25) < 0.01
    shot(page, "slid")
    page.keyboard.press("Control+z")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy")
    back = next(k for k in page.evaluate(f"curvenetTest.knots('{net}')")
                if k["index"] == knot["index"])
    assert max(abs(a - b) for a, b in zip(back["world"], start)) < 1e-6
