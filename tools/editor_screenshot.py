"""Regenerates docs/editor.png: `curvenet edit` on the arm example at frame 24, in Debian's
chromium (headless, WebGL through SwiftShader), as docs/editor.md's command opens it.

    tools/pyenv.sh tools/editor_screenshot.py [--binary target/debug/curvenet] [--out docs/editor.png]

Runs from the repository root on examples/arm itself, so the header shows the layer as a user
types it (examples/arm/rig.usda); the editor writes nothing unless told to save, and this does
not.
"""

import argparse
import subprocess
from pathlib import Path

from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=str(REPO / "target" / "debug" / "curvenet"))
    ap.add_argument("--out", default=str(REPO / "docs" / "editor.png"))
    args = ap.parse_args()
    proc = subprocess.Popen(
        [args.binary, "edit", "examples/arm/shot.usda", "--layer", "examples/arm/rig.usda",
         "--no-open", "--port", "0"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
    try:
        url = proc.stdout.readline().strip()
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(url, timeout=90_000)
            page.wait_for_function("window.curvenetTest && curvenetTest.state().ready", timeout=90_000)
            page.evaluate("curvenetTest.showTime(24)")
            page.wait_for_function("curvenetTest.state().shownTime === 24")
            page.keyboard.press("f")  # frame the arm as it is bent at frame 24
            page.screenshot(path=args.out)
            browser.close()
    finally:
        proc.kill()
        proc.wait()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
