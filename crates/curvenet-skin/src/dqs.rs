//! Dual-quaternion skinning with UsdSkel's arithmetic (`UsdSkelSkinPoints`,
//! `UsdSkelSkinNormals` and `UsdSkelSkinTransform` with the `dualQuaternion` method).
//!
//! UsdSkel splits each joint's skinning transform into a stretch (its scale and shear, acting
//! first) and a rigid motion. The rigid motions are blended as dual quaternions on the hemisphere
//! of the point's strongest joint, which keeps a twisted limb's volume where linear blending
//! collapses it. The stretches are blended linearly, and only when some joint the prim may use
//! has one: otherwise a point is not scaled at all, whatever its weights sum to.

use crate::{normal_matrix, par_points};
use curvenet_model::Influences;
use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};

/// How far (per element) a stretch may be from the identity and still count as none.
const NO_STRETCH: f64 = 1e-6;
/// Below this determinant UsdSkel cannot factor a joint's transform and drops its motion.
const SINGULAR: f64 = 1e-10;
/// Below this length a blended rotation is no rotation: UsdSkel makes it the identity.
const MIN_LENGTH: f64 = 1e-10;

/// A rigid motion as a dual quaternion: `real` rotates, `dual` is half the translation times
/// `real`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DualQuat {
    real: DQuat,
    dual: DQuat,
}

const ZERO_QUAT: DQuat = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);

impl DualQuat {
    const ZERO: DualQuat = DualQuat {
        real: ZERO_QUAT,
        dual: ZERO_QUAT,
    };
    const IDENTITY: DualQuat = DualQuat {
        real: DQuat::IDENTITY,
        dual: ZERO_QUAT,
    };

    fn new(rotation: DQuat, translation: DVec3) -> DualQuat {
        let t = 0.5 * translation;
        DualQuat {
            real: rotation,
            dual: DQuat::from_xyzw(t.x, t.y, t.z, 0.0) * rotation,
        }
    }

    /// Unit length as `GfDualQuatd::Normalize` makes it: both parts divided by the real part's
    /// length (the identity when it has almost none), then the dual part made orthogonal to the
    /// real one.
    fn normalized(self) -> DualQuat {
        let len = self.real.length();
        if len < MIN_LENGTH {
            return DualQuat::IDENTITY;
        }
        let real = self.real * (1.0 / len);
        let dual = self.dual * (1.0 / len);
        DualQuat {
            real,
            dual: dual - real * real.dot(dual),
        }
    }

    fn translation(&self) -> DVec3 {
        2.0 * (self.dual * self.real.conjugate()).xyz()
    }

    /// Rotates then translates `p` (a unit dual quaternion).
    fn transform_point(&self, p: DVec3) -> DVec3 {
        self.real * p + self.translation()
    }
}

/// One joint's transform as UsdSkel's DQS splits it: `stretch` acts first, then `rigid`.
#[derive(Clone, Copy, Debug)]
struct JointMotion {
    rigid: DualQuat,
    stretch: DMat3,
}

/// Splits a skinning transform: the rotation of its polar decomposition (what GfMatrix4d::Factor
/// finds, proper even when the transform mirrors) and its translation make the rigid motion;
/// what is left of the linear part is the stretch.
fn split_point_transform(m: &DMat4) -> JointMotion {
    let linear = DMat3::from_mat4(*m);
    if linear.determinant().abs() < SINGULAR {
        return JointMotion {
            rigid: DualQuat::ZERO,
            stretch: DMat3::IDENTITY,
        };
    }
    let rotation = orthonormalized(polar_rotation(linear));
    JointMotion {
        rigid: DualQuat::new(rotation_quat(&rotation), m.w_axis.truncate()),
        stretch: rotation.inverse() * linear,
    }
}

/// Splits a normal transform (inverse transpose of a skinning transform's linear part) the way
/// UsdSkel does for normals: its columns orthonormalised give the rotation, the rest is stretch.
fn split_normal_transform(n: DMat3) -> JointMotion {
    let rotation = orthonormalized(n);
    JointMotion {
        rigid: DualQuat {
            real: rotation_quat(&rotation),
            dual: ZERO_QUAT,
        },
        stretch: rotation.inverse() * n,
    }
}

/// The orthogonal factor `R` of `m = R·S` (S symmetric), taken of `-m` when `m` mirrors so that
/// it is a rotation. Newton's iteration `X ← (X + X⁻ᵀ)/2` converges to it quadratically.
fn polar_rotation(m: DMat3) -> DMat3 {
    let mut x = if m.determinant() < 0.0 { -m } else { m };
    for _ in 0..64 {
        let next = (x + x.inverse().transpose()) * 0.5;
        let change = (next - x)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        x = next;
        if change < 1e-15 {
            break;
        }
    }
    x
}

/// `m` with its columns made orthonormal by the iteration of `GfOrthogonalizeBasis` (each
/// column averaged with its part orthogonal to the others, renormalised, until a step moves the
/// columns by less than its tolerance): the rotation UsdSkel takes from a joint. Gf works on a
/// row-vector matrix's rows, which are these columns.
fn orthonormalized(m: DMat3) -> DMat3 {
    const TOLERANCE: f64 = 1e-6;
    let unit = |v: DVec3| v / v.length().max(MIN_LENGTH);
    let reject = |v: DVec3, axis: DVec3| v - axis * axis.dot(v);
    let mut t = [unit(m.x_axis), unit(m.y_axis), unit(m.z_axis)];
    let close = |a: DVec3, b: DVec3| (a - b).length_squared() <= TOLERANCE * TOLERANCE;
    // Colinear columns: left normalised, as Gf leaves them.
    if close(t[0], t[1]) || close(t[0], t[2]) || close(t[1], t[2]) {
        return DMat3::from_cols(t[0], t[1], t[2]);
    }
    for _ in 0..20 {
        let b = [
            reject(reject(t[0], t[1]), t[2]),
            reject(reject(t[1], t[0]), t[2]),
            reject(reject(t[2], t[0]), t[1]),
        ];
        let c = [0, 1, 2].map(|i| unit(0.5 * (t[i] + b[i])));
        let error: f64 = (0..3).map(|i| (t[i] - c[i]).length_squared()).sum();
        if error < TOLERANCE * TOLERANCE {
            break;
        }
        t = c;
    }
    DMat3::from_cols(t[0], t[1], t[2])
}

/// The quaternion of rotation matrix `r` as `GfMatrix3d::ExtractRotationQuaternion` computes it
/// (from the largest of the trace and the diagonal; not renormalised). Gf's row-vector element
/// `[i][j]` is column `i`, row `j` here.
fn rotation_quat(r: &DMat3) -> DQuat {
    let m = |i: usize, j: usize| r.col(i)[j];
    let i = if m(0, 0) > m(1, 1) {
        if m(0, 0) > m(2, 2) {
            0
        } else {
            2
        }
    } else if m(1, 1) > m(2, 2) {
        1
    } else {
        2
    };
    let trace = m(0, 0) + m(1, 1) + m(2, 2);
    let (w, v) = if trace > m(i, i) {
        let w = 0.5 * (trace + 1.0).sqrt();
        let v = DVec3::new(m(1, 2) - m(2, 1), m(2, 0) - m(0, 2), m(0, 1) - m(1, 0));
        (w, v / (4.0 * w))
    } else {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let q = 0.5 * (m(i, i) - m(j, j) - m(k, k) + 1.0).sqrt();
        let mut v = DVec3::ZERO;
        v[i] = q;
        v[j] = (m(i, j) + m(j, i)) / (4.0 * q);
        v[k] = (m(k, i) + m(i, k)) / (4.0 * q);
        ((m(j, k) - m(k, j)) / (4.0 * q), v)
    };
    DQuat::from_xyzw(v.x, v.y, v.z, w.clamp(-1.0, 1.0))
}

/// Whether any joint the prim may use stretches. `joints`: the skeleton joints its
/// `skel:joints` names (UsdSkel skins such a prim with those joints' transforms only).
fn any_stretch(motions: &[JointMotion], joints: Option<&[usize]>) -> bool {
    let stretches = |m: &JointMotion| {
        (m.stretch - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .any(|d| d.abs() >= NO_STRETCH)
    };
    match joints {
        None => motions.iter().any(stretches),
        Some(js) => js.iter().any(|&j| motions.get(j).is_some_and(stretches)),
    }
}

/// The point's strongest influence (the first of equal ones), whose hemisphere the rotations
/// are blended on.
fn pivot(idx: &[u32], w: &[f32]) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for (&j, &w) in idx.iter().zip(w) {
        if best.is_none_or(|(_, b)| b < w) {
            best = Some((j as usize, w));
        }
    }
    best.map(|(j, _)| j)
}

/// One point's blended motion: the normalised sum of its joints' rigid motions, each flipped
/// onto the pivot's hemisphere, and the weighted sum of their stretches when `stretch`.
fn blend(
    motions: &[JointMotion],
    stretch: bool,
    idx: &[u32],
    w: &[f32],
) -> (DualQuat, Option<DMat3>) {
    let hemisphere = pivot(idx, w)
        .and_then(|j| motions.get(j))
        .map_or(ZERO_QUAT, |m| m.rigid.real);
    let mut sum = DualQuat::ZERO;
    let mut stretched = DMat3::ZERO;
    for (&j, &w) in idx.iter().zip(w) {
        let Some(m) = motions.get(j as usize).filter(|_| w != 0.0) else {
            continue;
        };
        let w = f64::from(w);
        if stretch {
            stretched += m.stretch * w;
        }
        let w = if m.rigid.real.dot(hemisphere) < 0.0 {
            -w
        } else {
            w
        };
        sum.real += m.rigid.real * w;
        sum.dual += m.rigid.dual * w;
    }
    (sum.normalized(), stretch.then_some(stretched))
}

/// Point `i`'s blend of `motions` by `influences` ([`blend`]; see [`any_stretch`] for `joints`).
/// Every point of a rigidly bound prim shares one blend, made once.
fn point_blends<'a>(
    motions: &'a [JointMotion],
    joints: Option<&[usize]>,
    influences: &'a Influences,
) -> impl Fn(usize) -> (DualQuat, Option<DMat3>) + Sync + 'a {
    let stretch = any_stretch(motions, joints);
    let shared = influences.is_rigid().then(|| {
        let (idx, w) = influences.of_point(0);
        blend(motions, stretch, idx, w)
    });
    move |i| {
        shared.unwrap_or_else(|| {
            let (idx, w) = influences.of_point(i);
            blend(motions, stretch, idx, w)
        })
    }
}

/// Skins `rest` (in the prim's space) into skeleton space by dual quaternions, then applies
/// `post` (e.g. skeleton space to the prim's space). `geom_bind` takes the points to the bind
/// pose first. See [`any_stretch`] for `joints`.
pub fn skin_points(
    rest: &[Vec3],
    geom_bind: &DMat4,
    skinning: &[DMat4],
    joints: Option<&[usize]>,
    post: &DMat4,
    influences: &Influences,
    out: &mut [Vec3],
) {
    let motions: Vec<JointMotion> = skinning.iter().map(split_point_transform).collect();
    let blend_at = point_blends(&motions, joints, influences);
    par_points(out, |i| {
        let (rigid, stretched) = blend_at(i);
        let p = geom_bind.transform_point3(rest[i].as_dvec3());
        let p = stretched.map_or(p, |s| s * p);
        post.transform_point3(rigid.transform_point(p)).as_vec3()
    });
}

/// Skins normals by dual quaternions the way UsdSkel does: the bind pose's normal transform,
/// the blended stretch (inverse-transpose terms) and rotation, renormalised, then `post`'s
/// normal transform.
pub fn skin_normals(
    rest: &[Vec3],
    geom_bind: &DMat4,
    skinning: &[DMat4],
    joints: Option<&[usize]>,
    post: &DMat4,
    influences: &Influences,
    out: &mut [Vec3],
) {
    let bind = normal_matrix(geom_bind);
    let motions: Vec<JointMotion> = skinning
        .iter()
        .map(|k| split_normal_transform(normal_matrix(k)))
        .collect();
    let blend_at = point_blends(&motions, joints, influences);
    let post = normal_matrix(post);
    par_points(out, |i| {
        let (rigid, stretched) = blend_at(i);
        let n = bind * rest[i].as_dvec3();
        let n = stretched.map_or(n, |s| s * n);
        let n = (rigid.real * n).normalize_or_zero();
        (post * n).normalize_or_zero().as_vec3()
    });
}

/// The transform of a prim bound rigidly (one set of influences for all of it), in skeleton
/// space, as `UsdSkelSkinTransform` computes it by dual quaternions: a prim bound to one joint at
/// full weight takes that joint's transform; otherwise the frame of `geom_bind` (its origin and
/// the tips of its axes) is skinned and the transform rebuilt from it.
pub fn skin_transform(
    geom_bind: &DMat4,
    skinning: &[DMat4],
    joints: Option<&[usize]>,
    idx: &[u32],
    w: &[f32],
) -> DMat4 {
    if let ([j], [w]) = (idx, w) {
        if let Some(k) = skinning.get(*j as usize).filter(|_| (w - 1.0).abs() < 1e-6) {
            return *k * *geom_bind;
        }
    }
    let motions: Vec<JointMotion> = skinning.iter().map(split_point_transform).collect();
    let (rigid, stretched) = blend(&motions, any_stretch(&motions, joints), idx, w);
    crate::skin_frame(geom_bind, |p| {
        rigid.transform_point(stretched.map_or(p, |s| s * p))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbs;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn influences(idx: &[i32], w: &[f32], per_point: i64, joints: usize) -> Influences {
        let points = idx.len() / per_point as usize;
        Influences::new(idx, w, per_point, false, points, None, joints).unwrap()
    }

    fn skin(rest: &[Vec3], skinning: &[DMat4], infl: &Influences) -> Vec<Vec3> {
        let mut out = vec![Vec3::ZERO; rest.len()];
        let id = DMat4::IDENTITY;
        skin_points(rest, &id, skinning, None, &id, infl, &mut out);
        out
    }

    fn some_points() -> Vec<Vec3> {
        (0..7)
            .map(|i| {
                Vec3::new(
                    i as f32 * 0.3 - 1.0,
                    (i * i) as f32 * 0.1,
                    1.5 - i as f32 * 0.2,
                )
            })
            .collect()
    }

    /// Two influences a point, with weights that do not sum to 1.
    fn two_joints(n: usize) -> Influences {
        let idx: Vec<i32> = (0..n).flat_map(|_| [0, 1]).collect();
        let w: Vec<f32> = (0..n)
            .flat_map(|i| [0.9 - i as f32 * 0.1, 0.05 + i as f32 * 0.1])
            .collect();
        influences(&idx, &w, 2, 2)
    }

    #[test]
    fn identity_transforms_leave_points_alone() {
        let rest = some_points();
        let out = skin(&rest, &[DMat4::IDENTITY; 2], &two_joints(rest.len()));
        for (o, r) in out.iter().zip(&rest) {
            assert!(o.abs_diff_eq(*r, 1e-6), "{o} != {r}");
        }
    }

    #[test]
    fn one_rigid_motion_is_reproduced_whatever_the_weights() {
        let rest = some_points();
        let m = DMat4::from_rotation_translation(
            DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 2.5),
            DVec3::new(3.0, -1.0, 0.5),
        );
        let out = skin(&rest, &[m, m], &two_joints(rest.len()));
        for (o, r) in out.iter().zip(&rest) {
            let want = m.transform_point3(r.as_dvec3()).as_vec3();
            assert!(o.abs_diff_eq(want, 1e-5), "{o} != {want}");
        }
    }

    #[test]
    fn a_single_influence_matches_linear_blending_scale_included() {
        let rest = some_points();
        let m = DMat4::from_scale_rotation_translation(
            DVec3::new(1.5, 0.5, 2.0),
            DQuat::from_rotation_y(0.7),
            DVec3::new(0.0, 1.0, -2.0),
        );
        let idx = vec![1; rest.len()];
        let infl = influences(&idx, &vec![1.0; rest.len()], 1, 2);
        let bind = DMat4::from_translation(DVec3::new(0.25, 0.0, 0.0));
        let post = DMat4::from_rotation_z(0.3);
        let (mut dq, mut linear) = (vec![Vec3::ZERO; rest.len()], vec![Vec3::ZERO; rest.len()]);
        let skinning = [DMat4::from_rotation_x(1.0), m];
        skin_points(&rest, &bind, &skinning, None, &post, &infl, &mut dq);
        lbs::skin_points(&rest, &bind, &skinning, &post, &infl, &mut linear);
        for (a, b) in dq.iter().zip(&linear) {
            assert!(a.abs_diff_eq(*b, 1e-5), "{a} != {b}");
        }
    }

    /// A twist of 170 degrees about the bone (+x) between two joints: halfway along, linear
    /// blending pulls the skin almost onto the bone (the candy wrapper); dual quaternions keep
    /// its radius.
    #[test]
    fn a_twist_keeps_its_volume() {
        let rest: Vec<Vec3> = (0..16)
            .map(|i| {
                let a = i as f64 / 16.0 * 2.0 * PI;
                Vec3::new(1.0, a.cos() as f32, a.sin() as f32)
            })
            .collect();
        let idx: Vec<i32> = (0..rest.len()).flat_map(|_| [0, 1]).collect();
        let infl = influences(&idx, &vec![0.5; idx.len()], 2, 2);
        let twist = DMat4::from_rotation_x(170f64.to_radians());
        let skinning = [DMat4::IDENTITY, twist];
        let dq = skin(&rest, &skinning, &infl);
        let mut linear = vec![Vec3::ZERO; rest.len()];
        let id = DMat4::IDENTITY;
        lbs::skin_points(&rest, &id, &skinning, &id, &infl, &mut linear);
        for (d, l) in dq.iter().zip(&linear) {
            let radius = |p: &Vec3| (p.y * p.y + p.z * p.z).sqrt();
            assert!((radius(d) - 1.0).abs() < 1e-5, "DQS radius {}", radius(d));
            assert!(radius(l) < 0.1, "LBS radius {}", radius(l));
            assert!((d.x - 1.0).abs() < 1e-6);
        }
    }

    /// Rotations of +170 and -170 degrees are 20 degrees apart the short way round, and their
    /// quaternions lie on opposite hemispheres: the blend must flip one, giving 180 degrees, not
    /// the 0 that a plain sum gives.
    #[test]
    fn antipodal_quaternions_blend_the_short_way() {
        let rest = vec![Vec3::X];
        let infl = influences(&[0, 1], &[0.5, 0.5], 2, 2);
        let a = DMat4::from_rotation_z(170f64.to_radians());
        let b = DMat4::from_rotation_z(-170f64.to_radians());
        let out = skin(&rest, &[a, b], &infl);
        assert!(out[0].abs_diff_eq(-Vec3::X, 1e-6), "{}", out[0]);
        // The pivot is the stronger joint (listed second here), +170: -170 is taken as +190 and
        // the blend lands near 178, between the two the short way round.
        let infl = influences(&[1, 0], &[0.4, 0.6], 2, 2);
        let out = skin(&rest, &[a, b], &infl);
        let (qa, qb) = (
            DQuat::from_rotation_z(170f64.to_radians()),
            DQuat::from_rotation_z(-170f64.to_radians()),
        );
        let want = (qa * 0.6 - qb * 0.4).normalize() * DVec3::X;
        assert!(
            out[0].abs_diff_eq(want.as_vec3(), 1e-6),
            "{} != {want}",
            out[0]
        );
        assert!(out[0].x < -0.99 && out[0].y > 0.0);
    }

    #[test]
    fn stretch_is_blended_linearly_before_the_rotation() {
        let rest = some_points();
        let s = DMat4::from_scale(DVec3::new(2.0, 1.0, 1.0));
        let spin = DMat4::from_rotation_z(FRAC_PI_2) * s;
        let infl = influences(
            &(0..rest.len()).flat_map(|_| [0, 1]).collect::<Vec<_>>(),
            &vec![0.5; rest.len() * 2],
            2,
            2,
        );
        // Both joints stretch x by 2 and one turns 90 degrees: half-weights scale x by 2, then
        // turn 45 degrees.
        let out = skin(&rest, &[s, spin], &infl);
        let turn = DQuat::from_rotation_z(FRAC_PI_2 / 2.0);
        for (o, r) in out.iter().zip(&rest) {
            let want = turn * DVec3::new(2.0 * f64::from(r.x), r.y.into(), r.z.into());
            assert!(o.abs_diff_eq(want.as_vec3(), 1e-5), "{o} != {want}");
        }
    }

    #[test]
    fn unstretched_rigs_ignore_how_weights_sum_but_stretched_ones_do_not() {
        let rest = vec![Vec3::new(1.0, 0.0, 0.0)];
        let infl = influences(&[0, 1], &[0.25, 0.25], 2, 2);
        let t = DMat4::from_translation(DVec3::Y);
        assert!(skin(&rest, &[t, t], &infl)[0].abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
        // A stretched joint elsewhere in the skeleton turns linear stretch blending on: the point
        // then scales by the weights' sum (0.5) ...
        let s = DMat4::from_scale(DVec3::splat(3.0));
        let out = skin(&rest, &[t, t, s], &influences(&[0, 1], &[0.25, 0.25], 2, 3));
        assert!(
            out[0].abs_diff_eq(Vec3::new(0.5, 1.0, 0.0), 1e-6),
            "{}",
            out[0]
        );
        // ... unless the prim's skel:joints leaves that joint out.
        let mut o = vec![Vec3::ZERO];
        let id = DMat4::IDENTITY;
        let infl = influences(&[0, 1], &[0.25, 0.25], 2, 3);
        skin_points(&rest, &id, &[t, t, s], Some(&[0, 1]), &id, &infl, &mut o);
        assert!(o[0].abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6), "{}", o[0]);
    }

    #[test]
    fn a_mirroring_joint_is_still_reproduced() {
        let rest = some_points();
        let m = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0)) * DMat4::from_rotation_y(0.4);
        let idx = vec![0; rest.len()];
        let out = skin(&rest, &[m], &influences(&idx, &vec![1.0; idx.len()], 1, 1));
        for (o, r) in out.iter().zip(&rest) {
            let want = m.transform_point3(r.as_dvec3()).as_vec3();
            assert!(o.abs_diff_eq(want, 1e-5), "{o} != {want}");
        }
    }

    #[test]
    fn normals_rotate_with_the_blend_and_match_linear_for_one_joint() {
        let rest = vec![Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 1.0).normalize()];
        let idx = vec![0; rest.len()];
        let one = influences(&idx, &vec![1.0; idx.len()], 1, 2);
        let k = DMat4::from_scale_rotation_translation(
            DVec3::new(1.0, 3.0, 0.5),
            DQuat::from_rotation_z(0.8),
            DVec3::ONE,
        );
        let skinning = [k, DMat4::IDENTITY];
        let id = DMat4::IDENTITY;
        let (mut dq, mut linear) = (vec![Vec3::ZERO; 3], vec![Vec3::ZERO; 3]);
        skin_normals(&rest, &id, &skinning, None, &id, &one, &mut dq);
        lbs::skin_normals(&rest, &id, &skinning, &id, &one, &mut linear);
        for (a, b) in dq.iter().zip(&linear) {
            assert!(a.abs_diff_eq(*b, 1e-5), "{a} != {b}");
        }
        // Half of a 90-degree turn about z turns +x by 45 degrees.
        let half = influences(&[0, 1], &[0.5, 0.5], 2, 2);
        let mut n = vec![Vec3::ZERO];
        let turn = [DMat4::IDENTITY, DMat4::from_rotation_z(FRAC_PI_2)];
        skin_normals(&[Vec3::X], &id, &turn, None, &id, &half, &mut n);
        let want = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert!(n[0].abs_diff_eq(want, 1e-6), "{}", n[0]);
    }

    #[test]
    fn a_skinned_transform_moves_its_frame_like_its_points() {
        let a = DMat4::from_rotation_translation(DQuat::from_rotation_x(0.3), DVec3::X);
        let b = DMat4::from_scale_rotation_translation(
            DVec3::splat(1.2),
            DQuat::from_rotation_y(-1.1),
            DVec3::new(0.0, 2.0, 1.0),
        );
        let bind = DMat4::from_rotation_translation(DQuat::from_rotation_z(0.5), DVec3::Z);
        let (idx, w) = ([0u32, 1], [0.3f32, 0.7]);
        let xf = skin_transform(&bind, &[a, b], None, &idx, &w);
        let infl = Influences::new(&[0, 1], &w, 2, true, 3, None, 2).unwrap();
        let rest = [Vec3::ZERO, Vec3::new(0.5, -1.0, 2.0), Vec3::ONE];
        let mut out = vec![Vec3::ZERO; 3];
        skin_points(
            &rest,
            &bind,
            &[a, b],
            None,
            &DMat4::IDENTITY,
            &infl,
            &mut out,
        );
        for (o, r) in out.iter().zip(&rest) {
            let want = xf.transform_point3(r.as_dvec3()).as_vec3();
            assert!(o.abs_diff_eq(want, 1e-5), "{o} != {want}");
        }
        // One joint at full weight: that joint's transform after the bind transform.
        let one = skin_transform(&bind, &[a, b], None, &[1], &[1.0]);
        assert!(one.abs_diff_eq(b * bind, 1e-12));
    }

    #[test]
    fn polar_rotation_and_gf_quaternions_agree_with_glam_on_rotations() {
        for q in [
            DQuat::from_rotation_x(2.9),
            DQuat::from_axis_angle(DVec3::new(1.0, -1.0, 0.5).normalize(), 1.3),
            DQuat::from_rotation_z(PI),
        ] {
            let r = DMat3::from_quat(q);
            let scaled = r * DMat3::from_diagonal(DVec3::new(2.0, 0.5, 1.5));
            let got = rotation_quat(&orthonormalized(polar_rotation(scaled)));
            assert!(got.dot(q).abs() > 1.0 - 1e-12, "{got} vs {q}");
        }
    }
}
