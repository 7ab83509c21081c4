"""Farm-chunked bakes: one value clip per chunk, baked by separate processes in parallel, and a
layer that stitches them with USD value clips. Opened in usd-core, the stitched result equals a
single bake at every frame."""

import subprocess

import pytest
from pxr import Usd

import curvenet_cli as cli
from conftest import describe, new_bake_findings

WIRE_SHOT = cli.EXAMPLE_SHOT.parent / "shot_wire.usda"
PRIMS = ["/Arm/Mesh", "/Arm/ElbowNet"]


def run_chunks_in_parallel(src, out, chunk, count):
    procs = [subprocess.Popen([str(cli.binary()), "bake", str(src), "-o", str(out), "--chunk", str(chunk),
                               "--chunk-index", str(k)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              stdin=subprocess.DEVNULL)
             for k in range(count)]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err.decode()


@pytest.mark.parametrize("src", [WIRE_SHOT, cli.ASSETS / "CesiumMan.usdz"], ids=lambda p: p.name)
def test_parallel_chunks_stitch_to_the_single_bake(tmp_path, src):
    single = tmp_path / "single.usdc"
    cli.run("bake", src, "-o", single)
    out = tmp_path / "farm" / "shot.usdc"
    out.parent.mkdir()
    frames = len(cli.frames(Usd.Stage.Open(str(src))))
    chunk = 10
    count = -(-frames // chunk)
    run_chunks_in_parallel(src, out, chunk, count)
    assert not out.exists(), "chunk jobs write only their clips"
    cli.run("bake", src, "-o", out, "--chunk", chunk, "--stitch")
    clips = sorted(p.name for p in out.parent.glob("shot.chunk*.usdc"))
    assert clips == [f"shot.chunk{k:04d}.usdc" for k in range(count)]
    a, b = Usd.Stage.Open(str(single)), Usd.Stage.Open(str(out))
    prims = [p for p in PRIMS if a.GetPrimAtPath(p)] or [m.GetPath() for m in cli.meshes(a)]
    for t in cli.frames(a):
        for p in prims:
            pa = a.GetPrimAtPath(p).GetAttribute("points").Get(t)
            pb = b.GetPrimAtPath(p).GetAttribute("points").Get(t)
            assert pb is not None and list(pa) == list(pb), f"{p} at frame {t}"
            assert a.GetPrimAtPath(p).GetAttribute("extent").Get(t) == b.GetPrimAtPath(p).GetAttribute("extent").Get(t)
    assert b.GetStartTimeCode() == a.GetStartTimeCode() and b.GetEndTimeCode() == a.GetEndTimeCode()
    new = new_bake_findings(src, b)
    assert not new, describe(new)


def test_one_process_bakes_every_chunk_and_stitches(tmp_path):
    out = tmp_path / "shot.usdc"
    report = cli.run_json("bake", WIRE_SHOT, "-o", out, "--chunk", "16")
    assert len(report["clips"]) == 3 and report["frames"] == 48
    assert Usd.Stage.Open(str(out)).GetPrimAtPath("/Arm/Mesh").GetAttribute("points").Get(30) is not None


def test_stitch_refuses_missing_chunks_and_bad_indices(tmp_path):
    out = tmp_path / "shot.usdc"
    cli.run("bake", WIRE_SHOT, "-o", out, "--chunk", "10", "--chunk-index", "0")
    proc = cli.run("bake", WIRE_SHOT, "-o", out, "--chunk", "10", "--stitch", check=False)
    assert proc.returncode == 1 and "shot.chunk0001.usdc" in proc.stderr and not out.exists()
    proc = cli.run("bake", WIRE_SHOT, "-o", out, "--chunk", "10", "--chunk-index", "5", check=False)
    assert proc.returncode == 1 and "--chunk-index 5" in proc.stderr
