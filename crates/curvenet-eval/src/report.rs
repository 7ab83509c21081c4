//! What a stage holds, in rigging terms: [`SceneReport`], the one description of a scene the
//! faces print — `curvenet info --json`, Python's `Stage.info` (and the lists it exposes).

use curvenet_model::{BlendShapes, Curvenet, Scene, SkelBinding};
use curvenet_usd::tokens::UsdToken;
use curvenet_usd::{StageReader, UsdError};
use serde::Serialize;
use std::path::Path;

/// A stage's meshes, the other prims UsdSkel skins (`pointBased`), moves as a whole (`rigid`)
/// or skips with a reason (`unskinned`), skeletons, animations, curvenets (every setting,
/// schema fallbacks included), adjustments and frame range. Serialises as `info --json` prints
/// it (camelCase keys); the faces print it through `serde_json::to_value`, so single-precision
/// numbers read as the doubles they are and keys come sorted, whichever face prints it.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SceneReport<'a> {
    pub stage: String,
    pub up_axis: &'a str,
    pub meters_per_unit: f64,
    pub time_codes_per_second: f64,
    pub frames_per_second: f64,
    /// The first and last frame a bake without a range evaluates.
    pub frame_range: Option<[f64; 2]>,
    pub meshes: Vec<MeshReport<'a>>,
    pub point_based: Vec<PointBasedReport<'a>>,
    pub rigid: Vec<RigidReport<'a>>,
    pub unskinned: Vec<UnskinnedReport<'a>>,
    pub skeletons: Vec<SkeletonReport<'a>>,
    pub animations: Vec<AnimationReport<'a>>,
    pub curvenets: Vec<CurvenetReport<'a>>,
    pub adjustments: Vec<AdjustmentReport<'a>>,
}

/// A prim's skin binding (every field `null` when not skinned).
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct BindingReport<'a> {
    pub skeleton: Option<&'a str>,
    pub influences_per_point: Option<usize>,
    pub rigid: Option<bool>,
    pub skinning_method: Option<&'static str>,
}

#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct MeshReport<'a> {
    pub path: &'a str,
    pub points: usize,
    pub faces: usize,
    pub subdivision_scheme: &'static str,
    pub blend_shapes: &'a [String],
    /// The curvenets that profile it, in stack order.
    pub curvenets: Vec<&'a str>,
    #[serde(flatten)]
    pub binding: BindingReport<'a>,
}

#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct PointBasedReport<'a> {
    pub path: &'a str,
    pub points: usize,
    pub blend_shapes: &'a [String],
    #[serde(flatten)]
    pub binding: BindingReport<'a>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RigidReport<'a> {
    pub path: &'a str,
    #[serde(flatten)]
    pub binding: BindingReport<'a>,
}

#[derive(Clone, Debug, Serialize)]
pub struct UnskinnedReport<'a> {
    pub path: &'a str,
    pub reason: &'a str,
}

#[derive(Clone, Debug, Serialize)]
pub struct SkeletonReport<'a> {
    pub path: &'a str,
    pub joints: usize,
    pub animation: Option<&'a str>,
}

#[derive(Clone, Debug, Serialize)]
pub struct AnimationReport<'a> {
    pub path: &'a str,
    pub joints: usize,
}

#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct CurvenetReport<'a> {
    pub path: &'a str,
    pub surface: Option<&'a str>,
    pub control_points: usize,
    pub splines: usize,
    pub knots: usize,
    pub knot_indices: Vec<u32>,
    pub knot_positions: Vec<[f32; 3]>,
    pub skeleton: Option<&'a str>,
    /// Every setting, schema fallbacks included.
    pub settings: &'a Curvenet,
}

#[derive(Clone, Debug, Serialize)]
pub struct AdjustmentReport<'a> {
    pub path: &'a str,
    pub curvenet: &'a str,
    pub knot: u32,
}

fn binding<'a>(scene: &'a Scene, b: Option<&SkelBinding>) -> BindingReport<'a> {
    BindingReport {
        skeleton: b.map(|b| scene.skeletons[b.skeleton].path.as_str()),
        influences_per_point: b.map(|b| b.influences.per_point()),
        rigid: b.map(|b| b.influences.is_rigid()),
        skinning_method: b.map(|b| b.method.token()),
    }
}

fn shape_names(shapes: Option<&BlendShapes>) -> &[String] {
    shapes.map_or(&[], |s| s.names.as_slice())
}

impl<'a> SceneReport<'a> {
    /// The report of `scene`, read from `reader` (for the frame range) on `stage`.
    pub fn new(
        stage: &Path,
        reader: &StageReader,
        scene: &'a Scene,
    ) -> Result<SceneReport<'a>, UsdError> {
        let frames = crate::default_frames(reader, scene)?;
        let path_of = |c: usize| scene.curvenets[c].path.as_str();
        Ok(SceneReport {
            stage: stage.display().to_string(),
            up_axis: &scene.up_axis,
            meters_per_unit: scene.meters_per_unit,
            time_codes_per_second: scene.time.time_codes_per_second,
            frames_per_second: scene.time.frames_per_second,
            frame_range: frames.first().map(|f| [*f, *frames.last().unwrap_or(f)]),
            meshes: scene
                .meshes
                .iter()
                .map(|m| MeshReport {
                    path: &m.path,
                    points: m.mesh.points.len(),
                    faces: m.mesh.num_faces(),
                    subdivision_scheme: m.subdivision.token(),
                    blend_shapes: shape_names(m.blend_shapes.as_ref()),
                    curvenets: scene
                        .curvenets_on(&m.path)
                        .iter()
                        .map(|&c| path_of(c))
                        .collect(),
                    binding: binding(scene, m.binding.as_ref()),
                })
                .collect(),
            point_based: scene
                .point_based
                .iter()
                .map(|p| PointBasedReport {
                    path: &p.path,
                    points: p.points.len(),
                    blend_shapes: shape_names(p.blend_shapes.as_ref()),
                    binding: binding(scene, p.binding.as_ref()),
                })
                .collect(),
            rigid: scene
                .rigid
                .iter()
                .map(|r| RigidReport {
                    path: &r.path,
                    binding: binding(scene, Some(&r.binding)),
                })
                .collect(),
            unskinned: scene
                .unskinned
                .iter()
                .map(|u| UnskinnedReport {
                    path: &u.path,
                    reason: &u.reason,
                })
                .collect(),
            skeletons: scene
                .skeletons
                .iter()
                .map(|s| SkeletonReport {
                    path: &s.path,
                    joints: s.skeleton.len(),
                    animation: s.animation.map(|a| scene.animations[a].path.as_str()),
                })
                .collect(),
            animations: scene
                .animations
                .iter()
                .map(|a| AnimationReport {
                    path: &a.path,
                    joints: a.joints.len(),
                })
                .collect(),
            curvenets: scene
                .curvenets
                .iter()
                .map(|c| {
                    let knots = c.curvenet.knots();
                    CurvenetReport {
                        path: &c.path,
                        surface: c.surface.as_deref(),
                        control_points: c.curvenet.points.len(),
                        splines: c.curvenet.splines.len(),
                        knots: knots.len(),
                        knot_positions: knots
                            .iter()
                            .map(|&k| c.curvenet.points[k as usize].to_array())
                            .collect(),
                        knot_indices: knots,
                        skeleton: c
                            .binding
                            .as_ref()
                            .map(|b| scene.skeletons[b.skeleton].path.as_str()),
                        settings: &c.curvenet,
                    }
                })
                .collect(),
            adjustments: scene
                .adjustments
                .iter()
                .map(|a| AdjustmentReport {
                    path: &a.path,
                    curvenet: path_of(a.curvenet),
                    knot: a.knot,
                })
                .collect(),
        })
    }
}
