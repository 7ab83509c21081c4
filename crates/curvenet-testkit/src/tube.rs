//! Tubes and cylinders.

use crate::lerp_steps;
use curvenet_geom::PolyMesh;
use glam::{DVec3, Vec3};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The precision a [`Tube`] is computed in: `f32` or `f64` (then rounded to `f32` for a mesh).
pub trait Real:
    Copy
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    const ZERO: Self;
    const HALF: Self;
    const TAU: Self;
    /// The glam vector of this precision.
    type Vec3: Copy;
    fn from_u32(n: u32) -> Self;
    fn cos(self) -> Self;
    fn sin(self) -> Self;
    fn to_f32(self) -> f32;
    fn vec3(x: Self, y: Self, z: Self) -> Self::Vec3;
    /// Rounded to `f32`, coordinate by coordinate.
    fn to_vec3(v: Self::Vec3) -> Vec3;
}

// The two impls differ only in their types.
macro_rules! real {
    ($t:ident, $v:ty) => {
        impl Real for $t {
            const ZERO: $t = 0.0;
            const HALF: $t = 0.5;
            const TAU: $t = std::$t::consts::TAU;
            type Vec3 = $v;
            fn from_u32(n: u32) -> $t {
                n as $t
            }
            fn cos(self) -> $t {
                $t::cos(self)
            }
            fn sin(self) -> $t {
                $t::sin(self)
            }
            fn to_f32(self) -> f32 {
                self as f32
            }
            fn vec3(x: $t, y: $t, z: $t) -> $v {
                <$v>::new(x, y, z)
            }
            fn to_vec3(v: $v) -> Vec3 {
                Vec3::new(v.x as f32, v.y as f32, v.z as f32)
            }
        }
    };
}
real!(f32, Vec3);
real!(f64, DVec3);

/// The axis a [`Tube`] runs along. Point `i` of a ring is at angle `a = τ i / around`:
/// `(r cos a, r sin a, t)` about z, `(r cos a, t, r sin a)` about y.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    Y,
    Z,
}

/// A tube of `around` quads around and `rings` along an axis: `rings + 1` rings of points, ring
/// by ring; point `i` of ring `j` is point `j · around + i`. By default about z, radius 1, from
/// `t = 0` to `1`. Faces face outwards.
///
/// ```
/// use curvenet_testkit::{Axis, Tube};
/// let m = Tube::new(8, 2).axis(Axis::Y).span(-1.0, 1.0).mirror_x().mesh();
/// assert_eq!((m.points.len(), m.face_counts.len()), (24, 16));
/// assert_eq!(m.points[2].x, -m.points[6].x); // angles a and π − a: exact mirror images
/// ```
pub struct Tube<T: Real = f32> {
    around: u32,
    heights: Vec<T>,
    radius: Box<dyn Fn(T) -> T>,
    axis: Axis,
    staggered: bool,
    mirror_x: bool,
}

impl Tube<f32> {
    /// `around` quads around and `rings` along, computed in `f32`.
    pub fn new(around: u32, rings: u32) -> Tube<f32> {
        Tube::with_precision(around, rings)
    }
}

impl Tube<f64> {
    /// `around` quads around and `rings` along, computed in `f64` (a mesh rounds to `f32` last).
    pub fn new_f64(around: u32, rings: u32) -> Tube<f64> {
        Tube::with_precision(around, rings)
    }
}

impl<T: Real> Tube<T> {
    fn with_precision(around: u32, rings: u32) -> Tube<T> {
        let one = T::from_u32(1);
        Tube {
            around,
            heights: (0..=rings)
                .map(|j| lerp_steps(T::ZERO, one, j, rings))
                .collect(),
            radius: Box::new(move |_| one),
            axis: Axis::Z,
            staggered: false,
            mirror_x: false,
        }
    }

    /// Rings evenly from `t = lo` to `hi` (integer weights, as [`crate::Grid`]).
    pub fn span(self, lo: T, hi: T) -> Tube<T> {
        let rings = self.rings();
        Tube {
            heights: (0..=rings).map(|j| lerp_steps(lo, hi, j, rings)).collect(),
            ..self
        }
    }

    /// Rings at exactly these heights (one more than the quads along), for spacings [`span`]
    /// does not give.
    ///
    /// [`span`]: Tube::span
    pub fn heights(self, heights: impl IntoIterator<Item = T>) -> Tube<T> {
        Tube {
            heights: heights.into_iter().collect(),
            ..self
        }
    }

    pub fn radius(self, r: T) -> Tube<T> {
        self.profile(move |_| r)
    }

    /// A surface of revolution: radius `radius(t)` at height `t`.
    pub fn profile(self, radius: impl Fn(T) -> T + 'static) -> Tube<T> {
        Tube {
            radius: Box::new(radius),
            ..self
        }
    }

    pub fn axis(self, axis: Axis) -> Tube<T> {
        Tube { axis, ..self }
    }

    /// Turns every odd ring by half a quad, so the points of consecutive rings interleave.
    pub fn staggered(self) -> Tube<T> {
        Tube {
            staggered: true,
            ..self
        }
    }

    /// Makes every ring exactly symmetric about x = 0 in floating point: the point at angle
    /// `π − a` gets the negated x of the one at `a` (and x = 0 at ±π/2). Needs an even `around`.
    pub fn mirror_x(self) -> Tube<T> {
        assert!(
            self.around.is_multiple_of(2),
            "mirror_x needs an even `around`"
        );
        Tube {
            mirror_x: true,
            ..self
        }
    }

    fn rings(&self) -> u32 {
        self.heights.len().saturating_sub(1) as u32
    }

    /// The ring points, ring by ring, in `T`'s precision.
    pub fn points(&self) -> Vec<T::Vec3> {
        let n = self.around as usize;
        let mut points = Vec::with_capacity(n * self.heights.len());
        let mut ring = Vec::with_capacity(n);
        for (j, &t) in self.heights.iter().enumerate() {
            let half = self.staggered && j % 2 == 1;
            let r = (self.radius)(t);
            ring.clear();
            ring.extend((0..self.around).map(|i| {
                let i = if half {
                    T::from_u32(i) + T::HALF
                } else {
                    T::from_u32(i)
                };
                let a = T::TAU * i / T::from_u32(self.around);
                (r * a.cos(), r * a.sin())
            }));
            if self.mirror_x {
                for i in 0..n {
                    // The index at angle π − a (for a half-turned ring, one quad less).
                    let m = (n / 2 + n - i - usize::from(half)) % n;
                    if i == m {
                        ring[i].0 = T::ZERO;
                    } else if i < m {
                        ring[m] = (-ring[i].0, ring[i].1);
                    }
                }
            }
            points.extend(ring.iter().map(|&(c, s)| match self.axis {
                Axis::Z => T::vec3(c, s, t),
                Axis::Y => T::vec3(c, t, s),
            }));
        }
        points
    }

    /// The side quads, ring by ring and around, wound outwards.
    pub fn quads(&self) -> Vec<[u32; 4]> {
        let n = self.around;
        let mut quads = Vec::with_capacity((n * self.rings()) as usize);
        for j in 0..self.rings() {
            for i in 0..n {
                let (a, b) = (j * n + i, j * n + (i + 1) % n);
                quads.push(match self.axis {
                    Axis::Z => [a, b, b + n, a + n],
                    // (cos, t, sin) turns the other way about the axis.
                    Axis::Y => [a, a + n, b + n, b],
                });
            }
        }
        quads
    }

    /// The open tube.
    pub fn mesh(&self) -> PolyMesh {
        let quads = self.quads();
        PolyMesh {
            points: self.points().into_iter().map(T::to_vec3).collect(),
            face_counts: vec![4; quads.len()],
            face_indices: quads.into_iter().flatten().collect(),
        }
    }

    /// The tube closed by a triangle fan about a centre point at each end (bottom, then top;
    /// the centres follow the ring points). Fans rather than one polygon keep each cap vertex
    /// coupled to its neighbours only.
    pub fn capped(&self) -> PolyMesh {
        let mut m = self.mesh();
        let (n, rings) = (self.around, self.rings());
        let z_up = self.axis == Axis::Z;
        for (j, bottom) in [(0, true), (rings, false)] {
            let t = self.heights[j as usize];
            let c = m.points.len() as u32;
            m.points.push(T::to_vec3(match self.axis {
                Axis::Z => T::vec3(T::ZERO, T::ZERO, t),
                Axis::Y => T::vec3(T::ZERO, t, T::ZERO),
            }));
            for i in 0..n {
                let (a, b) = (j * n + i, j * n + (i + 1) % n);
                m.face_counts.push(3);
                m.face_indices
                    .extend(if bottom == z_up { [c, b, a] } else { [c, a, b] });
            }
        }
        m
    }
}
