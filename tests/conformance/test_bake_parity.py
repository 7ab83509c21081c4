"""Skinning parity: `curvenet bake` against usd-core's UsdSkel.BakeSkinning on the same stage."""

import pytest
from pxr import Usd, UsdSkel

import curvenet_cli as cli

STAGES = [cli.ASSETS / "CesiumMan.usdz", cli.ASSETS / "RiggedSimple.usdz", cli.SKIN_SHOT]


def pixar_bake(path):
    """The stage baked by UsdSkel into its session layer, leaving the files untouched."""
    stage = Usd.Stage.Open(str(path))
    stage.SetEditTarget(stage.GetSessionLayer())
    assert UsdSkel.BakeSkinning(stage.Traverse())
    return stage


@pytest.mark.parametrize("path", STAGES, ids=lambda p: p.name)
def test_points_match_usdskel_at_every_frame(path, tmp_path):
    out = tmp_path / "baked.usdc"
    cli.run("bake", path, "-o", out)
    ours = Usd.Stage.Open(str(out))
    theirs = pixar_bake(path)
    rest = Usd.Stage.Open(str(path))
    meshes = cli.meshes(rest)
    assert meshes, "the stage has meshes to compare"
    checked = 0
    for mesh in meshes:
        p = mesh.GetPath()
        tol = 1e-5 * cli.diagonal(cli.world_points(rest, p, Usd.TimeCode.Default()))
        for t in cli.frames(rest):
            err = cli.max_distance(cli.world_points(ours, p, t), cli.world_points(theirs, p, t))
            assert err <= tol, f"{p} at frame {t}: {err} > {tol}"
            checked += 1
    assert checked >= len(cli.frames(rest))


def test_skinned_points_actually_move(tmp_path):
    """Guards the parity test against comparing two unposed copies."""
    path = cli.ASSETS / "CesiumMan.usdz"
    out = tmp_path / "baked.usdc"
    cli.run("bake", path, "-o", out)
    stage = Usd.Stage.Open(str(out))
    mesh = cli.meshes(stage)[0].GetPath()
    first = cli.world_points(stage, mesh, 1)
    later = cli.world_points(stage, mesh, 24)
    assert cli.max_distance(first, later) > 1e-2 * cli.diagonal(first)
