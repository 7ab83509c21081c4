"""The README's farm recipe under a real scheduler: Debian's SLURM, as a single-node cluster that
tools/slurm_cluster.sh starts for this module and stops after it (tests/run_all.sh installs
slurm-wlm and munge). examples/farm/bake.sbatch, the script users copy, is submitted as the
README says: `sbatch --array` over the chunks, then the stitch as a job depending on them
(`--dependency=afterok`). The stitched bake must equal a single-layer bake at every time code; a
task that fails on a bad frame must leave its array failed, the stitch not run and no partial
output, and a rerun of just that task must complete the bake.

There is no skipping here: without root, SLURM or munge the cluster cannot start and the test
fails, saying why (conftest.py fails the run on any skip anyway)."""

import os
import socket
import subprocess
import time

import pytest
from pxr import Gf, Usd, UsdSkel, Vt

import curvenet_cli as cli
from test_blend_shapes_dq import MESH, build

CLUSTER = cli.REPO / "tools" / "slurm_cluster.sh"
SCRIPT = cli.REPO / "examples" / "farm" / "bake.sbatch"
FRAMES, CHUNK = "1:12", 3
TASKS = 4  # ceil(12 frames / 3), as the README computes it
BAD_FRAME, BAD_TASK = 8, 2  # frame 8 is in chunk 2 (frames 7..9)
FLAGS = ["--velocities"]
DONE = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY",
        "PREEMPTED", "BOOT_FAIL", "DEADLINE"}


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    """The cluster's environment (SLURM_CONF, and CURVENET for the script), for this module."""
    cluster = tmp_path_factory.mktemp("slurm") / "cluster"
    env = {**os.environ, "CURVENET_SLURM_DIR": str(cluster), "CURVENET": str(cli.binary()),
           "CURVENET_SLURM_PORT": str(free_port_pair())}
    started = subprocess.run([str(CLUSTER), "start"], env=env, capture_output=True, text=True)
    assert started.returncode == 0, f"SLURM cannot run here:\n{started.stderr}"
    env["SLURM_CONF"] = str(cluster / "slurm.conf")
    pids = [int((cluster / f"{d}.pid").read_text()) for d in ("munged", "slurmctld", "slurmd")]
    try:
        yield env
    finally:
        subprocess.run([str(CLUSTER), "stop"], env=env, check=True)
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)  # nothing left running
    assert not cluster.exists()


def free_port_pair():
    """A port that is free, with the next one free too (slurmctld's and slurmd's), so that the
    cluster starts beside another (a real one on 6817, or a second test run)."""
    for _ in range(100):
        with socket.socket() as a:
            a.bind(("", 0))
            port = a.getsockname()[1]
            with socket.socket() as b:
                try:
                    b.bind(("", port + 1))
                except OSError:
                    continue
                return port
    raise AssertionError("no two consecutive free ports")


def sbatch(env, cwd, *args):
    proc = subprocess.run(["sbatch", "--parsable", *map(str, args)], env=env, cwd=cwd,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().split(";")[0]


def states(env, job):
    """{array task id or "job": (state, reason)} of a job as scontrol shows it."""
    out = subprocess.run(["scontrol", "show", "job", "-o", job], env=env, capture_output=True,
                         text=True, check=True).stdout
    found = {}
    for line in out.splitlines():
        fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
        found[fields.get("ArrayTaskId", "job")] = (fields["JobState"], fields.get("Reason"))
    return found


def wait(env, *jobs):
    """Waits for every task of `jobs` to end; returns their states. The deadline only stops a
    hung scheduler from hanging the suite: nothing here asserts how long a job takes."""
    deadline = time.monotonic() + 600
    while True:
        found = [states(env, j) for j in jobs]
        if all(s in DONE for f in found for s, _ in f.values()):
            return found
        assert time.monotonic() < deadline, f"jobs still running: {found}"
        time.sleep(0.2)


def submit_recipe(env, cwd, stage, out, tasks=f"0-{TASKS - 1}"):
    """The README's recipe: the array over the chunks, then the dependent stitch."""
    array = sbatch(env, cwd, f"--array={tasks}", SCRIPT, stage, out, FRAMES, CHUNK, *FLAGS)
    stitch = sbatch(env, cwd, f"--dependency=afterok:{array}", "--kill-on-invalid-dep=yes",
                    SCRIPT, stage, out, FRAMES, CHUNK, *FLAGS)
    return array, stitch


def assert_equals_single_bake(stage, out, tmp_path):
    single = tmp_path / "single.usdc"
    cli.run("bake", stage, "-o", single, "--frames", FRAMES, *FLAGS)
    a, b = cli.open_fresh(single), cli.open_fresh(out)
    pa, pb = a.GetPrimAtPath(MESH), b.GetPrimAtPath(MESH)
    assert b.GetStartTimeCode() == 1 and b.GetEndTimeCode() == 12
    for t in range(1, 13):
        for name in ("points", "extent", "normals", "velocities"):
            va, vb = pa.GetAttribute(name).Get(t), pb.GetAttribute(name).Get(t)
            assert va is not None and vb is not None and list(va) == list(vb), f"{name} at {t}"


def test_the_farm_recipe_stitches_to_the_single_bake(slurm, tmp_path):
    stage = tmp_path / "tube.usda"
    build(stage, frames=range(1, 13), tcps=30)
    out = tmp_path / "bakes" / "tube.usdc"
    out.parent.mkdir()
    array, stitch = submit_recipe(slurm, tmp_path, stage, out)
    tasks, stitched = wait(slurm, array, stitch)
    assert sorted(tasks) == [str(k) for k in range(TASKS)]
    assert all(s == "COMPLETED" for s, _ in tasks.values()), tasks
    assert stitched["job"][0] == "COMPLETED", stitched
    assert_equals_single_bake(stage, out, tmp_path)


def spoil_frame(stage, frame, good=None):
    """Makes a joint rotation at `frame` NaN (a bad frame), or puts `good` back; returns what
    was there."""
    usd = Usd.Stage.Open(str(stage))
    rotations = UsdSkel.Animation(usd.GetPrimAtPath("/Char/Anim")).GetRotationsAttr()
    was = rotations.Get(frame)
    if good is None:
        bad = list(was)
        bad[1] = Gf.Quatf(float("nan"), 0, 0, 0)
        good = Vt.QuatfArray(bad)
    rotations.Set(good, frame)
    usd.GetRootLayer().Save()
    return was


def test_a_failed_task_fails_the_array_and_a_rerun_of_it_completes_the_bake(slurm, tmp_path):
    stage = tmp_path / "tube.usda"
    build(stage, frames=range(1, 13), tcps=30)
    good = spoil_frame(stage, BAD_FRAME)
    out = tmp_path / "bakes" / "tube.usdc"
    out.parent.mkdir()
    array, stitch = submit_recipe(slurm, tmp_path, stage, out)
    tasks, stitched = wait(slurm, array, stitch)
    assert tasks[str(BAD_TASK)][0] == "FAILED", tasks
    assert all(s == "COMPLETED" for k, (s, _) in tasks.items() if k != str(BAD_TASK)), tasks
    assert stitched["job"] == ("CANCELLED", "DependencyNeverSatisfied"), stitched
    # No partial output: the other chunks' clips, whole, and nothing else.
    assert sorted(p.name for p in out.parent.iterdir()) == \
        [f"tube.chunk{k:04d}.usdc" for k in range(TASKS) if k != BAD_TASK]
    log = (tmp_path / f"curvenet-bake-{array}_{BAD_TASK}.out").read_text()
    assert f"{stage.name}: /Char/Anim.rotations" in log and f"time {BAD_FRAME}" in log, log

    spoil_frame(stage, BAD_FRAME, good)  # the animator fixes the frame
    rerun, stitch = submit_recipe(slurm, tmp_path, stage, out, tasks=str(BAD_TASK))
    tasks, stitched = wait(slurm, rerun, stitch)
    assert [s for s, _ in tasks.values()] == ["COMPLETED"], tasks
    assert stitched["job"][0] == "COMPLETED", stitched
    assert_equals_single_bake(stage, out, tmp_path)
