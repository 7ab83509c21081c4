//! The prims UsdSkel deforms besides meshes and curvenets: other point-based prims, skinned like
//! a mesh's points, and prims moved as a whole (a bake writes their transform, as
//! `UsdSkel.BakeSkinning` does).

use super::{skinning, Evaluator, Moved};
use crate::pose::SkelPose;
use crate::EvalError;
use curvenet_model::SkelBinding;
use curvenet_usd::UsdError;
use glam::{DMat4, Vec3};

impl Evaluator {
    /// The prims a bake moves by their transform, in a stable order: meshes bound rigidly that
    /// neither blend shapes nor curvenets deform, then the other rigid prims.
    pub fn moved(&self) -> Vec<Moved> {
        let meshes = (0..self.scene.meshes.len())
            .filter(|&m| {
                let mesh = &self.scene.meshes[m];
                mesh.binding
                    .as_ref()
                    .is_some_and(|b| b.influences.is_rigid())
                    && mesh.blend_shapes.is_none()
                    && !mesh.points_animated
                    && self.deformers_on(m).is_empty()
            })
            .map(Moved::Mesh);
        meshes
            .chain((0..self.scene.rigid.len()).map(Moved::Rigid))
            .collect()
    }

    /// The prim's path and binding (`moved` lists only bound prims).
    fn moved_prim(&self, moved: Moved) -> Option<(&str, &SkelBinding)> {
        match moved {
            Moved::Mesh(m) => {
                let mesh = &self.scene.meshes[m];
                mesh.binding.as_ref().map(|b| (mesh.path.as_str(), b))
            }
            Moved::Rigid(r) => Some((&self.scene.rigid[r].path, &self.scene.rigid[r].binding)),
        }
    }

    /// The local transform UsdSkel gives a rigidly bound prim at `time`: its skinned transform
    /// (skeleton space) taken to world space by the skeleton, then into its parent's space.
    pub(super) fn transform_at(
        &mut self,
        moved: Moved,
        poses: &mut [Option<SkelPose>],
        time: f64,
    ) -> Result<DMat4, UsdError> {
        let file = self.reader.file().to_path_buf();
        let unbound = || UsdError::file(&file, "internal: a moved prim is unbound");
        let (path, binding) = self.moved_prim(moved).ok_or_else(unbound)?;
        let (path, skeleton) = (path.to_string(), binding.skeleton);
        let parent_to_world = match path.rsplit_once('/') {
            Some(("", _)) | None => DMat4::IDENTITY,
            Some((parent, _)) => self.reader.local_to_world(parent, time)?,
        };
        self.skeleton_pose(poses, skeleton, time)?;
        let (pose, (_, binding)) = match (&poses[skeleton], self.moved_prim(moved)) {
            (Some(pose), Some(prim)) => (pose, prim),
            _ => return Err(unbound()),
        };
        let skinned = skinning::skin_transform(binding, pose);
        Ok(parent_to_world.inverse() * pose.to_world * skinned)
    }

    /// A BasisCurves, Points, ... prim's points at `time`, skinned by its binding.
    pub(super) fn deform_point_based(
        &mut self,
        i: usize,
        poses: &mut [Option<SkelPose>],
        time: f64,
    ) -> Result<Vec<Vec3>, EvalError> {
        let path = self.scene.point_based[i].path.clone();
        let animated = match self.scene.point_based[i].points_animated {
            true => Some(self.reader.points_at(&path, time)?),
            false => None,
        };
        // Blend shapes act on the rest shape, before skinning, as on a mesh.
        let shaped = self.blend_shaped_points(i, time, animated.as_deref())?;
        // Without joint influences the blend shapes are all there is.
        let Some(skeleton) = self.scene.point_based[i]
            .binding
            .as_ref()
            .map(|b| b.skeleton)
        else {
            let prim = &self.scene.point_based[i];
            return Ok(shaped.or(animated).unwrap_or_else(|| prim.points.clone()));
        };
        let to_world = self.reader.local_to_world(&path, time)?;
        self.skeleton_pose(poses, skeleton, time)?;
        let prim = &self.scene.point_based[i];
        let rest = shaped
            .as_deref()
            .or(animated.as_deref())
            .unwrap_or(&prim.points);
        let (Some(binding), Some(pose)) = (&prim.binding, &poses[skeleton]) else {
            return Err(UsdError::prim(self.reader.file(), &path, "no skeleton pose").into());
        };
        let (points, _) = Self::skin(rest, binding, pose, &to_world);
        Ok(points)
    }
}
