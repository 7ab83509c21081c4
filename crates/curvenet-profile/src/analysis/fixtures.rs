//! Small curvenets for the tests of this crate's analysis, sampling and frames.

use curvenet_model::{Basis, Curvenet};
use glam::Vec3;

/// A curvenet under construction: knots and straight or curved Bézier splines between them.
#[derive(Default)]
pub(crate) struct NetBuilder {
    pub points: Vec<Vec3>,
    pub splines: Vec<[u32; 4]>,
}

impl NetBuilder {
    pub fn knot(&mut self, p: Vec3) -> u32 {
        self.points.push(p);
        (self.points.len() - 1) as u32
    }

    /// A straight spline from knot `a` to knot `b`, handles at a third and two thirds, so its
    /// parameter is proportional to arc length.
    pub fn line(&mut self, a: u32, b: u32) -> usize {
        let (pa, pb) = (self.points[a as usize], self.points[b as usize]);
        self.curve(a, pa.lerp(pb, 1.0 / 3.0), pa.lerp(pb, 2.0 / 3.0), b)
    }

    /// A spline from knot `a` to knot `b` with the given handle positions.
    pub fn curve(&mut self, a: u32, h1: Vec3, h2: Vec3, b: u32) -> usize {
        let i1 = self.knot(h1);
        let i2 = self.knot(h2);
        self.splines.push([a, i1, i2, b]);
        self.splines.len() - 1
    }

    pub fn build(&self) -> Curvenet {
        net(self.points.clone(), self.splines.clone())
    }
}

pub(crate) fn net(points: Vec<Vec3>, splines: Vec<[u32; 4]>) -> Curvenet {
    let mut cn = Curvenet::new(Basis::Bezier);
    cn.points = points;
    cn.splines = splines;
    cn.samples_per_spline = 5;
    cn
}

/// A line from (−1, 0, 0) to (1, 0, 0) through knot 0 at the origin, with a loop on knot 0
/// (leaving up-right, through (0, 2, 0), back up-left): splines 0 and 1 the line, 2 and 3 the
/// loop.
pub(crate) fn looped() -> NetBuilder {
    let mut b = NetBuilder::default();
    let x = b.knot(Vec3::ZERO);
    let left = b.knot(Vec3::new(-1.0, 0.0, 0.0));
    let right = b.knot(Vec3::new(1.0, 0.0, 0.0));
    let top = b.knot(Vec3::new(0.0, 2.0, 0.0));
    b.line(left, x);
    b.line(x, right);
    b.curve(x, Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.5, 1.5, 0.0), top);
    b.curve(top, Vec3::new(-0.5, 1.5, 0.0), Vec3::new(-0.5, 0.5, 0.0), x);
    b
}

/// The plane's normal, for every knot.
pub(crate) fn up(_: u32, _: Vec3) -> Option<Vec3> {
    Some(Vec3::Z)
}

/// Knots at unit distance from the origin in the directions `degrees` (in the z = 0 plane), each
/// joined to a centre knot 0 by a straight spline (written from the outer knot inwards when
/// `inward[i]`). Returns the builder and the spline index of each direction.
pub(crate) fn star(degrees: &[f32], inward: &[bool]) -> (NetBuilder, Vec<usize>) {
    let mut b = NetBuilder::default();
    let c = b.knot(Vec3::ZERO);
    let mut splines = Vec::new();
    for (i, &d) in degrees.iter().enumerate() {
        // Cardinal directions exactly, so that stretches along an axis leave the others alone.
        let (s, co) = f64::from(d).to_radians().sin_cos();
        let snap = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x as f32 };
        let k = b.knot(Vec3::new(snap(co), snap(s), 0.0));
        splines.push(if inward.get(i).copied().unwrap_or(false) {
            b.line(k, c)
        } else {
            b.line(c, k)
        });
    }
    (b, splines)
}
