//! The prims of a stage the evaluator works with.

use crate::curvenet::Curvenet;
use crate::{Influences, Skeleton};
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
    if frame_range_problem(start, end).is_some() {
        return Vec::new();
    }
    let n = (end - start).floor() as usize;
    (0..=n).map(|i| start + i as f64).collect()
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
    /// `skel:blendShapes` is authored: UsdSkel would apply blend shapes, which the evaluator
    /// does not do yet.
    pub has_blend_shapes: bool,
}

#[derive(Clone, Debug)]
pub struct NormalsPrimvar {
    /// The attribute's name, e.g. `primvars:normals`.
    pub name: String,
    pub values: Vec<Vec3>,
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
