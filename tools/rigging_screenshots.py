"""Regenerates the pictures of docs/rigging.md: CesiumMan's four limbs rigged in `curvenet edit`,
step by step, in Debian's chromium (headless, WebGL through SwiftShader).

    tools/pyenv.sh tools/rigging_screenshots.py [--binary target/debug/curvenet] [--out-dir docs/rigging]

Works on a copy of ../shared/assets/CesiumMan.usdz in a temporary directory, opened as a rigger
opens it (`curvenet edit CesiumMan.usdz --layer rig.usda --anim-layer anim.usda`); Save and the
bake write there, never into the repository. The rings at the elbows and knees are drawn through
the editor's HTTP API from the page (the back of a limb cannot be clicked), their ends found by
ray casting the mesh as tests/conformance/test_rigging.py does; then the page shows what the
server holds (`curvenetTest.refresh()`, what it does after any edit). Writes 01-opened.png …
08-baked.png and prints one line per picture with what it shows.
"""

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "conformance"))
import conftest  # noqa: E402,F401  (the schema plugin's path, before pxr is imported)

import numpy as np  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402
from pxr import Usd, UsdGeom  # noqa: E402

import curvenet_cli as cli  # noqa: E402
from test_authoring import MESH  # noqa: E402
from test_rigging import LIMBS, joint_world, ring_strokes, triangles, world  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]
# The frame the left knee bends most (about 117 degrees) in CesiumMan's walk.
BENT = 10
# The order the limbs are rigged in: the left knee first, then the others.
ORDER = ["LeftKnee", "RightKnee", "LeftElbow", "RightElbow"]
# Camera directions (towards the camera, world space): CesiumMan faces +Z, its left is +X.
FRONT = [0.45, 0.25, 1.0]
LEFT = [1.0, 0.3, 0.7]

# The page's API call, with the session token the page carries.
API = """async ([method, path, body]) => {
  const r = await fetch(path, {method, headers: {'X-Curvenet-Token':
    document.querySelector('meta[name=curvenet-token]').content}, body: body ? JSON.stringify(body) : undefined});
  const data = await r.json();
  if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${data.error}`);
  return data;
}"""


class Page:
    def __init__(self, page, out_dir):
        self.page, self.out_dir, self.shots = page, out_dir, 0

    def call(self, method, path, body=None):
        return self.page.evaluate(API, [method, path, body])

    def op(self, body):
        """An operation through the API, then the page shows the server's state, as after an edit."""
        result = self.call("POST", "/api/op", body)["result"]
        self.refresh()
        return result

    def refresh(self):
        assert self.page.evaluate("curvenetTest.refresh()"), self.page.evaluate("curvenetTest.state().lastError")
        self.idle()

    def idle(self):
        self.page.wait_for_function("curvenetTest.state().ready && !curvenetTest.state().busy", timeout=300_000)

    def state(self):
        return self.page.evaluate("curvenetTest.state()")

    def show_time(self, t):
        self.page.evaluate(f"curvenetTest.showTime({t})")
        self.page.wait_for_function(f"curvenetTest.state().shownTime === {t}", timeout=300_000)
        self.idle()

    def frame(self, points=None, view=None):
        """Frames world points (every mesh for None), as the F key frames the selected knots,
        seen from `view` (a world direction towards the camera; None keeps the current one)."""
        self.page.evaluate("([pts, from]) => curvenetTest.frame(pts, from)",
                           [None if points is None else [list(map(float, p)) for p in points], view])

    def frame_nets(self, nets, pad, view=None):
        """Frames the knots of `nets` as the frame shows them, `pad` around their centre."""
        knots = np.array([k["world"] for n in nets for k in self.page.evaluate(f"curvenetTest.knots('{n}')")])
        centre = knots.mean(0)
        self.frame(list(knots) + [centre + d for d in np.vstack([np.eye(3), -np.eye(3)]) * pad], view)

    def reveal(self, selector):
        """Scrolls the side panel so that `selector` shows."""
        self.page.eval_on_selector(selector, "e => e.scrollIntoView({block: 'center'})")

    def shot(self, name, what):
        self.shots += 1
        path = self.out_dir / f"{self.shots:02d}-{name}.png"
        self.page.wait_for_timeout(300)  # let the last render land
        self.page.screenshot(path=str(path))
        print(f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path}: {what}")

    def select(self, net, knots):
        """Selects knots of `net` with the select tool: a click on one, a box around several."""
        self.page.check("input[name=tool][value=select]")
        self.page.keyboard.press("Escape")
        shown = {k["index"]: k["world"] for k in self.page.evaluate(f"curvenetTest.knots('{net}')")}
        xy = np.array([self.page.evaluate("([x, y, z]) => curvenetTest.project(x, y, z)", shown[k])
                       for k in knots])
        if len(knots) == 1:
            self.page.mouse.click(*xy[0])
        else:
            lo, hi = xy.min(0) - 12, xy.max(0) + 12
            self.page.mouse.move(*lo)
            self.page.mouse.down()
            self.page.mouse.move(*hi, steps=6)
            self.page.mouse.up()
        return self.state()["selected"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=str(REPO / "target" / "debug" / "curvenet"))
    ap.add_argument("--out-dir", default=str(REPO / "docs" / "rigging"))
    args = ap.parse_args()
    out_dir = Path(args.out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    binary = str(Path(args.binary).resolve())
    with tempfile.TemporaryDirectory(prefix="curvenet-rigging-") as tmp:
        tmp = Path(tmp)
        asset = tmp / "CesiumMan.usdz"
        shutil.copy(cli.ASSETS / "CesiumMan.usdz", asset)
        proc = subprocess.Popen(
            [binary, "edit", asset.name, "--layer", "rig.usda", "--anim-layer", "anim.usda",
             "--no-open", "--port", "0"],
            cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
        try:
            url = proc.stdout.readline().strip()
            if not url:
                raise SystemExit("curvenet edit did not start")
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
                page = browser.new_page(viewport={"width": 1200, "height": 800})
                page.goto(url, timeout=90_000)
                page.wait_for_function("window.curvenetTest && curvenetTest.state().ready", timeout=300_000)
                rig(Page(page, out_dir), tmp, binary)
                browser.close()
        finally:
            proc.kill()
            proc.wait()


def rig(ed, tmp, binary):
    page = ed.page
    stage = Usd.Stage.Open(str(tmp / "CesiumMan.usdz"))
    joints = joint_world(stage)
    pts, tris = world(stage, MESH), triangles(stage, MESH)
    ed.idle()
    ed.frame(None, FRONT)
    ed.shot("opened", "CesiumMan.usdz opened as it is; the header names rig.usda")

    # (2) The create panel's proposal, taken as it is.
    page.wait_for_function("document.querySelector('#new-path').value.endsWith('/Curvenet1')", timeout=120_000)
    proposal = page.input_value("#new-path")
    page.click("#create")
    page.wait_for_function(f"curvenetTest.state().curvenets.some(n => n.path === '{proposal}')", timeout=300_000)
    ed.idle()
    page.wait_for_function("document.querySelector('#new-path').value.endsWith('/Curvenet2')", timeout=120_000)
    ed.reveal("#create")
    ed.shot("created", f"the create panel proposed {proposal.rsplit('/', 1)[1]}, preceding; Create took it")

    # (3) A ring around the left knee, drawn through the API, its knots bound by the skin.
    nets = {"LeftKnee": proposal}
    drawn = ed.op({"op": "draw", "curvenet": proposal,
                   "strokes": ring_strokes(joints, pts, tris, *LIMBS["LeftKnee"])})
    assert len(drawn["boundFromSkin"]) == drawn["knots"], drawn
    ed.frame_nets([proposal], 0.22, LEFT)
    bound = next(n for n in ed.call("GET", "/api/scene?meshes=0")["curvenets"] if n["path"] == proposal)["bound"]
    assert all(bound), bound
    ed.reveal("#bind-skin")
    ed.shot("knee-ring", f"a ring of {drawn['knots']} knots around the left knee, bound by the skin "
            f"(knots {drawn['boundFromSkin']})")

    # (4) A ring at each elbow and knee, one curvenet per limb, each with the panel's proposal.
    for name in ORDER[1:]:
        ed.idle()
        page.wait_for_function("document.querySelector('#new-path').value !== ''", timeout=120_000)
        path = page.input_value("#new-path")
        page.click("#create")
        page.wait_for_function(f"curvenetTest.state().curvenets.some(n => n.path === '{path}')", timeout=300_000)
        ed.idle()
        got = ed.op({"op": "draw", "curvenet": path, "strokes": ring_strokes(joints, pts, tris, *LIMBS[name])})
        assert len(got["boundFromSkin"]) == got["knots"], got
        nets[name] = path
    page.keyboard.press("Escape")
    ed.refresh()
    page.wait_for_function("document.querySelector('#check').textContent.trim() !== ''", timeout=300_000)
    check = page.text_content("#check")
    assert check == "no problems found", check
    ed.frame(None, FRONT)
    ed.reveal("#check")
    ed.shot("four-limbs", f"four curvenets, {', '.join(n.rsplit('/', 1)[1] for n in nets.values())}; check: {check}")

    # (5) The reach region while the drop-off field of the left knee's curvenet is edited, at the
    # frame the left knee bends most.
    ed.show_time(BENT)
    ed.frame_nets([nets["LeftKnee"]], 0.3, LEFT)
    page.select_option("#net", proposal)
    field = "#settings [data-property='curvenet:profile:dropoffDistance']"
    page.focus(field)
    page.wait_for_function("curvenetTest.reach().shown && curvenetTest.reach().count !== null"
                           " && !curvenetTest.reach().pending", timeout=120_000)
    derived = page.evaluate("curvenetTest.reach()")
    page.fill(field, "0.15")
    page.wait_for_function("curvenetTest.reach().text === '0.15' && !curvenetTest.reach().pending", timeout=120_000)
    ed.reveal(field)
    ed.shot("reach", f"typing 0.15: {page.text_content('#reach-summary')} (derived: {derived['count']} points,"
            f" radius {derived['radius']:.3f})")
    # Not applied: the field goes back to what it held and loses the focus.
    before = len(ed.call("GET", "/api/status")["history"])
    page.fill(field, "0")
    page.press(field, "Tab")
    ed.idle()
    history = ed.call("GET", "/api/status")["history"]
    if len(history) != before:
        page.click("#undo")
        ed.idle()

    # (6) The touched-points overlay there.
    page.check("#show-touched")
    page.wait_for_function(f"(t => t.time === {BENT} && t.meshes.length === 1)(curvenetTest.touched())",
                           timeout=300_000)
    at_one = page.text_content("#touched-summary")
    # Saturated at 0.1 % of the diagonal instead of 1 %: what little the rings add, around them.
    page.fill("#touched-threshold", "0.1")
    page.wait_for_function("curvenetTest.touched().percent === 0.1", timeout=60_000)
    ed.reveal("#show-touched")
    ed.shot("touched", f"frame {BENT}: at 1 %, {at_one}; at 0.1 %, {page.text_content('#touched-summary')}")
    page.fill("#touched-threshold", "1")
    page.wait_for_function("curvenetTest.touched().percent === 1", timeout=60_000)

    # (7) The animator pushes the front knot of the left knee ring out at the bent frame.
    page.check("input[name=tool][value=animate]")
    shown = page.evaluate(f"curvenetTest.knots('{proposal}')")
    front = max(shown, key=lambda k: k["world"][2])  # the front of the knee (+Z)
    centre = np.mean([k["world"] for k in shown], axis=0)
    out = np.array(front["world"]) - centre
    diag = cli.diagonal([tuple(p) for p in pts])
    by = (out / np.linalg.norm(out) * 0.03 * diag).tolist()
    ed.select(proposal, [front["index"]])
    page.check("input[name=tool][value=animate]")
    page.wait_for_function("curvenetTest.gizmo().attached", timeout=60_000)
    ed.op({"op": "adjust-drag", "curvenet": proposal, "knot": front["index"], "time": BENT, "by": by})
    page.check("#show-touched")
    page.wait_for_function(f"(t => t.time === {BENT} && t.meshes.length === 1)(curvenetTest.touched())",
                           timeout=300_000)
    key = ed.call("GET", "/api/status")["history"][-1]
    ed.reveal("#show-touched")
    ed.shot("adjusted", f"knot {front['index']} keyed at frame {BENT} ({json.dumps(key.get('translate'))} in its frame): "
            f"{page.text_content('#touched-summary')}")

    # (8) Save, bake, and the baked frame beside what the editor shows.
    page.click("#save")
    page.wait_for_function("curvenetTest.state().dirty === false && !curvenetTest.state().busy", timeout=300_000)
    saved = page.text_content("#message")
    status = ed.call("GET", "/api/status")
    baked = tmp / "baked.usdc"
    subprocess.run([binary, "bake", status["editStage"], "-o", baked.name], cwd=tmp, check=True,
                   capture_output=True)
    result = Usd.Stage.Open(str(baked))
    points = np.array(UsdGeom.Mesh(result.GetPrimAtPath(MESH)).GetPointsAttr().Get(BENT))
    page.uncheck("#show-touched")
    page.check("input[name=tool][value=select]")
    page.keyboard.press("Escape")
    ed.idle()
    shown_pts = np.array(page.evaluate(f"curvenetTest.meshPoints('{MESH}')")).reshape(-1, 3)
    worst = float(np.abs(shown_pts - points).max())
    assert worst < 1e-5, f"the viewport differs from the bake by {worst}"
    ed.frame(None, FRONT)
    ed.shot("baked", f"{saved}; baked {baked.name}: frame {BENT} equals the viewport within {worst:.1e}")


if __name__ == "__main__":
    main()
