"""Composed time: what `curvenet` reads through layer offsets, scales and timeCodesPerSecond must
equal what usd-core's Usd.Stage resolves — sample times, interpolated values, and the skinning bake
that depends on both."""

import pytest
from pxr import Gf, Sdf, Usd, UsdSkel, Vt

import curvenet_cli as cli
from test_bake_parity import pixar_bake

ARM = cli.EXAMPLE_SHOT.parent
QUERY_TIMES = [-3.0, 0.0, 1.0, 2.5, 7.25, 10.0, 13.0, 20.0, 33.5, 40.0, 100.0]


def write_animated_layer(path, tcps=24.0):
    """A layer with /Thing: a double, a float3[] and a quatf[] sampled at 0, 10 and 20."""
    layer = Sdf.Layer.CreateNew(str(path))
    layer.timeCodesPerSecond = tcps
    stage = Usd.Stage.Open(layer)
    prim = stage.DefinePrim("/Thing", "Xform")
    d = prim.CreateAttribute("d", Sdf.ValueTypeNames.Double)
    v = prim.CreateAttribute("v", Sdf.ValueTypeNames.Float3Array)
    q = prim.CreateAttribute("q", Sdf.ValueTypeNames.QuatfArray)
    for i, t in enumerate((0.0, 10.0, 20.0)):
        d.Set(1.5 * i * i, t)
        v.Set(Vt.Vec3fArray([Gf.Vec3f(i, 2 * i, -i), Gf.Vec3f(0.5, i, 3)]), t)
        rot = Gf.Rotation(Gf.Vec3d(0.3, 1, 0.2).GetNormalized(), 70 * i).GetQuat()
        q.Set(Vt.QuatfArray([Gf.Quatf(rot), Gf.Quatf(1, 0, 0, 0)]), t)
    layer.Save()
    return layer


def sublayer_stage(tmp_path, offset, scale, inner_tcps=24.0):
    write_animated_layer(tmp_path / "inner.usda", inner_tcps)
    root = Sdf.Layer.CreateNew(str(tmp_path / "root.usda"))
    root.timeCodesPerSecond = 24.0
    root.subLayerPaths.append("inner.usda")
    root.subLayerOffsets[0] = Sdf.LayerOffset(offset, scale)
    root.Save()
    return tmp_path / "root.usda"


def reference_stage(tmp_path, offset, scale, inner_tcps=24.0):
    write_animated_layer(tmp_path / "inner.usda", inner_tcps)
    root = Sdf.Layer.CreateNew(str(tmp_path / "root.usda"))
    root.timeCodesPerSecond = 24.0
    stage = Usd.Stage.Open(root)
    holder = stage.DefinePrim("/Holder", "Xform")
    holder.GetReferences().AddReference("inner.usda", "/Thing", Sdf.LayerOffset(offset, scale))
    root.Save()
    return tmp_path / "root.usda", "/Holder"


def as_json(value):
    if isinstance(value, (float, int)):
        return float(value)
    if isinstance(value, Vt.QuatfArray):
        return [[q.GetReal(), *q.GetImaginary()] for q in value]
    return [list(x) for x in value]


def assert_close(ours, theirs, tol=1e-5):
    if isinstance(theirs, float):
        assert abs(ours - theirs) <= tol * max(1.0, abs(theirs)), (ours, theirs)
        return
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs):
        if len(b) == 4 and a[0] * b[0] + sum(x * y for x, y in zip(a[1:], b[1:])) < 0:
            b = [-x for x in b]  # q and -q are one rotation
        assert all(abs(x - y) <= tol for x, y in zip(a, b)), (a, b)


def compare(path, prim_path):
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath(prim_path)
    for name in ("d", "v", "q"):
        report = cli.run_json("value", path, f"{prim_path}.{name}",
                              "--times", ",".join(map(str, QUERY_TIMES)))
        attr = prim.GetAttribute(name)
        assert report["timeSamples"] == pytest.approx(attr.GetTimeSamples())
        for t, ours in zip(QUERY_TIMES, report["values"]):
            assert_close(ours, as_json(attr.Get(t)))


@pytest.mark.parametrize("offset,scale", [(5.0, 2.0), (-3.0, 0.5), (0.0, 1.0)])
def test_sublayer_offset_and_scale(tmp_path, offset, scale):
    compare(sublayer_stage(tmp_path, offset, scale), "/Thing")


@pytest.mark.parametrize("offset,scale", [(3.0, 0.5), (12.0, 1.0)])
def test_reference_with_offset(tmp_path, offset, scale):
    path, prim = reference_stage(tmp_path, offset, scale)
    compare(path, prim)


def test_sublayer_with_other_time_codes_per_second(tmp_path):
    compare(sublayer_stage(tmp_path, 2.0, 1.0, inner_tcps=48.0), "/Thing")


def test_reference_with_other_time_codes_per_second(tmp_path):
    path, prim = reference_stage(tmp_path, 4.0, 1.0, inner_tcps=12.0)
    compare(path, prim)


def write_retimed_shot(tmp_path, how):
    """The arm shot with its animation arriving retimed: through a sublayer offset/scale, through a
    sublayer at another timeCodesPerSecond, or through a reference with an offset."""
    anim = Sdf.Layer.FindOrOpen(str(ARM / "anim.usda"))
    shot = Sdf.Layer.CreateNew(str(tmp_path / "shot.usda"))
    shot.startTimeCode, shot.endTimeCode, shot.timeCodesPerSecond = 1, 48, 24
    if how == "reference":
        # The animation prim comes in by reference; the skeleton's animationSource points at it.
        Sdf.Layer.FindOrOpen(str(ARM / "anim.usda"))
        local = Sdf.Layer.CreateNew(str(tmp_path / "anim_ref.usda"))
        Sdf.CopySpec(anim, "/Arm/Anim", local, "/Anim")
        local.Save()
        shot.subLayerPaths = [str(ARM / "rig.usda"), str(ARM / "model.usda")]
        stage = Usd.Stage.Open(shot)
        holder = stage.DefinePrim("/Arm/Anim")
        holder.GetReferences().AddReference("anim_ref.usda", "/Anim", Sdf.LayerOffset(6, 0.75))
        skel = stage.OverridePrim("/Arm/Skel")
        UsdSkel.BindingAPI.Apply(skel).CreateAnimationSourceRel().SetTargets([Sdf.Path("/Arm/Anim")])
    else:
        src = ARM / "anim.usda"
        if how == "tcps":
            copy = Sdf.Layer.CreateNew(str(tmp_path / "anim48.usda"))
            copy.TransferContent(anim)
            copy.timeCodesPerSecond = 48
            copy.Save()
            src = tmp_path / "anim48.usda"
        shot.subLayerPaths = [str(src), str(ARM / "rig.usda"), str(ARM / "model.usda")]
        if how == "offset":
            shot.subLayerOffsets[0] = Sdf.LayerOffset(-4, 1.5)
    # Skinning alone (the rig's profile curvenet switched off), which is what UsdSkel computes.
    stage = Usd.Stage.Open(shot)
    stage.OverridePrim("/Arm/ElbowNet").CreateAttribute("curvenet:envelope", Sdf.ValueTypeNames.Float).Set(0.0)
    shot.Save()
    return tmp_path / "shot.usda"


@pytest.mark.parametrize("how", ["offset", "tcps", "reference"])
def test_bake_through_retimed_animation_matches_usdskel(tmp_path, how):
    path = write_retimed_shot(tmp_path, how)
    out = tmp_path / "baked.usdc"
    cli.run("bake", path, "-o", out)
    ours, theirs = Usd.Stage.Open(str(out)), pixar_bake(path)
    mesh = "/Arm/Mesh"
    tol = 1e-5 * cli.diagonal(cli.world_points(theirs, mesh, Usd.TimeCode.Default()))
    for t in cli.frames(ours):
        err = cli.max_distance(cli.world_points(ours, mesh, t), cli.world_points(theirs, mesh, t))
        assert err <= tol, f"frame {t}: {err}"
