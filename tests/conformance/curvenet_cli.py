"""Runs the curvenet binary under test and compares point sets the way the conformance tests need."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

from pxr import Usd, UsdGeom

REPO = Path(__file__).resolve().parents[2]
ASSETS = REPO.parent / "shared" / "assets"
EXAMPLE_SHOT = REPO / "examples" / "arm" / "shot.usda"
# The same shot with the curvenet's envelope at 0: skinning alone, what UsdSkel computes too.
SKIN_SHOT = EXAMPLE_SHOT.parent / "shot_skin.usda"


def binary():
    """The curvenet executable: $CURVENET_BIN, else the debug build of this checkout."""
    path = Path(os.environ.get("CURVENET_BIN", REPO / "target" / "debug" / "curvenet"))
    if not path.exists():
        raise RuntimeError(f"curvenet binary not found at {path}; build it or set CURVENET_BIN")
    return path


def run(*args, check=True):
    """Run `curvenet ARGS`; return the completed process (stdout/stderr as text)."""
    proc = subprocess.run([str(binary()), *map(str, args)], capture_output=True, text=True,
                          stdin=subprocess.DEVNULL)
    if check and proc.returncode != 0:
        raise AssertionError(f"curvenet {' '.join(map(str, args))} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


def run_json(*args):
    return json.loads(run(*args, "--json").stdout)


def open_fresh(path):
    """A stage on `path` whose layers are re-read from disk: Sdf keeps opened layers in a
    registry, so a stage opened after the CLI rewrote a layer would otherwise see the old one."""
    stage = Usd.Stage.Open(str(path))
    for layer in stage.GetUsedLayers():
        layer.Reload()
    return Usd.Stage.Open(str(path))


def world_points(stage, path, time):
    """A point-based prim's points in world space at `time`."""
    prim = stage.GetPrimAtPath(path)
    pts = UsdGeom.PointBased(prim).GetPointsAttr().Get(time)
    xf = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time)
    return [xf.Transform(p) for p in pts]


def diagonal(points):
    lo = [min(p[i] for p in points) for i in range(3)]
    hi = [max(p[i] for p in points) for i in range(3)]
    return sum((h - l) ** 2 for h, l in zip(hi, lo)) ** 0.5


def max_distance(a, b):
    assert len(a) == len(b)
    return max(((p - q).GetLength() for p, q in zip(a, b)), default=0.0)


def meshes(stage):
    return [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]


def frames(stage):
    start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
    return [start + i for i in range(int(end - start) + 1)]


def interrupted(cmd, tmp_path, ready):
    """Run `cmd` in `tmp_path`, wait for the line `ready` on its stdout (if given), give it 1.5 s
    of work, send it SIGINT (Ctrl-C) and return its exit code, stdout, stderr and the names of
    the files then in `tmp_path`."""
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=tmp_path)
    if ready:
        assert proc.stdout.readline().strip() == ready
    time.sleep(1.5)
    assert proc.poll() is None, "the bake ended before it could be interrupted: give it more samples"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out, err, sorted(p.name for p in tmp_path.iterdir())
