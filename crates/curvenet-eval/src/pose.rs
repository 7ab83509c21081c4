//! Posing skeletons and curvenets at one time code.

use curvenet_model::{Curvenet, SkelBinding, SkinningMethod};
use curvenet_skin::{dqs, lbs};
use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};

/// A skeleton at one time code: skinning transforms (bind → posed, skeleton space) and where the
/// skeleton prim sits in the world.
pub(crate) struct SkelPose {
    pub skinning: Vec<DMat4>,
    pub to_world: DMat4,
}

/// The rotation part of knot `k`'s skinning transform, orthonormalised, in the curvenet's space:
/// the frame an adjustment's rotate and translate are expressed in, so that an animator's "up"
/// turns with the joint that carries the knot. The transform is blended by the binding's own
/// method (`bound`: the binding, the skinning transforms, skeleton to curvenet space), so a
/// dual-quaternion knot turns as its dual-quaternion-skinned neighbourhood does.
pub(crate) fn knot_rotation(bound: Option<(&SkelBinding, &[DMat4], &DMat4)>, k: usize) -> DQuat {
    let Some((b, skinning, post)) = bound else {
        return DQuat::IDENTITY;
    };
    let (idx, w) = b.influences.of_point(k);
    let skinned = match b.method {
        SkinningMethod::ClassicLinear => lbs::skin_transform(&b.geom_bind, skinning, idx, w),
        SkinningMethod::DualQuaternion => {
            dqs::skin_transform(&b.geom_bind, skinning, b.joints.as_deref(), idx, w)
        }
    };
    orthonormal(DMat3::from_mat4(*post * skinned))
}

/// The nearest rotation to `m` by Gram–Schmidt on its columns (identity when degenerate).
pub(crate) fn orthonormal(m: DMat3) -> DQuat {
    let x = m.x_axis.normalize_or_zero();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize_or_zero();
    if x == DVec3::ZERO || y == DVec3::ZERO {
        return DQuat::IDENTITY;
    }
    DQuat::from_mat3(&DMat3::from_cols(x, y, x.cross(y)))
}

/// Applies one animator adjustment: `local` (the adjustment prim's own transform) acts in the
/// frame at knot `k` with orientation `rotation`, moving the knot and its tangent handles.
pub(crate) fn apply_adjustment(
    net: &Curvenet,
    points: &mut [Vec3],
    k: u32,
    rotation: DQuat,
    local: &DMat4,
) {
    let Some(&knot) = points.get(k as usize) else {
        return;
    };
    let frame = DMat4::from_rotation_translation(rotation, knot.as_dvec3());
    let m = frame * *local * frame.inverse();
    for i in net.knot_group(k) {
        if let Some(p) = points.get_mut(i as usize) {
            *p = m.transform_point3(p.as_dvec3()).as_vec3();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_splines() -> Curvenet {
        let mut c = Curvenet::new(curvenet_model::Basis::Bezier);
        c.points = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(6.0, 0.0, 0.0),
        ];
        c.splines = vec![[0, 1, 2, 3], [3, 4, 5, 6]];
        c
    }

    #[test]
    fn identity_adjustment_changes_nothing() {
        let c = two_splines();
        let mut p = c.points.clone();
        apply_adjustment(&c, &mut p, 3, DQuat::from_rotation_z(0.4), &DMat4::IDENTITY);
        for (a, b) in p.iter().zip(&c.points) {
            assert!(a.abs_diff_eq(*b, 1e-6));
        }
    }

    #[test]
    fn an_adjustment_moves_the_knot_and_its_handles_in_the_knot_frame() {
        let c = two_splines();
        // The knot's frame is turned 90° about z: its local +x is the curvenet's +y.
        let frame = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let mut p = c.points.clone();
        apply_adjustment(
            &c,
            &mut p,
            3,
            frame,
            &DMat4::from_translation(DVec3::new(0.5, 0.0, 0.0)),
        );
        for i in [2, 3, 4] {
            assert!(
                p[i].abs_diff_eq(c.points[i] + Vec3::new(0.0, 0.5, 0.0), 1e-6),
                "point {i}: {:?}",
                p[i]
            );
        }
        for i in [0, 1, 5, 6] {
            assert_eq!(p[i], c.points[i], "point {i} is not part of knot 3");
        }
        // A rotation about the knot swings its handles and leaves the knot where it is.
        let mut p = c.points.clone();
        apply_adjustment(
            &c,
            &mut p,
            3,
            DQuat::IDENTITY,
            &DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2),
        );
        assert!(p[3].abs_diff_eq(c.points[3], 1e-6));
        assert!(
            p[2].abs_diff_eq(Vec3::new(3.0, -1.0, 0.0), 1e-6),
            "{:?}",
            p[2]
        );
        assert!(
            p[4].abs_diff_eq(Vec3::new(3.0, 1.0, 0.0), 1e-6),
            "{:?}",
            p[4]
        );
    }

    #[test]
    fn a_knot_turns_by_its_bindings_method() {
        // Half on a joint turned 90° about x, half on one turned 90° about y.
        let (rx, ry) = (
            DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
        );
        let skinning = [DMat4::from_quat(rx), DMat4::from_quat(ry)];
        let influences =
            curvenet_model::Influences::new(&[0, 1], &[0.5, 0.5], 2, true, 1, None, 2).unwrap();
        let binding = |method| SkelBinding {
            skeleton: 0,
            influences: influences.clone(),
            geom_bind: DMat4::IDENTITY,
            joints: None,
            method,
        };
        let turned = |method| {
            let b = binding(method);
            knot_rotation(Some((&b, &skinning, &DMat4::IDENTITY)), 0)
        };
        // Dual quaternions blend rotations as normalised quaternions.
        let dq = turned(SkinningMethod::DualQuaternion);
        let nlerp = (rx + ry).normalize();
        assert!(dq.angle_between(nlerp) < 1e-6, "{dq} vs {nlerp}");
        // Linear blending averages the matrices, whose nearest rotation is another one.
        let lbs = turned(SkinningMethod::ClassicLinear);
        assert!(lbs.angle_between(nlerp) > 0.05, "{lbs}");
        let averaged = (DMat3::from_quat(rx) + DMat3::from_quat(ry)) * 0.5;
        assert!(lbs.angle_between(orthonormal(averaged)) < 1e-6);
    }

    #[test]
    fn orthonormalising_keeps_a_rotation_and_cleans_a_scale() {
        let q = DQuat::from_rotation_y(0.7);
        let r = orthonormal(DMat3::from_quat(q) * 3.0);
        assert!(r.abs_diff_eq(q, 1e-12) || r.abs_diff_eq(-q, 1e-12));
        assert_eq!(orthonormal(DMat3::ZERO), DQuat::IDENTITY);
    }
}
