//! The prims UsdSkel deforms besides meshes and curvenets: other point-based prims (their points
//! are skinned) and boundable prims that are not point-based (moved rigidly, by a transform).

use super::StageReader;
use crate::error::UsdError;
use crate::tokens;
use curvenet_model::{PointBasedPrim, RigidPrim, SkeletonPrim, Unskinned};

impl StageReader {
    /// A BasisCurves, NurbsCurves, Points, ... prim, if UsdSkel skins it.
    pub(super) fn read_point_based(
        &self,
        path: &str,
        skeletons: &[SkeletonPrim],
        unskinned: &mut Vec<Unskinned>,
    ) -> Result<Option<PointBasedPrim>, UsdError> {
        // Unbound prims are not read further: their points may be anything UsdGeom allows.
        if !self.may_be_skinned(path)? {
            return Ok(None);
        }
        let points = self.points(path)?;
        let prim = self.prim(path)?;
        let binding = self.read_binding(&prim, points.len(), skeletons, unskinned)?;
        // UsdSkel deforms a prim with blend shapes even when it has no joint influences.
        let blend_shapes = self.read_blend_shapes(&prim, points.len(), skeletons)?;
        if binding.is_none() && blend_shapes.is_none() {
            return Ok(None);
        }
        Ok(Some(PointBasedPrim {
            path: path.to_string(),
            blend_shapes,
            points,
            points_animated: self.points_animated(path)?,
            binding,
        }))
    }

    /// A Sphere, Cube, ... prim, if UsdSkel moves it: its influences must then be constant.
    pub(super) fn read_rigid(
        &self,
        path: &str,
        skeletons: &[SkeletonPrim],
        unskinned: &mut Vec<Unskinned>,
    ) -> Result<Option<RigidPrim>, UsdError> {
        if !self.may_be_skinned(path)? {
            return Ok(None);
        }
        let prim = self.prim(path)?;
        let Some(binding) = self.read_binding(&prim, 1, skeletons, unskinned)? else {
            return Ok(None);
        };
        if !binding.influences.is_rigid() {
            unskinned.push(Unskinned {
                path: path.to_string(),
                reason: format!(
                    "{} is per point, but a {} has no points; UsdSkel needs constant influences",
                    tokens::JOINT_INDICES,
                    self.type_name(&prim)
                ),
            });
            return Ok(None);
        }
        Ok(Some(RigidPrim {
            path: path.to_string(),
            binding,
        }))
    }

    /// Whether a prim has influences of its own or sits under a SkelRoot, where it may inherit
    /// them: anything else UsdSkel never looks at.
    fn may_be_skinned(&self, path: &str) -> Result<bool, UsdError> {
        Ok(self.value(path, tokens::JOINT_INDICES, None)?.is_some()
            || self.unskinnable_place(path).is_none())
    }

    /// Whether `prim`'s topology is animated (its face or curve vertex counts or indices have
    /// more than one time sample): its points then do not correspond from one sample to the
    /// next, so no velocity can be derived from them.
    pub fn topology_varies(&self, prim: &str) -> Result<bool, UsdError> {
        for name in [
            tokens::FACE_VERTEX_COUNTS,
            tokens::FACE_VERTEX_INDICES,
            tokens::CURVE_VERTEX_COUNTS,
        ] {
            if self.sample_times(prim, name)?.len() > 1 {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
