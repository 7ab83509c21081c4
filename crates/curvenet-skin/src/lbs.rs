//! Linear blend skinning with UsdSkel's arithmetic (`UsdSkelSkinPointsLBS`,
//! `UsdSkelSkinNormalsLBS`).

use crate::{normal_matrix, par_points, CHUNK};
use curvenet_model::Influences;
use glam::{Affine3A, DMat4, DVec3, Mat3A, Vec3, Vec3A};
use rayon::prelude::*;

/// Skins `rest` (in the prim's space) into skeleton space: `Σ w · (p · geomBind) · skin[j]`.
/// `post` is applied to the result (e.g. skeleton space to the prim's space, as a bake needs).
pub fn skin_points(
    rest: &[Vec3],
    geom_bind: &DMat4,
    skinning: &[DMat4],
    post: &DMat4,
    influences: &Influences,
    out: &mut [Vec3],
) {
    // Folding geomBind into each joint's matrix leaves one affine product per influence; f32 SIMD
    // there keeps well inside the 1e-5-of-the-diagonal agreement with UsdSkel's double arithmetic.
    let joint: Vec<Affine3A> = skinning
        .iter()
        .map(|k| Affine3A::from_mat4((*k * *geom_bind).as_mat4()))
        .collect();
    let post = Affine3A::from_mat4(post.as_mat4());
    let skinner = Skinner {
        joint: &joint,
        post: (post != Affine3A::IDENTITY).then_some(post),
        influences,
    };
    let fma = has_fma();
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let rest = &rest[c * CHUNK..c * CHUNK + chunk.len()];
            #[cfg(target_arch = "x86_64")]
            if fma {
                // SAFETY: `has_fma` found the CPU's FMA instructions, all the function needs.
                unsafe { skinner.chunk_fma(c * CHUNK, rest, chunk) };
                return;
            }
            skinner.chunk(c * CHUNK, rest, chunk, blend);
        });
}

/// What every chunk of one `skin_points` call shares.
struct Skinner<'a> {
    /// Each joint's skinning transform after the geomBindTransform.
    joint: &'a [Affine3A],
    post: Option<Affine3A>,
    influences: &'a Influences,
}

impl Skinner<'_> {
    /// Skins the points from `base` on: `rest` into `out`, blending each point's influences by
    /// `blend`. Inlined into each caller, so that it takes the caller's instruction set.
    #[inline(always)]
    fn chunk(
        &self,
        base: usize,
        rest: &[Vec3],
        out: &mut [Vec3],
        blend: impl Fn(&[Affine3A], Vec3A, &[u32], &[f32]) -> Vec3A,
    ) {
        let (indices, weights) = self.influences.arrays();
        let skin = |p: Vec3, idx: &[u32], w: &[f32]| {
            let acc = blend(self.joint, Vec3A::from(p), idx, w);
            match &self.post {
                Some(post) => post.transform_point3a(acc).into(),
                None => acc.into(),
            }
        };
        if self.influences.is_rigid() {
            for (o, &p) in out.iter_mut().zip(rest) {
                *o = skin(p, indices, weights);
            }
        } else {
            let n = self.influences.per_point();
            let idx = indices[base * n..].chunks_exact(n);
            let w = weights[base * n..].chunks_exact(n);
            for (((o, &p), idx), w) in out.iter_mut().zip(rest).zip(idx).zip(w) {
                *o = skin(p, idx, w);
            }
        }
    }

    /// [`Skinner::chunk`] with fused multiply-adds: half the instructions per influence, and this
    /// kernel is bound by them. Runtime-dispatched, because the wheel and the binary are built
    /// for the x86-64 baseline, which has no FMA, and glam uses FMA only when built for it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    fn chunk_fma(&self, base: usize, rest: &[Vec3], out: &mut [Vec3]) {
        // A closure takes the function's target features, so `blend_fma` inlines into it.
        self.chunk(base, rest, out, |joint, p, idx, w| {
            blend_fma(joint, p, idx, w)
        });
    }
}

/// `Σ w · joint[j] · p` over one point's influences.
#[inline(always)]
fn blend(joint: &[Affine3A], p: Vec3A, idx: &[u32], w: &[f32]) -> Vec3A {
    let mut acc = Vec3A::ZERO;
    for (&j, &w) in idx.iter().zip(w) {
        if let Some(m) = joint.get(j as usize) {
            acc += m.transform_point3a(p) * w;
        }
    }
    acc
}

/// [`blend`] in fused multiply-adds: four per influence where [`blend`] takes eight operations.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
#[inline]
fn blend_fma(joint: &[Affine3A], p: Vec3A, idx: &[u32], w: &[f32]) -> Vec3A {
    use std::arch::x86_64::{__m128, _mm_fmadd_ps, _mm_set1_ps, _mm_setzero_ps};
    let (x, y, z) = (_mm_set1_ps(p.x), _mm_set1_ps(p.y), _mm_set1_ps(p.z));
    let mut acc = _mm_setzero_ps();
    for (&j, &w) in idx.iter().zip(w) {
        if let Some(m) = joint.get(j as usize) {
            let col = |v: Vec3A| -> __m128 { v.into() };
            let t = _mm_fmadd_ps(col(m.matrix3.z_axis), z, col(m.translation));
            let t = _mm_fmadd_ps(col(m.matrix3.y_axis), y, t);
            let t = _mm_fmadd_ps(col(m.matrix3.x_axis), x, t);
            acc = _mm_fmadd_ps(t, _mm_set1_ps(w), acc);
        }
    }
    acc.into()
}

/// Whether to skin with fused multiply-adds: the CPU has them and `CURVENET_NO_FMA` is unset.
/// Fused and plain arithmetic round differently (by up to 2e-7 of the diagonal), so a farm
/// mixing CPUs with and without FMA that wants bit-identical bakes sets the variable everywhere;
/// it is also the benchmarks' baseline. Read once.
fn has_fma() -> bool {
    static FMA: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FMA.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        let cpu = std::arch::is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let cpu = false;
        cpu && std::env::var_os("CURVENET_NO_FMA").is_none()
    })
}

/// Skins normals the way UsdSkel does: each influence transforms the normal by the inverse
/// transpose of its matrix's linear part, the weighted sum is renormalised, then `post`'s inverse
/// transpose maps it to the output space.
pub fn skin_normals(
    rest: &[Vec3],
    geom_bind: &DMat4,
    skinning: &[DMat4],
    post: &DMat4,
    influences: &Influences,
    out: &mut [Vec3],
) {
    let normal_xf = |m: &DMat4| Mat3A::from(normal_matrix(m).as_mat3());
    let bind = normal_xf(geom_bind);
    let joint: Vec<Mat3A> = skinning.iter().map(normal_xf).collect();
    let post = normal_xf(post);
    par_points(out, |i| {
        let n = bind * Vec3A::from(rest[i]);
        let (idx, w) = influences.of_point(i);
        let mut acc = Vec3A::ZERO;
        for (&j, &w) in idx.iter().zip(w) {
            acc += joint[j as usize] * n * w;
        }
        (post * acc.normalize_or_zero()).normalize_or_zero().into()
    });
}

/// The transform of a prim bound rigidly (one set of influences for all of it), in skeleton
/// space, as `UsdSkelSkinTransformLBS` computes it: the frame of `geom_bind` (its origin and the
/// tips of its axes) skinned as points, and the transform rebuilt from them (so a blend of joints
/// may shear it).
pub fn skin_transform(geom_bind: &DMat4, skinning: &[DMat4], idx: &[u32], w: &[f32]) -> DMat4 {
    let skin = |p: DVec3| -> DVec3 {
        idx.iter()
            .zip(w)
            .filter_map(|(&j, &w)| {
                skinning
                    .get(j as usize)
                    .map(|k| k.transform_point3(p) * w as f64)
            })
            .sum()
    };
    crate::skin_frame(geom_bind, skin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigid_transform_moves_points_as_skinning_them_does() {
        let a = DMat4::from_rotation_translation(
            glam::DQuat::from_rotation_y(0.7),
            glam::DVec3::new(0.0, 1.0, 0.5),
        );
        let b = DMat4::from_scale(glam::DVec3::new(1.5, 1.0, 0.5));
        let bind = DMat4::from_rotation_translation(
            glam::DQuat::from_rotation_x(0.3),
            glam::DVec3::new(2.0, 0.0, 0.0),
        );
        let infl = Influences::new(&[0, 1], &[0.25, 0.75], 2, true, 1, None, 2).unwrap();
        let (idx, w) = infl.of_point(0);
        let m = skin_transform(&bind, &[a, b], idx, w);
        let rest: Vec<Vec3> = (0..6)
            .map(|i| Vec3::new(i as f32, 1.0 - i as f32, 0.5))
            .collect();
        let mut skinned = vec![Vec3::ZERO; rest.len()];
        skin_points(&rest, &bind, &[a, b], &DMat4::IDENTITY, &infl, &mut skinned);
        for (p, q) in rest.iter().zip(&skinned) {
            let moved = m.transform_point3(p.as_dvec3()).as_vec3();
            assert!(moved.abs_diff_eq(*q, 1e-5), "{moved} vs {q}");
        }
        // One joint at full weight: that joint's transform after the bind transform.
        assert!(skin_transform(&bind, &[a, b], &[0], &[1.0]).abs_diff_eq(a * bind, 1e-12));
    }
    use glam::{DQuat, DVec3};

    fn two_joint_influences(n: usize) -> Influences {
        let mut idx = Vec::new();
        let mut w = Vec::new();
        for i in 0..n {
            let t = i as f32 / (n - 1) as f32;
            idx.extend([0, 1]);
            w.extend([1.0 - t, t]);
        }
        Influences::new(&idx, &w, 2, false, n, None, 2).unwrap()
    }

    #[test]
    fn identity_transforms_leave_points_alone() {
        let rest: Vec<Vec3> = (0..10).map(|i| Vec3::new(i as f32, 1.0, -2.0)).collect();
        let infl = two_joint_influences(rest.len());
        let mut out = vec![Vec3::ZERO; rest.len()];
        let id = DMat4::IDENTITY;
        skin_points(&rest, &id, &[id, id], &id, &infl, &mut out);
        assert_eq!(out, rest);
    }

    #[test]
    fn blend_is_the_weighted_sum_of_joint_transforms() {
        let rest = vec![Vec3::new(1.0, 0.0, 0.0); 3];
        let infl = two_joint_influences(3);
        let a = DMat4::from_translation(DVec3::new(0.0, 0.0, 2.0));
        let b = DMat4::from_quat(DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2));
        let bind = DMat4::from_translation(DVec3::new(1.0, 0.0, 0.0));
        let mut out = vec![Vec3::ZERO; 3];
        skin_points(&rest, &bind, &[a, b], &DMat4::IDENTITY, &infl, &mut out);
        // p · bind = (2, 0, 0); joint a → (2, 0, 2); joint b → (0, 2, 0).
        assert!(out[0].abs_diff_eq(Vec3::new(2.0, 0.0, 2.0), 1e-6));
        assert!(out[1].abs_diff_eq(Vec3::new(1.0, 1.0, 1.0), 1e-6));
        assert!(out[2].abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6));
    }

    #[test]
    fn fused_and_plain_blends_agree() {
        // Four influences over eight joints that turn, scale and move: the two instruction sets
        // round differently, and must stay far inside the 1e-5-of-the-diagonal tolerance.
        let n = 1000;
        let rest: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = i as f32 * 0.37;
                Vec3::new(t.sin() * 3.0, i as f32 * 0.01, t.cos() * 2.0)
            })
            .collect();
        let (mut idx, mut w) = (Vec::new(), Vec::new());
        for i in 0..n as i32 {
            idx.extend([i % 8, (i + 3) % 8, (i + 5) % 8, (i + 6) % 8]);
            w.extend([0.4, 0.3, 0.2, 0.1]);
        }
        let infl = Influences::new(&idx, &w, 4, false, n, None, 8).unwrap();
        let joints: Vec<Affine3A> = (0..8)
            .map(|j| {
                let m = DMat4::from_scale_rotation_translation(
                    DVec3::splat(1.0 + 0.1 * j as f64),
                    DQuat::from_rotation_y(0.3 * j as f64) * DQuat::from_rotation_x(0.2),
                    DVec3::new(j as f64, -0.5 * j as f64, 2.0),
                );
                Affine3A::from_mat4(m.as_mat4())
            })
            .collect();
        let skinner = Skinner {
            joint: &joints,
            post: None,
            influences: &infl,
        };
        let mut plain = vec![Vec3::ZERO; n];
        skinner.chunk(0, &rest, &mut plain, blend);
        let by_hand = |i: usize| -> Vec3 {
            let (idx, w) = infl.of_point(i);
            idx.iter()
                .zip(w)
                .map(|(&j, &w)| joints[j as usize].transform_point3(rest[i]) * w)
                .sum()
        };
        for (i, p) in plain.iter().enumerate() {
            assert!(
                p.abs_diff_eq(by_hand(i), 1e-5),
                "{i}: {p} vs {}",
                by_hand(i)
            );
        }
        if has_fma() {
            let mut fused = vec![Vec3::ZERO; n];
            // SAFETY: `has_fma` found FMA on this CPU.
            #[cfg(target_arch = "x86_64")]
            unsafe {
                skinner.chunk_fma(0, &rest, &mut fused)
            };
            let worst = plain
                .iter()
                .zip(&fused)
                .map(|(a, b)| (*a - *b).length())
                .fold(0.0f32, f32::max);
            assert!(worst < 1e-5, "fused and plain differ by {worst}");
            assert!(
                fused.iter().all(|p| p.length() > 0.1),
                "fused wrote every point"
            );
        }
    }

    #[test]
    fn rigid_influences_apply_to_every_point() {
        let rest: Vec<Vec3> = (0..5).map(|i| Vec3::splat(i as f32)).collect();
        let infl = Influences::new(&[1], &[1.0], 1, true, rest.len(), None, 2).unwrap();
        let t = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0));
        let mut out = vec![Vec3::ZERO; 5];
        skin_points(
            &rest,
            &DMat4::IDENTITY,
            &[DMat4::IDENTITY, t],
            &DMat4::IDENTITY,
            &infl,
            &mut out,
        );
        for (o, r) in out.iter().zip(&rest) {
            assert!(o.abs_diff_eq(*r + Vec3::new(1.0, 2.0, 3.0), 1e-6));
        }
    }

    #[test]
    fn normals_follow_rotation_and_ignore_translation() {
        let rest = vec![Vec3::X];
        let infl = Influences::new(&[0], &[1.0], 1, false, 1, None, 1).unwrap();
        let k = DMat4::from_rotation_translation(
            DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            DVec3::ONE,
        );
        let mut out = vec![Vec3::ZERO];
        skin_normals(
            &rest,
            &DMat4::IDENTITY,
            &[k],
            &DMat4::IDENTITY,
            &infl,
            &mut out,
        );
        assert!(out[0].abs_diff_eq(Vec3::Y, 1e-6));
    }
}
