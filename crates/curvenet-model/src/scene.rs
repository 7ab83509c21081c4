//! The prims of a stage the evaluator works with.

use crate::curvenet::Curvenet;
use crate::{BlendShapes, Influences, Skeleton};
use curvenet_geom::{PolyMesh, Scheme, SubdivMesh, Tags};
use glam::{DMat4, Vec3};
use serde::Serialize;

/// The stage's playback range and rate, in stage time codes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TimeRange {
    pub start: f64,
    pub end: f64,
    pub time_codes_per_second: f64,
    pub frames_per_second: f64,
}

impl TimeRange {
    /// Every whole frame from start to end inclusive (a single frame when start = end).
    pub fn frames(&self) -> Vec<f64> {
        frames_between(self.start, self.end)
    }
}

/// The most frames one bake evaluates: a guard against a stray `endTimeCode = 1e15`, far above
/// any shot (a million frames is 11 hours at 24 fps).
pub const MAX_FRAMES: usize = 1_000_000;

/// Why `start..=end` is not a range of frames to evaluate, if it is not.
pub fn frame_range_problem(start: f64, end: f64) -> Option<String> {
    if !(start.is_finite() && end.is_finite()) {
        return Some(format!(
            "startTimeCode {start} .. endTimeCode {end} is not a finite range"
        ));
    }
    if end < start {
        return Some(format!("endTimeCode {end} is before startTimeCode {start}"));
    }
    if end - start >= MAX_FRAMES as f64 {
        return Some(format!(
            "startTimeCode {start} .. endTimeCode {end} spans more than {MAX_FRAMES} frames"
        ));
    }
    None
}

/// Integer steps from `start` to `end` inclusive (empty for a range [`frame_range_problem`]
/// refuses).
pub fn frames_between(start: f64, end: f64) -> Vec<f64> {
    samples_between(start, end, 1.0)
}

/// Why `step` cannot sample `start..=end`, if it cannot: it must be a positive number, and the
/// range must hold no more than [`MAX_FRAMES`] samples.
pub fn sampling_problem(start: f64, end: f64, step: f64) -> Option<String> {
    if !(step.is_finite() && step > 0.0) {
        return Some(format!("step {step} is not a positive number"));
    }
    if let Some(problem) = frame_range_problem(start, end) {
        return Some(problem);
    }
    if (end - start) / step >= MAX_FRAMES as f64 {
        return Some(format!(
            "step {step} samples {start} .. {end} more than {MAX_FRAMES} times"
        ));
    }
    None
}

/// `start`, `start + step`, … up to `end` inclusive (a step landing within a millionth of a step
/// of `end` counts as landing on it): 0.25 gives four samples per time code, as renderers need
/// for motion blur. Empty for what [`frame_range_problem`] or [`sampling_problem`] refuses.
pub fn samples_between(start: f64, end: f64, step: f64) -> Vec<f64> {
    if frame_range_problem(start, end).is_some() || sampling_problem(start, end, step).is_some() {
        return Vec::new();
    }
    // Multiplied, not accumulated: sample k is exact to one rounding.
    let n = ((end - start) / step + 1e-6).floor() as usize;
    (0..=n).map(|k| start + k as f64 * step).collect()
}

impl MeshPrim {
    /// The mesh as a subdivision surface description.
    pub fn subdiv_mesh(&self) -> SubdivMesh {
        SubdivMesh {
            mesh: self.mesh.clone(),
            scheme: self.subdivision,
            tags: self.subdiv_tags.clone(),
        }
    }
}

/// How a skinned prim is bound to its skeleton.
#[derive(Clone, Debug)]
pub struct SkelBinding {
    /// Index into [`Scene::skeletons`].
    pub skeleton: usize,
    pub influences: Influences,
    pub geom_bind: DMat4,
    /// `primvars:skel:skinningMethod`.
    pub method: SkinningMethod,
    /// The skeleton joints the prim's `skel:joints` names, in its order, when it names any:
    /// UsdSkel skins such a prim with these joints' transforms only.
    pub joints: Option<Vec<usize>>,
}

/// How joint transforms are blended (`primvars:skel:skinningMethod`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SkinningMethod {
    /// Linear blend skinning, UsdSkel's default.
    #[default]
    ClassicLinear,
    /// Dual-quaternion skinning, with scale and shear blended linearly first.
    DualQuaternion,
}

#[derive(Clone, Debug)]
pub struct MeshPrim {
    pub path: String,
    pub mesh: PolyMesh,
    /// `subdivisionScheme`.
    pub subdivision: Scheme,
    /// `interpolateBoundary`, `triangleSubdivisionRule`, creases and corners: what besides the
    /// scheme shapes the limit surface.
    pub subdiv_tags: Tags,
    /// `primvars:normals` (or `normals`) with vertex interpolation, when authored.
    pub normals: Option<NormalsPrimvar>,
    /// `orientation = "leftHanded"`: faces wind clockwise, so normals computed from the winding
    /// point the other way.
    pub left_handed: bool,
    pub binding: Option<SkelBinding>,
    /// `points` has time samples: the mesh is skinned (and deformed) from its points at each
    /// time, `mesh.points` holding the earliest sample.
    pub points_animated: bool,
    /// The blend shapes UsdSkel applies to the rest points (and normals) before skinning.
    pub blend_shapes: Option<BlendShapes>,
}

#[derive(Clone, Debug)]
pub struct NormalsPrimvar {
    /// The attribute's name, e.g. `primvars:normals`.
    pub name: String,
    pub values: Vec<Vec3>,
    /// One normal per face-vertex (`faceVarying`, in `faceVertexIndices` order) rather than one
    /// per point.
    pub face_varying: bool,
}

#[derive(Clone, Debug)]
pub struct SkeletonPrim {
    pub path: String,
    pub skeleton: Skeleton,
    /// Index into [`Scene::animations`] of the skeleton's `skel:animationSource`.
    pub animation: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct AnimationPrim {
    pub path: String,
    pub joints: Vec<String>,
    /// `blendShapes`: the names of the shapes its `blendShapeWeights` drive.
    pub blend_shapes: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct CurvenetPrim {
    pub path: String,
    pub curvenet: Curvenet,
    /// Path of the mesh named by `curvenet:surface`.
    pub surface: Option<String>,
    pub binding: Option<SkelBinding>,
}

/// An animator's control on one knot (`CurvenetAdjustment`): its transform, applied in the
/// knot's frame, moves the knot and carries the knot's tangent handles along.
#[derive(Clone, Debug)]
pub struct AdjustmentPrim {
    pub path: String,
    /// Index into [`Scene::curvenets`].
    pub curvenet: usize,
    /// The adjusted knot: an index into the curvenet's control points.
    pub knot: u32,
}

/// Everything the evaluator reads from a stage, bound once.
#[derive(Clone, Debug)]
pub struct Scene {
    pub source: String,
    pub time: TimeRange,
    pub up_axis: String,
    pub meters_per_unit: f64,
    pub meshes: Vec<MeshPrim>,
    pub skeletons: Vec<SkeletonPrim>,
    pub animations: Vec<AnimationPrim>,
    pub curvenets: Vec<CurvenetPrim>,
    pub adjustments: Vec<AdjustmentPrim>,
    /// Other point-based prims UsdSkel skins.
    pub point_based: Vec<PointBasedPrim>,
    /// Prims UsdSkel moves rigidly, by their transform.
    pub rigid: Vec<RigidPrim>,
    /// Prims with joint influences that UsdSkel does not skin: left at rest, with a warning.
    pub unskinned: Vec<Unskinned>,
}

/// A point-based prim besides meshes and curvenets (BasisCurves, NurbsCurves, Points, ...) that
/// UsdSkel skins: its points follow its binding.
#[derive(Clone, Debug)]
pub struct PointBasedPrim {
    pub path: String,
    /// The rest points, in the prim's space (the earliest sample when they are animated).
    pub points: Vec<Vec3>,
    /// `points` has time samples: UsdSkel skins the points at each time.
    pub points_animated: bool,
    /// The blend shapes UsdSkel applies to the rest points before skinning, as on a mesh.
    pub blend_shapes: Option<BlendShapes>,
    /// `None`: blend shapes alone deform it (it has no joint influences).
    pub binding: Option<SkelBinding>,
}

/// A prim UsdSkel moves as a whole: a boundable prim that is not point-based (Sphere, Cube, ...)
/// with constant influences. A bake writes its transform.
#[derive(Clone, Debug)]
pub struct RigidPrim {
    pub path: String,
    pub binding: SkelBinding,
}

/// A prim with joint influences that UsdSkel leaves alone, and why (one clause, e.g. "it is not
/// under a SkelRoot").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unskinned {
    pub path: String,
    pub reason: String,
}

impl Scene {
    /// The curvenets that deform `mesh`, in evaluation order: `curvenet:order`, then prim path.
    pub fn curvenets_on(&self, mesh: &str) -> Vec<usize> {
        let mut on: Vec<usize> = (0..self.curvenets.len())
            .filter(|&c| self.curvenets[c].surface.as_deref() == Some(mesh))
            .collect();
        on.sort_by(|&a, &b| {
            let (a, b) = (&self.curvenets[a], &self.curvenets[b]);
            (a.curvenet.order, &a.path).cmp(&(b.curvenet.order, &b.path))
        });
        on
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_frame_samples_land_on_every_step_and_the_end() {
        assert_eq!(
            samples_between(1.0, 2.0, 0.25),
            vec![1.0, 1.25, 1.5, 1.75, 2.0]
        );
        // 0.1 is not exact in binary; the end is still sampled once.
        let tenths = samples_between(0.0, 1.0, 0.1);
        assert_eq!(tenths.len(), 11);
        assert!((tenths[10] - 1.0).abs() < 1e-12);
        assert_eq!(samples_between(0.0, 1.0, 0.4), vec![0.0, 0.4, 0.8]);
        assert!(samples_between(0.0, 1.0, 0.0).is_empty());
        assert!(sampling_problem(0.0, 1.0, -1.0).is_some());
        assert!(
            sampling_problem(0.0, 1.0e5, 1e-3).is_some(),
            "a hundred million samples"
        );
    }

    #[test]
    fn frame_lists_are_inclusive() {
        assert_eq!(frames_between(1.0, 4.0), vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(frames_between(2.0, 2.0), vec![2.0]);
        assert!(frames_between(3.0, 2.0).is_empty());
        assert!(frames_between(f64::NAN, 2.0).is_empty());
        assert!(frames_between(0.0, 1e15).is_empty());
        assert!(frame_range_problem(0.0, 1e15).is_some_and(|m| m.contains("endTimeCode")));
        assert!(frame_range_problem(5.0, 1.0).is_some_and(|m| m.contains("before")));
    }
}
