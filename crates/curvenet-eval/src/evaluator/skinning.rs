//! A prim's skinning steps, in UsdSkel's order: blend shapes on the rest points and normals, then
//! linear or dual-quaternion skinning by the prim's binding.

use super::Evaluator;
use crate::pose::SkelPose;
use curvenet_model::{BlendShapes, Influences, Scene, SkelBinding, SkinningMethod, WeightMap};
use curvenet_skin::{blend_shapes, dqs, lbs};
use curvenet_usd::{StageReader, UsdError};
use glam::{DMat4, Vec3};

/// The animation whose weights drive a prim's blend shapes and how they map onto its shapes.
pub(super) type BlendDriver = Option<(String, WeightMap)>;

/// Per prim of `shapes` (each prim's blend shapes, if it has any), its [`BlendDriver`]: `None`
/// for a prim without blend shapes or whose skeleton has no animation.
pub(super) fn blend_drivers<'a>(
    scene: &Scene,
    shapes: impl Iterator<Item = Option<&'a BlendShapes>>,
) -> Vec<BlendDriver> {
    shapes
        .map(|shapes| {
            let shapes = shapes?;
            let anim = &scene.animations[scene.skeletons[shapes.skeleton].animation?];
            Some((
                anim.path.clone(),
                WeightMap::new(&anim.blend_shapes, &shapes.names),
            ))
        })
        .collect()
}

/// The rest points and normals (those the mesh has) with the mesh's blend shapes applied.
pub(super) type Shaped = (Vec<Vec3>, Option<Vec<Vec3>>);

/// The weights `driver` gives its prim's shapes at `time`, or `None` when none applies (no
/// animation drives them, or it authors no weights).
fn shape_weights(
    reader: &mut StageReader,
    driver: &BlendDriver,
    time: f64,
) -> Result<Option<Vec<f32>>, UsdError> {
    let Some((anim, map)) = driver else {
        return Ok(None);
    };
    let weights = reader.blend_shape_weights(anim, time, map.anim_len())?;
    Ok(weights.map(|w| map.prim_weights(&w)))
}

impl Evaluator {
    /// Point-based prim `i`'s rest points with its blend shapes at `time` (`rest` replaces
    /// its rest points when they are animated), or `None` when none applies.
    pub(super) fn blend_shaped_points(
        &mut self,
        i: usize,
        time: f64,
        rest: Option<&[Vec3]>,
    ) -> Result<Option<Vec<Vec3>>, UsdError> {
        let Some(weights) = shape_weights(&mut self.reader, &self.point_blend_drivers[i], time)?
        else {
            return Ok(None);
        };
        let prim = &self.scene.point_based[i];
        let Some(shapes) = &prim.blend_shapes else {
            return Ok(None);
        };
        let mut points = rest.unwrap_or(&prim.points).to_vec();
        blend_shapes::apply(shapes, &weights, &mut points, None);
        Ok(Some(points))
    }

    /// Mesh `m`'s rest shape with its blend shapes at `time`, or `None` when none applies (no
    /// animation drives them, or it authors no weights).
    /// `rest` replaces the mesh's rest points when they are animated.
    pub(super) fn blend_shaped(
        &mut self,
        m: usize,
        time: f64,
        rest: Option<&[Vec3]>,
    ) -> Result<Option<Shaped>, UsdError> {
        let Some(weights) = shape_weights(&mut self.reader, &self.blend_drivers[m], time)? else {
            return Ok(None);
        };
        let mesh = &self.scene.meshes[m];
        let Some(shapes) = &mesh.blend_shapes else {
            return Ok(None);
        };
        let mut points = rest.unwrap_or(&mesh.mesh.points).to_vec();
        let mut normals = mesh.normals.as_ref().map(|n| n.values.clone());
        // Normal offsets are per point: face-varying normals go on to skinning unshaped.
        let per_point = mesh.normals.as_ref().is_some_and(|n| !n.face_varying);
        let shaped_normals = normals.as_deref_mut().filter(|_| per_point);
        blend_shapes::apply(shapes, &weights, &mut points, shaped_normals);
        Ok(Some((points, normals)))
    }
}

/// A linear kernel (`lbs::skin_points` or `lbs::skin_normals`).
pub(super) type Linear = fn(&[Vec3], &DMat4, &[DMat4], &DMat4, &Influences, &mut [Vec3]);
/// A dual-quaternion kernel (`dqs::skin_points` or `dqs::skin_normals`).
pub(super) type DualQuaternion =
    fn(&[Vec3], &DMat4, &[DMat4], Option<&[usize]>, &DMat4, &Influences, &mut [Vec3]);

/// The point kernels of both methods.
pub(super) const POINTS: (Linear, DualQuaternion) = (lbs::skin_points, dqs::skin_points);
/// The normal kernels of both methods.
pub(super) const NORMALS: (Linear, DualQuaternion) = (lbs::skin_normals, dqs::skin_normals);

/// `rest` (points or normals, as `kernels` are [`POINTS`] or [`NORMALS`]) skinned by `b`'s method
/// into skeleton space, then taken by `post` into the prim's space.
pub(super) fn skin(
    rest: &[Vec3],
    b: &SkelBinding,
    pose: &SkelPose,
    post: &DMat4,
    (linear, dual): (Linear, DualQuaternion),
) -> Vec<Vec3> {
    let k = pose.skinning.as_slice();
    let mut out = vec![Vec3::ZERO; rest.len()];
    match b.method {
        SkinningMethod::ClassicLinear => {
            linear(rest, &b.geom_bind, k, post, &b.influences, &mut out)
        }
        SkinningMethod::DualQuaternion => {
            let joints = b.joints.as_deref();
            dual(rest, &b.geom_bind, k, joints, post, &b.influences, &mut out)
        }
    }
    out
}

/// A rigidly bound prim's transform in skeleton space, by its binding's method.
pub(super) fn skin_transform(b: &SkelBinding, pose: &SkelPose) -> DMat4 {
    let (idx, w) = b.influences.of_point(0);
    match b.method {
        SkinningMethod::ClassicLinear => lbs::skin_transform(&b.geom_bind, &pose.skinning, idx, w),
        SkinningMethod::DualQuaternion => {
            dqs::skin_transform(&b.geom_bind, &pose.skinning, b.joints.as_deref(), idx, w)
        }
    }
}

/// Per mesh, the binding its normals are skinned with when they are face-varying: each
/// face-vertex takes its point's influences (`None`: the mesh's own binding serves).
pub(super) fn normal_bindings(scene: &Scene) -> Vec<Option<SkelBinding>> {
    scene
        .meshes
        .iter()
        .map(|m| {
            let normals = m.normals.as_ref().filter(|n| n.face_varying)?;
            let b = m.binding.as_ref().filter(|b| !b.influences.is_rigid())?;
            debug_assert_eq!(normals.values.len(), m.mesh.face_indices.len());
            Some(SkelBinding {
                influences: b.influences.gathered(&m.mesh.face_indices),
                ..b.clone()
            })
        })
        .collect()
}
