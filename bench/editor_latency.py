"""Editor latency: `curvenet edit` driven over HTTP as the page drives it, on this machine.

    tools/pyenv.sh bench/editor_latency.py [--binary target/release/curvenet] [--points 50000] [--repeat 20]

Starts the real server (`curvenet edit --no-open --port 0`) and times, with one keep-alive
connection as a browser holds:
  * the arm example (examples/arm, copied): a knot slide's round trip as the page makes it after
    a drag, i.e. `POST /api/op` (the operation, then the deformers re-bind on the pending state),
    `GET /api/scene` (the curvenets as edited) and `GET /api/frame` of the current frame
    (evaluated anew: every frame is stale after an edit); the slide alternates +d / -d so the
    knot stays near where it started;
  * a frame fetch on bench/skinning.py's tube (--points, skinned by 32 joints with 4 influences)
    with and without its profile curvenet (five rings and a line, `restPose = preceding`): the
    first fetch of each frame (evaluate + encode + transfer) and a fetch of a frame already
    served (transfer of the cached bytes);
  * the same knot slide round trip on the tube with the profile curvenet (a 50k-point re-bind);
    an envelope change's round trip and the undo of a slide (both re-bind nothing: the session's
    bind cache holds the bind), and the check the page asks for after an edit (on the live
    evaluator's binds); `GET /api/status`'s bind counts are checked for each;
  * then playback of its frames at 24 fps, as the play button asks for them: the server
    evaluates the next frames in the pauses between requests, so each is sent from its cache.
The tube is laid out as a shot is: shot.usda sublayers an (empty) rig.usda, which the editor
edits, over the generated tube.usdc (a layer sublayered under the one defining the curvenet
would be weaker than it, and the edit would not show).
Prints the median and best of --repeat runs, in milliseconds. Goals (issue 13): a knot slide on
the arm within 100 ms; a 50k-point frame served within 20 ms.
Needs a release build: cargo build --ignore-rust-version --release -p curvenet-cli --features opensubdiv
"""

import argparse
import http.client
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import parse_qs, urlparse

sys.path.insert(0, str(Path(__file__).resolve().parent))
from skinning import REPO, build_stage  # noqa: E402  (one home for the benchmark tube)
from pxr import Sdf  # noqa: E402  (after skinning, which points usd-core at the schema plugin)


def tube_shot(tmp, name, points, frames, profile):
    """NAME.usdc (the tube), rig_NAME.usda (empty) and shot_NAME.usda sublayering both, with the
    tube's stage metadata; returns (shot, rig, points)."""
    model = tmp / f"{name}.usdc"
    n = build_stage(model, points, frames, 4, 32, profile=profile)
    rig = tmp / f"rig_{name}.usda"
    Sdf.Layer.CreateNew(str(rig)).Save()
    shot = Sdf.Layer.CreateNew(str(tmp / f"shot_{name}.usda"))
    src = Sdf.Layer.FindOrOpen(str(model))
    for key in src.pseudoRoot.ListInfoKeys():
        if key != "subLayers":
            shot.pseudoRoot.SetInfo(key, src.pseudoRoot.GetInfo(key))
    shot.subLayerPaths = [rig.name, model.name]
    shot.Save()
    return Path(shot.realPath), rig, n


class Editor:
    """A running `curvenet edit` and one persistent connection to it."""

    def __init__(self, binary, stage, layer):
        self.proc = subprocess.Popen(
            [str(binary), "edit", str(stage), "--layer", str(layer), "--no-open", "--port", "0"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
        url = urlparse(self.proc.stdout.readline().strip())
        if not url.port:
            self.close()
            sys.exit(f"curvenet edit {stage} did not print its URL")
        self.token = parse_qs(url.query)["token"][0]
        self.conn = http.client.HTTPConnection("127.0.0.1", url.port)

    def request(self, method, path, body=None):
        headers = {"X-Curvenet-Token": self.token}
        if body is not None:
            headers["Content-Type"] = "application/json"
            body = json.dumps(body)
        self.conn.request(method, path, body=body, headers=headers)
        r = self.conn.getresponse()
        data = r.read()
        if r.status != 200:
            sys.exit(f"{method} {path}: {r.status} {data[:300]!r}")
        return data

    def timed(self, method, path, body=None):
        t0 = time.perf_counter()
        data = self.request(method, path, body)
        return time.perf_counter() - t0, data

    def close(self):
        self.proc.kill()
        self.proc.wait()


def first_knot(editor, net):
    scene = json.loads(editor.request("GET", "/api/scene"))
    c = next(c for c in scene["curvenets"] if c["path"] == net)
    return c["knots"][0]


def binds(editor, net):
    """How many binds the session has made of `net` (`GET /api/status`)."""
    status = json.loads(editor.request("GET", "/api/status"))
    return status["binds"].get(net, {}).get("binds", 0)


def slide_by(by, i):
    """The i-th slide: alternating +by / -by so the knot stays near where it started, each a
    little longer than the last so that no slide returns the knot to a place it was (the bind
    cache would then find that state's bind and the slide would not re-bind)."""
    sign = 1 if i % 2 == 0 else -1
    return [sign * (1 + 0.05 * i) * x for x in by]


def round_trip(editor, method, path, body, time_code):
    """(op, scene, frame, total) seconds of one edit as the page makes it, and the frame."""
    op, _ = editor.timed(method, path, body)
    scene, _ = editor.timed("GET", "/api/scene?meshes=0")
    frame, data = editor.timed("GET", f"/api/frame?t={time_code}")
    return (op, scene, frame, op + scene + frame), data


def slide_round_trips(editor, net, time_code, by, repeat):
    """(op, scene, frame, total) seconds per round trip; each slide must re-bind `net`."""
    knot = first_knot(editor, net)
    before = editor.request("GET", f"/api/frame?t={time_code}")
    out = []
    for i in range(repeat):
        bound = binds(editor, net)
        slide = {"op": "slide", "curvenet": net, "knot": knot, "by": slide_by(by, i)}
        row, data = round_trip(editor, "POST", "/api/op", slide, time_code)
        if i == 0 and data == before:
            sys.exit(f"{net}: the slide did not change frame {time_code}; nothing to measure")
        if binds(editor, net) != bound + 1:
            sys.exit(f"{net}: slide {i} did not re-bind it once")
        out.append(row)
    return out


def envelope_round_trips(editor, net, time_code, repeat):
    """Round trips of an envelope change (0.9, 1, 0.9, ...), which must re-bind nothing."""
    bound = binds(editor, net)
    out = [round_trip(editor, "POST", "/api/op",
                      {"op": "set", "curvenet": net, "values": {"curvenet:envelope": 0.9 if i % 2 == 0 else 1.0}},
                      time_code)[0]
           for i in range(repeat)]
    if binds(editor, net) != bound:
        sys.exit(f"{net}: an envelope change re-bound it")
    return out


def undo_round_trips(editor, net, time_code, by, repeat):
    """Round trips of the undo of a knot slide (the slide itself not timed)."""
    knot = first_knot(editor, net)
    out = []
    for i in range(repeat):
        editor.request("POST", "/api/op", {"op": "slide", "curvenet": net, "knot": knot, "by": slide_by(by, i)})
        editor.request("GET", f"/api/frame?t={time_code}")
        bound = binds(editor, net)
        out.append(round_trip(editor, "POST", "/api/undo", {}, time_code)[0])
        if binds(editor, net) != bound:
            sys.exit(f"{net}: undo re-bound it")
    return out


def checks_after_an_edit(editor, net, repeat):
    """Seconds of `GET /api/check` after an envelope change, as the page asks after each edit;
    it must bind nothing."""
    bound = binds(editor, net)
    out = []
    for i in range(repeat):
        editor.request("POST", "/api/op", {"op": "set", "curvenet": net,
                                           "values": {"curvenet:envelope": 0.9 if i % 2 == 0 else 1.0}})
        took, _ = editor.timed("GET", "/api/check")
        out.append(took)
    if binds(editor, net) != bound:
        sys.exit(f"{net}: check bound it")
    return out


def frame_fetches(editor, times):
    """(first fetch, cached fetch, bytes) per time code."""
    out = []
    for t in times:
        first, data = editor.timed("GET", f"/api/frame?t={t}")
        cached, _ = editor.timed("GET", f"/api/frame?t={t}")
        out.append((first, cached, len(data)))
    return out


def playback(editor, times, rate=24.0):
    """Seconds per fetch while playing `times` at `rate` frames per second, as the page's play
    button asks for them: the first starts playback, each next one is due 1/rate later (or when
    the previous one has come, if later). Between them the server evaluates frames ahead."""
    editor.request("GET", f"/api/frame?t={times[0]}")
    due = time.perf_counter()
    out = []
    for t in times[1:]:
        due += 1.0 / rate
        time.sleep(max(0.0, due - time.perf_counter()))
        took, _ = editor.timed("GET", f"/api/frame?t={t}")
        out.append(took)
    return out


def ms(values):
    return f"{1e3 * statistics.median(values):8.1f} {1e3 * min(values):8.1f}"


def report_slides(name, rows, op="POST /api/op (edit + re-bind)"):
    print(f"{name}")
    for k, label in enumerate([op, "GET /api/scene?meshes=0", "GET /api/frame (evaluate)",
                               "round trip"]):
        print(f"  {label:34}{ms([r[k] for r in rows])}")


def report_frames(name, rows):
    print(f"{name} ({rows[0][2] / 1e6:.2f} MB per frame)")
    print(f"  {'first fetch (evaluate + send)':34}{ms([r[0] for r in rows])}")
    print(f"  {'cached fetch (send)':34}{ms([r[1] for r in rows])}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=str(REPO / "target" / "release" / "curvenet"))
    ap.add_argument("--points", type=int, default=50000)
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    if not Path(args.binary).exists():
        sys.exit(f"no binary at {args.binary}: "
                 "cargo build --ignore-rust-version --release -p curvenet-cli --features opensubdiv")
    print(f"{'milliseconds':36}{'median':>8} {'best':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        arm = tmp / "arm"
        arm.mkdir()
        for p in (REPO / "examples" / "arm").iterdir():
            if p.is_file():
                shutil.copy(p, arm / p.name)
        ed = Editor(args.binary, arm / "shot.usda", arm / "rig.usda")
        try:
            report_slides("arm: knot slide at frame 24",
                          slide_round_trips(ed, "/Arm/ElbowNet", 24, [0.03, 0.0, 0.0], args.repeat))
            report_frames("arm: frame", frame_fetches(ed, range(1, 1 + min(args.repeat, 48))))
        finally:
            ed.close()
        frames = args.repeat + 1
        for profile in (False, True):
            stage, rig, n = tube_shot(tmp, "tube_profile" if profile else "tube_skin", args.points, frames, profile)
            ed = Editor(args.binary, stage, rig)
            try:
                what = "skinning + profile curvenet" if profile else "skinning"
                report_frames(f"tube, {n} points, {what}: frame", frame_fetches(ed, range(1, frames)))
                if profile:
                    few = max(3, args.repeat // 4)
                    report_slides(f"tube, {n} points, {what}: knot slide at frame 1",
                                  slide_round_trips(ed, "/Bench/Net", 1, [0.05, 0.0, 0.0], few))
                    report_slides(f"tube, {n} points, {what}: envelope change at frame 1",
                                  envelope_round_trips(ed, "/Bench/Net", 1, args.repeat),
                                  op="POST /api/op (no re-bind)")
                    report_slides(f"tube, {n} points, {what}: undo of a knot slide at frame 1",
                                  undo_round_trips(ed, "/Bench/Net", 1, [0.05, 0.0, 0.0], few),
                                  op="POST /api/undo (no re-bind)")
                    print(f"tube, {n} points, {what}: check after an edit")
                    print(f"  {'GET /api/check (no bind)':34}{ms(checks_after_an_edit(ed, '/Bench/Net', few))}")
                    # After the slides every frame is stale again: play them from the start.
                    print(f"tube, {n} points, {what}: playback at 24 fps after an edit")
                    print(f"  {'fetch of each next frame':34}{ms(playback(ed, list(range(1, frames))))}")
            finally:
                ed.close()


if __name__ == "__main__":
    main()
