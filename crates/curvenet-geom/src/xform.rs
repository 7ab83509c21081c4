//! USD's matrix convention, in one place.
//!
//! USD multiplies row vectors from the left (`p' = p · M`, translation in the last row), so a
//! product `A · B` applies `A` first. glam multiplies column vectors (`p' = M · p`). Reading a
//! USD matrix's 16 values in storage order into glam's column-major constructor yields exactly the
//! transposed matrix glam needs, so no data is shuffled; only the order of products flips:
//! USD `A · B` is glam `B * A`.

use glam::{DMat4, DQuat, DVec3};

/// A USD `matrix4d` in storage (row-major) order as a glam matrix.
pub fn from_usd_rows(m: [f64; 16]) -> DMat4 {
    DMat4::from_cols_array(&m)
}

/// A glam matrix back in USD's storage order.
pub fn to_usd_rows(m: &DMat4) -> [f64; 16] {
    m.to_cols_array()
}

/// UsdSkel's joint transform from its components: scale, then rotate, then translate
/// (`UsdSkelMakeTransform`).
pub fn trs(translation: DVec3, rotation: DQuat, scale: DVec3) -> DMat4 {
    DMat4::from_scale_rotation_translation(scale, rotation, translation)
}

/// USD's interpolation of quaternions between two time samples (`GfSlerp`): along the shorter
/// arc, linear when the two are within 1e-5 of each other, and never normalised. Authored
/// quaternions that are not unit length (glTF converters write them) then interpolate to the
/// rotations UsdSkel poses joints with; a normalising slerp moves points by up to 1e-3 of the
/// mesh's size between samples.
pub fn slerp_as_usd(a: DQuat, b: DQuat, t: f64) -> DQuat {
    let mut cos = a.dot(b);
    let flip = cos < 0.0;
    if flip {
        cos = -cos;
    }
    let (s0, mut s1) = if 1.0 - cos > 1e-5 {
        let theta = cos.acos();
        let sin = theta.sin();
        (((1.0 - t) * theta).sin() / sin, (t * theta).sin() / sin)
    } else {
        (1.0 - t, t)
    };
    if flip {
        s1 = -s1;
    }
    a * s0 + b * s1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usd_slerp_follows_the_arc_and_keeps_the_length_it_is_given() {
        let a = DQuat::IDENTITY;
        let b = DQuat::from_rotation_x(1.2);
        let mid = slerp_as_usd(a, b, 0.5);
        assert!(mid.abs_diff_eq(DQuat::from_rotation_x(0.6), 1e-12));
        // The shorter arc: -b is the same rotation.
        assert!(slerp_as_usd(a, -b, 0.5).abs_diff_eq(mid, 1e-12));
        // Non-unit input stays non-unit, where a normalising slerp would not.
        let r = 1.003;
        let near = slerp_as_usd(a * r, DQuat::from_rotation_x(0.004) * r, 0.5);
        assert!((near.length() - r).abs() < 1e-5, "{}", near.length());
        assert_eq!(slerp_as_usd(a * r, b * r, 0.0), a * r);
        assert!(slerp_as_usd(a * r, b * r, 1.0).abs_diff_eq(b * r, 1e-12));
    }

    #[test]
    fn usd_translation_row_maps_to_glam_translation() {
        // USD: translation lives in the last row.
        let usd = [
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0, //
            5.0, 6.0, 7.0, 1.0,
        ];
        let m = from_usd_rows(usd);
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
        assert_eq!(to_usd_rows(&m), usd);
    }

    #[test]
    fn trs_scales_then_rotates_then_translates() {
        let q = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let m = trs(DVec3::new(1.0, 0.0, 0.0), q, DVec3::splat(2.0));
        let p = m.transform_point3(DVec3::new(1.0, 0.0, 0.0));
        assert!((p - DVec3::new(1.0, 2.0, 0.0)).length() < 1e-12);
    }
}
