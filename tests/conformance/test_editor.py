"""`curvenet edit` in a real browser: Playwright driving Debian's chromium (WebGL through
SwiftShader) on a copy of the arm example. Clicks go to screen positions the page's test hook
projects from world points. Screenshots are kept in target/test-artifacts/editor/."""

import shutil
import subprocess
from pathlib import Path

import pytest
from pxr import Gf, Sdf, Usd, UsdGeom

from curvenet_cli import ASSETS, EXAMPLE_SHOT, REPO, binary, open_fresh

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
    """`curvenet edit` on the copy (animator keys to anim.usda); yields its URL (the first line
    it prints)."""
    proc = subprocess.Popen(
        [str(binary()), "edit", "shot.usda", "--layer", "rig.usda", "--anim-layer", "anim.usda",
         "--no-open", "--port", "0"],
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
        # Generous: on a shared 2-core machine under load, SwiftShader can take a while.
        page.goto(editor, timeout=90_000)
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
    # The elbow by its own name: the search lists its full path, and that is what is bound.
    page.fill("#joint", "elbow")
    page.wait_for_selector("#joint-matches li[data-joint='shoulder/elbow']")
    assert page.text_content("#joint-note") == "binds shoulder/elbow"
    page.click("#bind")
    page.wait_for_function("document.querySelector('#message').textContent === 'bound to shoulder/elbow'")
    assert page.get_attribute("#message", "class") == "ok"
    # A joint the skeleton lacks: the one-line message shows, nothing changes.
    page.fill("#joint", "no/such/joint")
    page.click("#bind")
    page.wait_for_function("document.querySelector('#message').textContent.includes('no/such/joint')")
    assert "\n" not in page.text_content("#message")
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    assert [op["op"] for op in status["history"]] == ["draw", "bind"], status
    assert status["history"][1]["joints"] == [{"joint": "shoulder/elbow", "weight": 1.0}], status
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false")
    shot(page, "saved")
    # usd-core: the new knots lie on the mesh and are bound to the elbow.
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
        assert infl == {"shoulder/elbow": 1.0}, infl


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


def drag(page, a, b, shift=False):
    """A left-button drag between two client positions."""
    page.mouse.move(*a)
    if shift:
        page.keyboard.down("Shift")
    page.mouse.down()
    page.mouse.move(*b, steps=6)
    page.mouse.up()
    if shift:
        page.keyboard.up("Shift")


def screen_knots(page, net):
    """Each knot of `net` with its client position."""
    knots = page.evaluate(f"curvenetTest.knots('{net}')")
    for k in knots:
        k["xy"] = page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", k["world"])
    return knots


def inside(knots, lo, hi):
    return {k["index"] for k in knots
            if lo[0] <= k["xy"][0] <= hi[0] and lo[1] <= k["xy"][1] <= hi[1]}


def test_box_select_then_shift_box_adds_and_an_op_takes_them(page, arm):
    net = "/Arm/ElbowNet"
    knots = screen_knots(page, net)
    # A box around the elbow ring's knots (they share the ring's x), a little larger than they are.
    elbow = [k for k in knots if abs(k["world"][0] - 1.5417) < 0.01]
    assert len(elbow) == 4, knots
    xs, ys = [k["xy"][0] for k in elbow], [k["xy"][1] for k in elbow]
    lo, hi = (min(xs) - 8, min(ys) - 8), (max(xs) + 8, max(ys) + 8)
    boxed = inside(knots, lo, hi)
    assert {k["index"] for k in elbow} <= boxed
    drag(page, lo, hi)
    assert {int(s.split("#")[1]) for s in state(page)["selected"]} == boxed, state(page)
    shot(page, "box-selected")
    # Shift+box around the shoulder end of the line adds to the selection.
    end = min(knots, key=lambda k: k["world"][0])
    x, y = end["xy"]
    drag(page, (x - 8, y - 8), (x + 8, y + 8), shift=True)
    chosen = boxed | inside(knots, (x - 8, y - 8), (x + 8, y + 8))
    assert {int(s.split("#")[1]) for s in state(page)["selected"]} == chosen, state(page)
    # The boxed knots are what an operation acts on.
    page.click("#unbind")
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    history = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                            "document.querySelector('meta[name=curvenet-token]').content}})"
                            ".then(r => r.json())")["history"]
    assert history[-1]["op"] == "unbind" and set(history[-1]["knots"]) == chosen, history
    # A box over nothing (a corner of the viewport) clears the selection.
    left, top = page.evaluate("(r => [r.left, r.top])(document.querySelector('#viewport canvas')"
                              ".getBoundingClientRect())")
    drag(page, (left + 5, top + 5), (left + 25, top + 25))
    assert state(page)["selected"] == []


def baked_frame(arm, shot_name, frame):
    """`curvenet bake` of `shot_name` at `frame`: the arm mesh's points, by usd-core."""
    out = arm / f"baked_{Path(shot_name).stem}.usda"
    subprocess.run([str(binary()), "bake", str(arm / shot_name), "-o", str(out),
                    "--frames", f"{frame}:{frame}"], check=True, capture_output=True)
    stage = Usd.Stage.Open(str(out))
    return list(UsdGeom.Mesh(stage.GetPrimAtPath("/Arm/Mesh")).GetPointsAttr().Get(frame))


def worst(shown, baked):
    assert len(shown) == 3 * len(baked)
    return max(abs(shown[3 * i + k] - p[k]) for i, p in enumerate(baked) for k in range(3))


def test_a_settings_change_is_previewed_saved_and_a_bad_value_refused(page, arm):
    net = "/Arm/ElbowNet"
    envelope = "#settings [data-property='curvenet:envelope']"
    assert page.input_value(envelope) == "1"
    assert "fallback" in page.get_attribute(envelope, "class")
    page.evaluate("curvenetTest.showTime(24)")
    page.fill(envelope, "0")
    page.press(envelope, "Enter")
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    assert "fallback" not in (page.get_attribute(envelope, "class") or "")
    shot(page, "settings")
    # Envelope 0: the viewport shows skinning alone, as the shot with envelope 0 bakes.
    shown = page.evaluate("curvenetTest.meshPoints('/Arm/Mesh')")
    assert worst(shown, baked_frame(arm, "shot_skin.usda", 24)) < 1e-5
    # A value the reader would refuse: the message, and nothing changes.
    layer = (arm / "rig.usda").read_text()
    reach = "#settings [data-property='curvenet:profile:dropoffDistance']"
    page.fill(reach, "-1")
    page.press(reach, "Enter")
    page.wait_for_function("document.querySelector('#message').textContent.includes('must be a distance of at least 0')")
    page.wait_for_function(f"document.querySelector(\"{reach}\").value === '0'")  # shown as it is
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    assert [op["op"] for op in status["history"]] == ["set"], status
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy")
    assert (arm / "rig.usda").read_text() != layer
    stage = open_fresh(arm / "shot.usda")  # kept: a prim outlives no stage
    prim = stage.GetPrimAtPath(net)
    assert prim.GetAttribute("curvenet:envelope").Get() == 0.0
    assert prim.GetAttribute("curvenet:profile:dropoffDistance").HasAuthoredValue() is False


def test_pose_toggles_and_curvenet_visibility(page, arm):
    page.evaluate("curvenetTest.showTime(24)")
    page.wait_for_function("curvenetTest.state().shownTime === 24")
    page.check("input[name=pose][value=skinning]")
    page.wait_for_function("!curvenetTest.state().busy && curvenetTest.state().shownTime === 24")
    page.wait_for_timeout(300)
    shown = page.evaluate("curvenetTest.meshPoints('/Arm/Mesh')")
    assert worst(shown, baked_frame(arm, "shot_skin.usda", 24)) < 1e-5
    page.check("input[name=pose][value=both]")
    page.wait_for_function("curvenetTest.ghostVisible('/Arm/Mesh')")
    shown = page.evaluate("curvenetTest.meshPoints('/Arm/Mesh')")
    assert worst(shown, baked_frame(arm, "shot.usda", 24)) < 1e-5
    shot(page, "ghosted")
    page.uncheck("#net-visibility input[data-net='/Arm/ElbowNet']")
    assert page.evaluate("curvenetTest.knots('/Arm/ElbowNet')") == []
    page.check("#net-visibility input[data-net='/Arm/ElbowNet']")
    assert len(page.evaluate("curvenetTest.knots('/Arm/ElbowNet')")) > 0


def linear(hex_rgb):
    """An sRGB hex colour in the linear space three.js keeps colours (and vertex colours) in."""
    def channel(c):
        c /= 255
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    return [channel((hex_rgb >> s) & 0xFF) for s in (16, 8, 0)]


# overlay.js's colours: the mesh's own, the saturated one, the reach region's.
NEUTRAL, STRONG, REACH = linear(0x9AA6B8), linear(0xFF3818), linear(0x20E0B0)


def test_the_touched_points_overlay_and_the_reach_region_while_it_is_edited(page, arm):
    mesh = "/Arm/Mesh"
    page.evaluate("curvenetTest.showTime(24)")
    page.wait_for_function("curvenetTest.state().shownTime === 24 && !curvenetTest.state().busy")
    assert page.evaluate(f"curvenetTest.meshColors('{mesh}')") is None  # off: the plain mesh
    # On at a bent frame: the page fetches the skinning-only frame and colours the mesh.
    page.check("#show-touched")
    page.wait_for_function("(t => t.time === 24 && t.meshes.length === 1)(curvenetTest.touched())")
    touched = page.evaluate("curvenetTest.touched()")["meshes"][0]
    values = touched["values"]
    # The displacements are what the curvenet adds to skinning: the bake against the bake of
    # the same shot with the curvenet's envelope at 0 (usd-core reads both).
    deformed = baked_frame(arm, "shot.usda", 24)
    skinned = baked_frame(arm, "shot_skin.usda", 24)
    expected = [(d - s).GetLength() for d, s in zip(deformed, skinned)]
    assert len(values) == len(expected)
    assert max(abs(a - b) for a, b in zip(values, expected)) < 1e-5
    # The threshold: 1 % of the mesh's bounding-box diagonal at rest.
    stage = open_fresh(arm / "shot.usda")  # kept: a prim outlives no stage
    rest = UsdGeom.Mesh(stage.GetPrimAtPath(mesh)).GetPointsAttr().Get()
    lo = [min(p[k] for p in rest) for k in range(3)]
    hi = [max(p[k] for p in rest) for k in range(3)]
    diagonal = sum((b - a) ** 2 for a, b in zip(lo, hi)) ** 0.5
    assert abs(touched["diagonal"] - diagonal) < 1e-6 * diagonal
    limit = touched["limit"]
    assert abs(limit - diagonal / 100) < 1e-9
    # Each vertex coloured from the mesh's own colour (nothing moved) to the strong one (the
    # threshold and beyond), by its displacement.
    colors = page.evaluate(f"curvenetTest.meshColors('{mesh}')")
    assert len(colors) == 3 * len(values)
    for v, d in enumerate(values):
        t = min(1.0, d / limit)
        want = [a + (b - a) * t for a, b in zip(NEUTRAL, STRONG)]
        assert max(abs(colors[3 * v + k] - want[k]) for k in range(3)) < 1e-5, (v, d)
    # Where: the elbow, which the curvenet keeps round where skinning collapses it. The points
    # the overlay saturates lie between the shoulder and wrist rings (x = 0.6 and 2.4 at rest),
    # the largest move within the elbow's half of the arm, and the shoulder's end of the arm
    # keeps the mesh's own colour.
    saturated = [v for v, d in enumerate(values) if d >= limit]
    assert len(saturated) > 50, len(saturated)
    assert all(0.6 < rest[v][0] < 2.4 for v in saturated)
    top = max(range(len(values)), key=values.__getitem__)
    assert abs(rest[top][0] - 1.5417) < 0.5, rest[top]
    assert all(values[v] < 0.05 * limit for v in range(len(values)) if rest[v][0] < 0.4)
    page.wait_for_function("document.querySelector('#touched-summary').textContent.includes("
                           f"'{len(saturated)} of {len(values)} points moved')")
    shot(page, "touched-points")
    # A higher threshold saturates fewer points.
    page.fill("#touched-threshold", "5")
    page.wait_for_function("curvenetTest.touched().percent === 5")
    colors = page.evaluate(f"curvenetTest.meshColors('{mesh}')")
    strong = sum(1 for v in range(len(values)) if abs(colors[3 * v] - STRONG[0]) < 1e-6
                 and abs(colors[3 * v + 1] - STRONG[1]) < 1e-6)
    assert 0 < strong < len(saturated), (strong, len(saturated))
    page.uncheck("#show-touched")
    page.wait_for_function(f"curvenetTest.meshColors('{mesh}') === null")

    # The reach region: while the dropoff field is focused, the region inside the reach it
    # holds (the fallback 0: derived from the curvenet, which spans the whole arm) ...
    field = "#settings [data-property='curvenet:profile:dropoffDistance']"
    region = "curvenetTest.reach()"
    page.focus(field)
    page.wait_for_function(f"{region}.shown && {region}.count !== null && !{region}.pending")
    derived = page.evaluate(region)
    assert derived["reach"] == "derived" and derived["mesh"] == mesh, derived
    assert derived["count"] == derived["points"] == len(values), derived
    # ... and for the value being typed, before it is applied: fewer points within 0.2.
    page.fill(field, "0.2")
    page.wait_for_function(f"{region}.text === '0.2' && !{region}.pending")
    near = page.evaluate(region)
    assert near["reach"] == "distance" and abs(near["radius"] - 0.2) < 1e-6, near
    assert 0 < near["count"] < derived["count"], (near, derived)
    # Inside tinted, beyond it dimmed: as many tinted vertices as the region counts.
    colors = page.evaluate(f"curvenetTest.meshColors('{mesh}')")
    tint = [a + (b - a) * 0.6 for a, b in zip(NEUTRAL, REACH)]
    tinted = sum(1 for v in range(len(values))
                 if max(abs(colors[3 * v + k] - tint[k]) for k in range(3)) < 1e-5)
    dimmed = sum(1 for v in range(len(values))
                 if max(abs(colors[3 * v + k] - 0.4 * NEUTRAL[k]) for k in range(3)) < 1e-5)
    assert (tinted, dimmed) == (near["count"], len(values) - near["count"]), (tinted, dimmed, near)
    assert page.text_content("#reach-summary").startswith(f"{near['count']} of {len(values)} points")
    shot(page, "reach-region")
    # Not yet applied: nothing was sent.
    assert not state(page)["dirty"]
    page.fill(field, "inf")
    page.wait_for_function(f"{region}.text === 'inf' && !{region}.pending")
    assert page.evaluate(region)["reach"] == "unlimited"
    assert page.evaluate(region)["count"] == len(values)
    # A value a reader refuses says so, and shows no region.
    page.fill(field, "-1")
    page.wait_for_function(f"{region}.text === '-1' && !{region}.pending")
    assert "at least 0" in page.evaluate(region)["error"]
    assert page.evaluate(f"curvenetTest.meshColors('{mesh}')") is None
    # Applied (Enter): the set is sent and the preview ends with the field.
    page.fill(field, "0.2")
    page.press(field, "Enter")
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    page.wait_for_function(f"!{region}.shown && curvenetTest.meshColors('{mesh}') === null")
    # Focused again: the region of the reach the curvenet now holds.
    page.focus(field)
    page.wait_for_function(f"{region}.shown && {region}.count !== null && !{region}.pending")
    held = page.evaluate(region)
    assert (held["reach"], held["count"]) == ("distance", near["count"]), held


def test_key_an_adjustment_in_animator_mode_undo_redo_and_save(page, arm):
    net = "/Arm/ElbowNet"
    page.evaluate("curvenetTest.showTime(24)")
    page.wait_for_function("curvenetTest.state().shownTime === 24")
    page.check("input[name=tool][value=animate]")
    # A knot on the side facing the camera: click it, and the gizmo sits on it.
    knot = max(page.evaluate(f"curvenetTest.knots('{net}')"), key=lambda k: k["world"][2])
    start = knot["world"]
    click_world(page, start)
    page.wait_for_function(f"curvenetTest.gizmo().attached && curvenetTest.gizmo().knot.index === {knot['index']}")
    # Drag the gizmo's centre (it moves in the view plane) up and to the right, at frame 24.
    sx, sy = page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", start)
    drag(page, (sx, sy), (sx + 40, sy - 30))
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    assert [op["op"] for op in status["history"]] == ["adjust"], status
    key = status["history"][0]
    assert (key["knot"], key["time"]) == (knot["index"], 24), key
    moved = next(k for k in page.evaluate(f"curvenetTest.knots('{net}')") if k["index"] == knot["index"])
    delta = [m - s for m, s in zip(moved["world"], start)]
    length = sum(d * d for d in delta) ** 0.5
    assert length > 0.02, (start, moved)
    # The gizmo followed the knot to where the frame now shows it.
    assert page.evaluate("curvenetTest.gizmo().attached")
    shot(page, "adjusted")
    page.keyboard.press("Control+z")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy")
    back = next(k for k in page.evaluate(f"curvenetTest.knots('{net}')") if k["index"] == knot["index"])
    assert max(abs(a - b) for a, b in zip(back["world"], start)) < 1e-6
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function("curvenetTest.state().dirty === true && !curvenetTest.state().busy")
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy")
    # usd-core: the key is in the animation layer, and only there.
    layer = Sdf.Layer.OpenAsAnonymous(str(arm / "anim.usda"))
    prim_path = f"/Arm/ElbowNetKnot{knot['index']}Adjust"
    spec = layer.GetPrimAtPath(prim_path)
    assert spec and spec.typeName == "CurvenetAdjustment", layer.ExportToString()
    assert list(spec.relationships["curvenet:adjust:curvenet"].targetPathList.explicitItems) == [net]
    assert spec.attributes["curvenet:adjust:knot"].default == knot["index"]
    translate = layer.QueryTimeSample(f"{prim_path}.xformOp:translate", 24)
    # In the knot's frame, which the bent elbow turns: another vector of the same length.
    assert abs(sum(c * c for c in translate) ** 0.5 - length) < 1e-4, (translate, delta)
    assert "ElbowNetKnot" not in (arm / "rig.usda").read_text()
    stage = open_fresh(arm / "shot.usda")
    xf = UsdGeom.Xformable(stage.GetPrimAtPath(prim_path))
    assert xf.GetXformOpOrderAttr().Get() == ["xformOp:translate"]
    assert (xf.GetLocalTransformation(24).ExtractTranslation() - Gf.Vec3d(*translate)).GetLength() < 1e-9
    shot(page, "adjusted-saved")
    # The profile frames overlay: two lines per side of every segment.
    page.check("#show-frames")
    page.wait_for_function("curvenetTest.frameLines() > 100")
    shot(page, "profile-frames")
    page.uncheck("#show-frames")
    page.wait_for_function("curvenetTest.frameLines() === 0")


def test_the_draw_tool_shows_each_knots_merge_radius_and_a_click_inside_it_merges(page, arm):
    net = "/Arm/ElbowNet"
    page.check("input[name=tool][value=draw]")
    count = len(page.evaluate(f"curvenetTest.knots('{net}')"))
    page.wait_for_function(f"curvenetTest.mergeSpheres().length === {count}")
    spheres = page.evaluate("curvenetTest.mergeSpheres()")
    assert all(s["radius"] > 0 for s in spheres), spheres
    shot(page, "merge-radii")
    # A chain from just inside one knot's sphere, along the arm, to a free spot: the knot is
    # reused, so the curvenet gains one knot, not two.
    k = spheres[0]
    x, y, z = k["world"]
    click_world(page, (x + 0.6 * k["radius"], y, z))
    click_world(page, (0.3, 0.0, -0.25))
    page.wait_for_function(f"curvenetTest.state().curvenets.find(n => n.path === '{net}').knots === {count + 1}")
    # After the edit the spheres are asked for again and cover the new knot too.
    page.wait_for_function(f"curvenetTest.mergeSpheres().length === {count + 1}")


def test_create_takes_the_mesh_basis_deformer_and_rest_pose_from_the_panel(page, arm):
    page.fill("#new-path", "/Arm/NewNet")
    page.select_option("#new-basis", "catmullRom")
    page.select_option("#new-deformer", "wire")
    page.select_option("#new-rest-pose", "projection")
    page.click("#create")
    page.wait_for_function("curvenetTest.state().curvenets.some(n => n.path === '/Arm/NewNet')")
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    assert status["history"][-1] == {"op": "create", "curvenet": "/Arm/NewNet", "mesh": "/Arm/Mesh",
                                     "basis": "catmullRom", "deformer": "wire",
                                     "restPose": "projection"}, status["history"]


CESIUM_ROOT = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3"
CESIUM_FOOT = "Skeleton_torso_joint_1/leg_joint_L_1/leg_joint_L_2/leg_joint_L_3/leg_joint_L_5"


@pytest.fixture
def cesium_page(tmp_path):
    """`curvenet edit` on a shot layer over CesiumMan (an outside character), in the browser."""
    shot = tmp_path / "shot.usda"
    layer = Sdf.Layer.CreateNew(str(shot))
    layer.subLayerPaths.append(str(ASSETS / "CesiumMan.usdz"))
    layer.Save()
    proc = subprocess.Popen(
        [str(binary()), "edit", "shot.usda", "--layer", "rig.usda", "--no-open", "--port", "0"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
        text=True)
    try:
        url = proc.stdout.readline().strip()
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(url, timeout=90_000)
            page.wait_for_function("window.curvenetTest && window.curvenetTest.state().ready",
                                   timeout=60_000)
            yield page
            browser.close()
    finally:
        proc.kill()
        proc.wait()


def test_on_cesium_man_create_proposes_a_path_under_the_skel_root_and_the_search_finds_a_leaf(cesium_page):
    page = cesium_page
    # Not /Arm/NewNet: a free name under the mesh's SkelRoot, preceding on a skinned mesh.
    page.wait_for_function(f"document.querySelector('#new-path').value === '{CESIUM_ROOT}/Curvenet1'")
    assert page.input_value("#new-mesh") == f"{CESIUM_ROOT}/Cesium_Man_2"
    assert page.input_value("#new-rest-pose") == "preceding"
    page.click("#create")
    page.wait_for_function(
        f"curvenetTest.state().curvenets.some(n => n.path === '{CESIUM_ROOT}/Curvenet1')")
    status = page.evaluate("fetch('/api/status', {headers: {'X-Curvenet-Token': "
                           "document.querySelector('meta[name=curvenet-token]').content}})"
                           ".then(r => r.json())")
    sent = {k: v for k, v in status["history"][-1].items() if v is not None}
    assert sent == {"op": "create", "curvenet": f"{CESIUM_ROOT}/Curvenet1",
                    "mesh": f"{CESIUM_ROOT}/Cesium_Man_2", "basis": "bezier",
                    "restPose": "preceding"}, status["history"]
    # The next proposal is past the one just made.
    page.wait_for_function(f"document.querySelector('#new-path').value === '{CESIUM_ROOT}/Curvenet2'")
    # The joint search: the foot's own name finds its full path, which binding would take.
    page.fill("#joint", "leg_joint_L_5")
    page.wait_for_selector(f"#joint-matches li[data-joint='{CESIUM_FOOT}']")
    assert page.eval_on_selector_all("#joint-matches li", "ls => ls.map(l => l.dataset.joint)") == [CESIUM_FOOT]
    assert page.text_content("#joint-note") == f"binds {CESIUM_FOOT}"
    # Half a name lists the joints it begins, each as its full path.
    page.fill("#joint", "leg_joint_R")
    page.wait_for_function("document.querySelectorAll('#joint-matches li').length === 4")
    shown = page.eval_on_selector_all("#joint-matches li", "ls => ls.map(l => l.textContent)")
    assert all(s.startswith("Skeleton_torso_joint_1/leg_joint_R_1") for s in shown), shown
    assert page.text_content("#joint-note").startswith('unknown joint "leg_joint_R"')
    shot(page, "cesium-joint-search")
