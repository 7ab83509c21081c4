//! Writing a baked layer: it sublayers the input (by relative path) and carries `over` specs with
//! `points` (and `extent`, and per-point normals where the input has them, and `velocities` and
//! `accelerations` when asked for) sampled at every baked frame, or for prims UsdSkel moves as a whole, `xformOp:transform`. The skinning that produced
//! the points is switched off in the baked layer (SkelRoots retyped `Xform` as
//! `UsdSkel.BakeSkinning` does, and per prim no skeleton bound, influences blocked), so a
//! UsdSkel-aware consumer does not deform the prims a second time.
//!
//! Time-sample maps are written whole, once per attribute ([`crate::layer::Attribute::set_samples`]).
//! The output is written to a temporary file beside the destination and renamed into place, so a
//! failed or interrupted bake never leaves a partial file under the final name.

use crate::error::UsdError;
use crate::layer::{LayerFile, LayerHeader, Specs};
use crate::tokens::{
    self, ACCELERATIONS, EXTENT, JOINT_INDICES, JOINT_WEIGHTS, POINTS, SKEL_SKELETON, VELOCITIES,
    XFORM_OP_ORDER, XFORM_OP_TRANSFORM,
};
use crate::value::to_gf_vec3f;
use curvenet_geom::xform::to_usd_rows;
use curvenet_geom::Aabb;
use glam::{DMat4, Vec3};
use openusd::sdf::{AuthoringError, Value};
use openusd::tf::Token;
use std::path::{Path, PathBuf};

/// One prim's baked samples: its points, or, for a prim UsdSkel moves as a whole, its
/// transform.
#[derive(Clone, Debug, Default)]
pub struct BakedPrim {
    pub path: String,
    /// Points per frame, in the prim's local space, in frame order.
    pub points: Vec<Vec<Vec3>>,
    /// The box of each frame's `points`, written as its `extent` (one per frame of `points`).
    pub extents: Vec<Aabb>,
    /// The prim's local transform per frame, written as its only xformOp
    /// (`xformOp:transform`), as `UsdSkel.BakeSkinning` writes rigidly bound prims. Points and
    /// transforms are not both baked for one prim.
    pub transforms: Vec<DMat4>,
    /// The normals attribute to rewrite (e.g. `primvars:normals`) and its samples per frame.
    pub normals: Option<(String, Vec<Vec<Vec3>>)>,
    /// UsdGeom `velocities` (units per second) per frame, for renderers' motion blur: `Some`
    /// when the bake writes them for this prim (empty in a layer without samples, where the
    /// clip manifest still declares them).
    pub velocities: Option<Vec<Vec<Vec3>>>,
    /// UsdGeom `accelerations` (units per second squared) per frame, as `velocities`.
    pub accelerations: Option<Vec<Vec<Vec3>>>,
    /// Whether the input skins this prim (its binding is then blocked in the baked layer).
    pub was_skinned: bool,
}

/// Everything a baked layer holds besides the samples' values.
#[derive(Clone, Debug)]
pub struct BakeLayer {
    /// The stage that was baked; sublayered by a path relative to the output.
    pub source: PathBuf,
    pub frames: Vec<f64>,
    pub time_codes_per_second: f64,
    pub frames_per_second: f64,
    /// Stage metadata copied from the source's root layer, so the baked stage reads the same.
    pub up_axis: Option<String>,
    pub meters_per_unit: Option<f64>,
    pub default_prim: Option<String>,
    pub meshes: Vec<BakedPrim>,
    /// The SkelRoots above the baked prims: retyped `Xform` in the baked layer.
    pub skel_roots: Vec<BakedRoot>,
}

/// A SkelRoot above baked prims, and its `extentsHint` per frame over the baked prims (empty
/// where the layer carries no samples, as a stitching layer).
#[derive(Clone, Debug, Default)]
pub struct BakedRoot {
    pub path: String,
    /// `[min, max]` per purpose, per frame (see [`crate::StageReader::extents_hint`]).
    pub extents_hints: Vec<Vec<Vec3>>,
}

/// The skinning influences a bake blocks, with their types.
const SKEL_PRIMVARS: [(&str, &str); 2] = [(JOINT_INDICES, "int[]"), (JOINT_WEIGHTS, "float[]")];

/// How a baked layer carries its samples.
#[derive(Clone, Copy, Debug)]
pub enum BakeOutput<'a> {
    /// One layer over the input holding every sample.
    Single,
    /// One chunk of a farm bake: a value clip holding only its frames' samples (no sublayer,
    /// no other opinion).
    Clip,
    /// The layer that stitches the clips: the input sublayered, skinning switched off, and
    /// value-clip metadata on every baked prim, but no samples of its own. `clips` lists each
    /// clip's first frame and asset path (relative to this layer); `manifest` is the asset path of
    /// the layer declaring the clip-varying attributes.
    Stitch {
        clips: &'a [(f64, String)],
        manifest: &'a str,
    },
}

/// Writes `bake` to `out` (.usda or .usdc, chosen by extension), atomically. Takes the samples
/// by value: their buffers become the layer's values without a copy.
pub fn write_bake(out: &Path, bake: BakeLayer) -> Result<(), UsdError> {
    write_bake_as(out, bake, BakeOutput::Single)
}

/// Writes `bake` to `out` in the given form (see [`BakeOutput`]), atomically.
pub fn write_bake_as(
    out: &Path,
    mut bake: BakeLayer,
    output: BakeOutput<'_>,
) -> Result<(), UsdError> {
    let sublayer = crate::layer::sublayer_path(&bake.source, out)?;
    let meshes = std::mem::take(&mut bake.meshes);
    let header = header(&bake, &sublayer, output);
    let mut layer = LayerFile::create(out);
    layer.edit("cannot build the baked layer", |s| {
        s.header(&header)?;
        for root in std::mem::take(&mut bake.skel_roots) {
            write_root(s, root, &bake.frames, output)?;
        }
        for mesh in meshes {
            s.over(&mesh.path)?;
            match output {
                BakeOutput::Single => {
                    switch_off_skinning(s, &mesh)?;
                    write_op_order(s, &mesh)?;
                    write_samples(s, mesh, &bake.frames)?;
                }
                BakeOutput::Clip => write_samples(s, mesh, &bake.frames)?,
                BakeOutput::Stitch { clips, manifest } => {
                    switch_off_skinning(s, &mesh)?;
                    write_op_order(s, &mesh)?;
                    write_clip_set(s, &mesh.path, &bake.frames, clips, manifest)?;
                }
            }
        }
        Ok(())
    })?;
    layer.save()
}

/// Makes a SkelRoot an `Xform` in the baked layer, as `UsdSkel.BakeSkinning` does: nothing below
/// it is skinned again, and bounds are the baked prims' own. A SkelRoot's bound is otherwise
/// UsdSkel's estimate from the skeleton and the prims it skins, and with their skinning switched
/// off it shrank to the bones (`UsdGeom.BBoxCache` does not look below a SkelRoot). Its
/// `extentsHint` is sampled afresh over the baked prims (BakeSkinning leaves the unbaked
/// character's, which a consumer that culls by hints would trust): in the layer, in each clip,
/// or from the clips through the stitching layer.
fn write_root(
    s: &mut Specs<'_, '_>,
    root: BakedRoot,
    frames: &[f64],
    output: BakeOutput<'_>,
) -> Result<(), AuthoringError> {
    let hint = |s: &mut Specs<'_, '_>, root: BakedRoot| -> Result<(), AuthoringError> {
        let values = root
            .extents_hints
            .into_iter()
            .map(|h| Value::Vec3fVec(h.into_iter().map(to_gf_vec3f).collect()));
        s.attribute(&root.path, tokens::EXTENTS_HINT, "float3[]")?
            .set_samples(samples(frames, values));
        Ok(())
    };
    match output {
        BakeOutput::Single => {
            s.define(&root.path, tokens::XFORM)?;
            hint(s, root)
        }
        BakeOutput::Clip => {
            s.over(&root.path)?;
            hint(s, root)
        }
        BakeOutput::Stitch { clips, manifest } => {
            s.define(&root.path, tokens::XFORM)?;
            write_clip_set(s, &root.path, frames, clips, manifest)
        }
    }
}

/// The baked layer's metadata: the source sublayered (except in a clip, which holds only
/// samples), the frame range and rates, and the source's stage metadata, so the baked stage
/// reads the same.
fn header(bake: &BakeLayer, sublayer: &str, output: BakeOutput<'_>) -> LayerHeader {
    LayerHeader {
        sublayers: match output {
            BakeOutput::Clip => Vec::new(),
            _ => vec![sublayer.to_string()],
        },
        time_codes: bake
            .frames
            .first()
            .zip(bake.frames.last())
            .map(|(a, b)| (*a, *b)),
        time_codes_per_second: Some(bake.time_codes_per_second),
        frames_per_second: Some(bake.frames_per_second),
        up_axis: bake.up_axis.clone(),
        meters_per_unit: bake.meters_per_unit,
        documentation: Some(format!(
            "Baked by curvenet {} from {sublayer}",
            env!("CARGO_PKG_VERSION")
        )),
        default_prim: bake.default_prim.clone(),
    }
}

/// The attributes a bake varies over time, as (name, type).
fn varying(mesh: &BakedPrim) -> Vec<(String, &'static str)> {
    if mesh.is_transform() {
        return vec![(XFORM_OP_TRANSFORM.to_string(), "matrix4d")];
    }
    let mut v = vec![
        (POINTS.to_string(), "point3f[]"),
        (EXTENT.to_string(), "float3[]"),
    ];
    if let Some((name, _)) = &mesh.normals {
        v.push((name.clone(), "normal3f[]"));
    }
    if mesh.velocities.is_some() {
        v.push((VELOCITIES.to_string(), "vector3f[]"));
    }
    if mesh.accelerations.is_some() {
        v.push((ACCELERATIONS.to_string(), "vector3f[]"));
    }
    v
}

/// Writes the clip manifest: every clip-varying attribute declared, with no value — what tells
/// USD which attributes to look up in the clips.
pub fn write_clip_manifest(out: &Path, bake: &BakeLayer) -> Result<(), UsdError> {
    crate::write::check_output(out)?;
    let mut layer = LayerFile::create(out);
    layer.edit("cannot build the clip manifest", |s| {
        for mesh in &bake.meshes {
            s.over(&mesh.path)?;
            for (name, ty) in varying(mesh) {
                s.attribute(&mesh.path, &name, ty)?;
            }
        }
        for root in &bake.skel_roots {
            s.over(&root.path)?;
            s.attribute(&root.path, tokens::EXTENTS_HINT, "float3[]")?;
        }
        Ok(())
    })?;
    layer.save()
}

/// Points `path`'s clip-varying attributes at the clips.
fn write_clip_set(
    s: &mut Specs<'_, '_>,
    path: &str,
    frames: &[f64],
    clips: &[(f64, String)],
    manifest: &str,
) -> Result<(), AuthoringError> {
    use openusd::gf;
    use openusd::sdf::AssetPath;
    let (Some(&first), Some(&last)) = (frames.first(), frames.last()) else {
        return Ok(());
    };
    let set: std::collections::HashMap<String, Value> = [
        (
            "assetPaths".to_string(),
            Value::AssetPathVec(
                clips
                    .iter()
                    .map(|(_, p)| AssetPath::new(p.as_str()))
                    .collect(),
            ),
        ),
        ("primPath".to_string(), Value::String(path.to_string())),
        (
            "active".to_string(),
            Value::Vec2dVec(
                clips
                    .iter()
                    .enumerate()
                    .map(|(i, (t, _))| gf::vec2d(*t, i as f64))
                    .collect(),
            ),
        ),
        // Clip time = stage time: each clip holds its frames at their own time codes.
        (
            "times".to_string(),
            Value::Vec2dVec(vec![gf::vec2d(first, first), gf::vec2d(last, last)]),
        ),
        (
            "manifestAssetPath".to_string(),
            Value::AssetPath(AssetPath::new(manifest)),
        ),
    ]
    .into_iter()
    .collect();
    s.set_prim_field(
        path,
        "clips",
        Value::Dictionary(
            [("default".to_string(), Value::Dictionary(set))]
                .into_iter()
                .collect(),
        ),
    )
}

fn samples(frames: &[f64], values: impl Iterator<Item = Value>) -> Vec<(f64, Value)> {
    frames.iter().copied().zip(values).collect()
}

/// Reinterprets glam points as USD's `GfVec3f` in place: both are three packed `f32`s.
fn into_usd_points(points: Vec<Vec3>) -> Value {
    Value::Vec3fVec(bytemuck::allocation::cast_vec::<Vec3, openusd::gf::Vec3f>(
        points,
    ))
}

impl BakedPrim {
    fn is_transform(&self) -> bool {
        !self.transforms.is_empty()
    }
}

/// A transform-baked prim's op order: its baked transform replaces every xformOp it had.
fn write_op_order(s: &mut Specs<'_, '_>, prim: &BakedPrim) -> Result<(), AuthoringError> {
    if prim.is_transform() {
        s.uniform(&prim.path, XFORM_OP_ORDER, "token[]")?
            .set_default(Value::TokenVec(vec![Token::from(XFORM_OP_TRANSFORM)]))?;
    }
    Ok(())
}

fn write_samples(
    s: &mut Specs<'_, '_>,
    mesh: BakedPrim,
    frames: &[f64],
) -> Result<(), AuthoringError> {
    if mesh.is_transform() {
        let matrices = mesh
            .transforms
            .iter()
            .map(|m| Value::Matrix4d(openusd::gf::Matrix4d(to_usd_rows(m))));
        s.attribute(&mesh.path, XFORM_OP_TRANSFORM, "matrix4d")?
            .set_samples(samples(frames, matrices));
        return Ok(());
    }
    let extents: Vec<Value> = mesh
        .extents
        .iter()
        .map(|b| Value::Vec3fVec(b.to_extent().iter().copied().map(to_gf_vec3f).collect()))
        .collect();
    s.attribute(&mesh.path, EXTENT, "float3[]")?
        .set_samples(samples(frames, extents.into_iter()));
    s.attribute(&mesh.path, POINTS, "point3f[]")?
        .set_samples(samples(
            frames,
            mesh.points.into_iter().map(into_usd_points),
        ));
    if let Some((name, normals)) = mesh.normals {
        s.attribute(&mesh.path, &name, "normal3f[]")?
            .set_samples(samples(frames, normals.into_iter().map(into_usd_points)));
    }
    for (name, values) in [
        (VELOCITIES, mesh.velocities),
        (ACCELERATIONS, mesh.accelerations),
    ] {
        if let Some(values) = values {
            s.attribute(&mesh.path, name, "vector3f[]")?
                .set_samples(samples(frames, values.into_iter().map(into_usd_points)));
        }
    }
    Ok(())
}

/// Switches skinning off for consumers of the baked layer: bind no skeleton and block the
/// influences. SkelBindingAPI stays applied, because Pixar's validators flag the remaining
/// binding properties (geomBindTransform, …) on a prim without it.
fn switch_off_skinning(s: &mut Specs<'_, '_>, mesh: &BakedPrim) -> Result<(), AuthoringError> {
    if mesh.was_skinned {
        s.set_targets(&mesh.path, SKEL_SKELETON, &[])?;
        for (name, ty) in SKEL_PRIMVARS {
            s.attribute(&mesh.path, name, ty)?.block()?;
        }
    }
    Ok(())
}
