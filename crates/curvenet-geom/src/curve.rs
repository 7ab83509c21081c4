//! Cubic splines as curvenets store them: four control points per spline, in Bézier or
//! Catmull-Rom form. Catmull-Rom spans are converted to Bézier so every later stage (sampling,
//! splitting, frames) handles one representation.

use glam::{DVec3, Vec3};
use std::ops::{Add, Div, Mul, Sub};

/// A point or vector of 3-space in either precision: points are `f32` as USD stores them, and
/// the profile deformer's analysis works in `f64`. One Bézier serves both.
pub trait Vector:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Self::Scalar, Output = Self>
    + Div<Self::Scalar, Output = Self>
{
    type Scalar: Copy
        + From<f32>
        + Add<Output = Self::Scalar>
        + Sub<Output = Self::Scalar>
        + Mul<Output = Self::Scalar>;
    fn lerp(self, other: Self, t: Self::Scalar) -> Self;
    fn distance(self, other: Self) -> Self::Scalar;
}

impl Vector for Vec3 {
    type Scalar = f32;
    fn lerp(self, other: Vec3, t: f32) -> Vec3 {
        Vec3::lerp(self, other, t)
    }
    fn distance(self, other: Vec3) -> f32 {
        Vec3::distance(self, other)
    }
}

impl Vector for DVec3 {
    type Scalar = f64;
    fn lerp(self, other: DVec3, t: f64) -> DVec3 {
        DVec3::lerp(self, other, t)
    }
    fn distance(self, other: DVec3) -> f64 {
        DVec3::distance(self, other)
    }
}

/// A cubic Bézier segment: knot, tangent handle, tangent handle, knot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicBezier<V = Vec3>(pub [V; 4]);

fn scalar<V: Vector>(x: f32) -> V::Scalar {
    V::Scalar::from(x)
}

impl<V: Vector> CubicBezier<V> {
    /// The uniform Catmull-Rom span between `p[1]` and `p[2]`, as the Bézier that traces it.
    pub fn from_catmull_rom(p: [V; 4]) -> CubicBezier<V> {
        let six = scalar::<V>(6.0);
        CubicBezier([
            p[1],
            p[1] + (p[2] - p[0]) / six,
            p[2] - (p[3] - p[1]) / six,
            p[2],
        ])
    }

    /// The four Catmull-Rom control points whose middle span traces this curve exactly. Any
    /// cubic is a Catmull-Rom span: its ends are the knots and the outer points are set by the
    /// end tangents.
    pub fn to_catmull_rom(&self) -> [V; 4] {
        let [a, b, c, d] = self.0;
        let six = scalar::<V>(6.0);
        [d - (b - a) * six, a, d, a + (d - c) * six]
    }

    pub fn eval(&self, t: V::Scalar) -> V {
        let [a, b, c, d] = self.0;
        let s = scalar::<V>(1.0) - t;
        let three = scalar::<V>(3.0);
        a * (s * s * s) + b * (three * s * s * t) + c * (three * s * t * t) + d * (t * t * t)
    }

    pub fn derivative(&self, t: V::Scalar) -> V {
        let [a, b, c, d] = self.0;
        let s = scalar::<V>(1.0) - t;
        let (three, six) = (scalar::<V>(3.0), scalar::<V>(6.0));
        (b - a) * (three * s * s) + (c - b) * (six * s * t) + (d - c) * (three * t * t)
    }

    /// Length of the control polygon, an upper bound of the arc length that sets sample counts.
    pub fn control_polygon_length(&self) -> V::Scalar {
        let p = &self.0;
        p[0].distance(p[1]) + p[1].distance(p[2]) + p[2].distance(p[3])
    }

    /// de Casteljau split at `t`: the two halves trace the original curve exactly.
    pub fn split(&self, t: V::Scalar) -> (CubicBezier<V>, CubicBezier<V>) {
        let [a, b, c, d] = self.0;
        let ab = a.lerp(b, t);
        let bc = b.lerp(c, t);
        let cd = c.lerp(d, t);
        let abc = ab.lerp(bc, t);
        let bcd = bc.lerp(cd, t);
        let m = abc.lerp(bcd, t);
        (CubicBezier([a, ab, abc, m]), CubicBezier([m, bcd, cd, d]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> CubicBezier {
        CubicBezier([
            Vec3::ZERO,
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(3.0, 2.0, 1.0),
            Vec3::new(4.0, 0.0, 0.0),
        ])
    }

    #[test]
    fn ends_interpolate_and_tangents_point_at_handles() {
        let c = sample();
        assert_eq!(c.eval(0.0), c.0[0]);
        assert_eq!(c.eval(1.0), c.0[3]);
        assert!(c.derivative(0.0).abs_diff_eq((c.0[1] - c.0[0]) * 3.0, 1e-6));
    }

    #[test]
    fn split_halves_reproduce_the_curve() {
        let c = sample();
        let (l, r) = c.split(0.3);
        for i in 0..=10 {
            let u = i as f32 / 10.0;
            assert!(l.eval(u).abs_diff_eq(c.eval(0.3 * u), 1e-5));
            assert!(r.eval(u).abs_diff_eq(c.eval(0.3 + 0.7 * u), 1e-5));
        }
    }

    #[test]
    fn catmull_rom_passes_through_its_middle_points() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(3.0, 1.0, 0.0),
        ];
        let b = CubicBezier::from_catmull_rom(p);
        assert_eq!(b.eval(0.0), p[1]);
        assert_eq!(b.eval(1.0), p[2]);
        // Catmull-Rom tangent at p1 is (p2 - p0) / 2.
        assert!(b.derivative(0.0).abs_diff_eq((p[2] - p[0]) * 0.5, 1e-6));
    }

    #[test]
    fn catmull_rom_round_trips_and_doubles_agree_with_singles() {
        let c = sample();
        let back = CubicBezier::from_catmull_rom(c.to_catmull_rom());
        for (x, y) in back.0.iter().zip(&c.0) {
            assert!(x.abs_diff_eq(*y, 1e-5), "{x} vs {y}");
        }
        let d = CubicBezier(c.0.map(|p| p.as_dvec3()));
        for i in 0..=8 {
            let t = i as f32 / 8.0;
            let single = c.eval(t);
            let double = d.eval(f64::from(t));
            assert!(single.as_dvec3().abs_diff_eq(double, 1e-5));
            assert!(c
                .derivative(t)
                .as_dvec3()
                .abs_diff_eq(d.derivative(f64::from(t)), 1e-4));
        }
        assert!((f64::from(c.control_polygon_length()) - d.control_polygon_length()).abs() < 1e-5);
    }
}
