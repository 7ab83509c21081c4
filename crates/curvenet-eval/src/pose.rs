//! Posing skeletons and curvenets at one time code.

use curvenet_model::{Curvenet, Influences};
use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};

/// A skeleton at one time code: skinning transforms (bind → posed, skeleton space) and where the
/// skeleton prim sits in the world.
pub(crate) struct SkelPose {
    pub skinning: Vec<DMat4>,
    pub to_world: DMat4,
}

/// The rotation part of knot `k`'s blended skinning transform, orthonormalised, in the curvenet's
/// space: the frame an adjustment's rotate and translate are expressed in, so that an animator's
/// "up" turns with the joint that carries the knot.
pub(crate) fn knot_rotation(
    influences: Option<(&Influences, &[DMat4], &DMat4, &DMat4)>,
    k: usize,
) -> DQuat {
    let Some((infl, skinning, geom_bind, post)) = influences else {
        return DQuat::IDENTITY;
    };
    let (idx, w) = infl.of_point(k);
    let mut blended = DMat3::ZERO;
    for (&j, &w) in idx.iter().zip(w) {
        if let Some(m) = skinning.get(j as usize) {
            blended += DMat3::from_mat4(*post * *m * *geom_bind) * f64::from(w);
        }
    }
    orthonormal(blended)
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
    fn orthonormalising_keeps_a_rotation_and_cleans_a_scale() {
        let q = DQuat::from_rotation_y(0.7);
        let r = orthonormal(DMat3::from_quat(q) * 3.0);
        assert!(r.abs_diff_eq(q, 1e-12) || r.abs_diff_eq(-q, 1e-12));
        assert_eq!(orthonormal(DMat3::ZERO), DQuat::IDENTITY);
    }
}
