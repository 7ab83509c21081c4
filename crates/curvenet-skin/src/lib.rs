//! Skinning on plain data, with UsdSkel's semantics and arithmetic.
//!
//! * [`lbs`]: linear blend skinning of points and normals (`UsdSkelSkinPointsLBS`,
//!   `UsdSkelSkinNormalsLBS`).
//! * [`dqs`]: dual-quaternion skinning of points, normals and rigid transforms (UsdSkel's
//!   `dualQuaternion` method, its handling of scale included).
//! * [`blend_shapes`]: blend shapes and their inbetweens, applied to rest points and normals
//!   before either skinning.
//!
//! Reading skeletons, influences and shapes from USD is `curvenet-usd`'s job; sequencing skinning
//! and the curvenet deformers per frame is `curvenet-eval`'s.

use glam::{DMat3, DMat4, DVec3, Vec3};
use rayon::prelude::*;

pub mod blend_shapes;
pub mod dqs;
pub mod lbs;

/// Points per rayon task: large enough that scheduling costs nothing next to the arithmetic.
const CHUNK: usize = 4096;

/// What a transform does to normals: the inverse transpose of its linear part.
fn normal_matrix(m: &DMat4) -> DMat3 {
    DMat3::from_mat4(*m).inverse().transpose()
}

/// Fills `out[i] = point(i)` in parallel chunks.
fn par_points(out: &mut [Vec3], point: impl Fn(usize) -> Vec3 + Sync) {
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (k, o) in chunk.iter_mut().enumerate() {
                *o = point(c * CHUNK + k);
            }
        });
}

/// A rigidly bound prim's transform skinned the way UsdSkel skins one (`UsdSkelSkinTransformLBS`
/// and its dual-quaternion twin): the frame of `geom_bind` (the tips of its axes and its origin)
/// moved as points by `skin`, and the transform rebuilt from them, so a blend may shear it.
fn skin_frame(geom_bind: &DMat4, skin: impl Fn(DVec3) -> DVec3) -> DMat4 {
    let origin = geom_bind.w_axis.truncate();
    let [x, y, z, o] = [
        origin + geom_bind.x_axis.truncate(),
        origin + geom_bind.y_axis.truncate(),
        origin + geom_bind.z_axis.truncate(),
        origin,
    ]
    .map(skin);
    DMat4::from_cols(
        (x - o).extend(0.0),
        (y - o).extend(0.0),
        (z - o).extend(0.0),
        o.extend(1.0),
    )
}
