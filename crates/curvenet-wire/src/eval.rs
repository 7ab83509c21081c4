//! One wire in one frame: its base curve R and deformed curve W prepared for fast queries
//! (polyline, inflated piece boxes, power-form coefficients), the refinement of the closest point
//! on R (guarded Newton steps on the cubic, bracketed fallback), and — compiled for tests — the
//! scalar reference of the whole evaluation (`closest`, `evaluate`): the formula one point at a
//! time, which `batch.rs` reproduces four points at a time and the tests compare bit for bit.

// `!(a < b)` is meant where it appears: a NaN must fail the test, not pass it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::batch::Power4;
use curvenet_geom::CubicBezier;
use glam::{Vec3A, Vec4};

/// Pieces a base curve is cut into for bounding (each gets its own inflated box).
pub(super) const PIECES: usize = 4;
/// Polyline segments per piece: one `Vec4` lane each, so one SIMD batch scans a piece.
pub(super) const SEGMENTS_PER_PIECE: usize = 4;
/// Polyline segments per base curve.
pub(super) const SEGMENTS: usize = PIECES * SEGMENTS_PER_PIECE;
/// Newton / bisection steps after the polyline scan; 2–3 Newton steps are the rule, the rest is
/// room for bisection (a segment halved 20 times is below f32 resolution in u).
const MAX_NEWTON: usize = 32;

/// A cubic in power form, `c0 + c1 u + c2 u² + c3 u³`: cheapest to evaluate with its derivatives.
#[derive(Clone, Copy, Debug)]
pub(super) struct Power {
    pub(super) c0: Vec3A,
    pub(super) c1: Vec3A,
    pub(super) c2: Vec3A,
    pub(super) c3: Vec3A,
}

impl Power {
    pub(super) fn from_bezier(b: &CubicBezier) -> Power {
        let [a, b, c, d] = b.0.map(Vec3A::from);
        Power {
            c0: a,
            c1: (b - a) * 3.0,
            c2: (a - b * 2.0 + c) * 3.0,
            c3: d - a + (b - c) * 3.0,
        }
    }

    #[inline]
    pub(super) fn eval(&self, u: f32) -> Vec3A {
        self.c0 + (self.c1 + (self.c2 + self.c3 * u) * u) * u
    }

    #[inline]
    pub(super) fn d1(&self, u: f32) -> Vec3A {
        self.c1 + (self.c2 * 2.0 + self.c3 * (3.0 * u)) * u
    }

    #[inline]
    pub(super) fn d2(&self, u: f32) -> Vec3A {
        self.c2 * 2.0 + self.c3 * (6.0 * u)
    }

    /// The tangent direction at `u` (not normalised), or `None` where the curve has none.
    /// Where the derivative vanishes (a handle on its knot makes `R′ = 0` at that end) the chord
    /// across `u ± 0.01` stands in: it points the way the curve leaves the degenerate point.
    #[cfg(test)]
    fn tangent(&self, u: f32, tiny2: f32) -> Option<Vec3A> {
        self.tangent_from(self.d1(u), u, tiny2)
    }

    /// [`tangent`](Self::tangent) given `t = R′(u)` already computed.
    #[inline]
    pub(super) fn tangent_from(&self, t: Vec3A, u: f32, tiny2: f32) -> Option<Vec3A> {
        if t.length_squared() > tiny2 {
            return Some(t);
        }
        let chord = self.eval((u + 0.01).min(1.0)) - self.eval((u - 0.01).max(0.0));
        (chord.length_squared() > tiny2 * 1e-4).then_some(chord)
    }
}

/// Four consecutive polyline segments of the base curve, structure-of-arrays, with the box that
/// bounds everything within reach of the curve piece they sample.
#[derive(Clone, Copy, Debug)]
pub(super) struct Piece {
    pub(super) lo: Vec3A,
    pub(super) hi: Vec3A,
    pub(super) ax: Vec4,
    pub(super) ay: Vec4,
    pub(super) az: Vec4,
    pub(super) dx: Vec4,
    pub(super) dy: Vec4,
    pub(super) dz: Vec4,
    pub(super) inv_len2: Vec4,
    /// Curve parameter at each segment's start.
    pub(super) u0: Vec4,
}

#[cfg(test)]
impl Piece {
    pub(super) fn holds(&self, p: Vec3A) -> bool {
        (p.cmpge(self.lo) & p.cmple(self.hi)).all()
    }
}

/// What evaluating one point against one wire found.
#[cfg(test)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Outcome {
    /// The point lies outside every inflated piece box: no closest-point query was made.
    Outside,
    /// The closest-point query was made and found the point out of reach (`d ≥ r`).
    OutOfReach,
    /// In reach: the wire's displacement ΔP and falloff F (> 0).
    InReach(Vec3A, f32),
}

/// The point of a base curve closest to a query point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Foot {
    pub(super) u: f32,
    /// R(u).
    pub(super) at: Vec3A,
    /// R′(u).
    pub(super) tangent: Vec3A,
    /// |R(u) − p|².
    pub(super) d2: f32,
}

/// A wire prepared for one frame.
#[derive(Clone, Debug)]
pub(super) struct FrameWire {
    /// Union of the piece boxes.
    pub(super) lo: Vec3A,
    pub(super) hi: Vec3A,
    pub(super) pieces: [Piece; PIECES],
    pub(super) base: Power,
    pub(super) deformed: Power,
    pub(super) base4: Power4,
    pub(super) deformed4: Power4,
    pub(super) radius2: f32,
    pub(super) inv_radius2: f32,
    /// `(r + ε)²` with ε the polyline's distance bound: beyond it the curve is out of reach.
    pub(super) poly_reach2: f32,
    /// The polyline's distance bound ε.
    pub(super) poly_eps: f32,
    pub(super) scale_minus_one: f32,
    pub(super) base_tiny2: f32,
    pub(super) deformed_tiny2: f32,
}

/// atan2(y, x) for y ≥ 0, in [0, π], to f32 precision (Cephes' `atanf` polynomial after
/// reducing the ratio to [−tan π/8, tan π/8]); libm's general `atan2f` costs several times more
/// and this runs once per point and wire in reach.
#[cfg(test)]
pub(super) fn atan2_upper(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let (num, den, swap) = if y > ax {
        (ax, y, true)
    } else {
        (y, ax, false)
    };
    if !(den > 0.0) {
        return 0.0;
    }
    let t = num / den;
    let (base, z) = if t > 0.414_213_57 {
        (FRAC_PI_4, (t - 1.0) / (t + 1.0))
    } else {
        (0.0, t)
    };
    let z2 = z * z;
    let a = base
        + (((8.053_744_5e-2 * z2 - 1.387_768_6e-1) * z2 + 1.997_771_1e-1) * z2 - 3.333_295e-1)
            * z2
            * z
        + z;
    let a = if swap { FRAC_PI_2 - a } else { a };
    if x < 0.0 {
        PI - a
    } else {
        a
    }
}

/// `(sin ψ, cos ψ)` for ψ in [0, π/2] (clamped), by Taylor polynomials to x¹¹ and x¹², whose
/// truncation error there is below 6e-8 and 7e-9.
#[cfg(test)]
pub(super) fn sin_cos_quadrant(psi: f32) -> (f32, f32) {
    let x = psi.clamp(0.0, std::f32::consts::FRAC_PI_2);
    let x2 = x * x;
    // Horner on the Taylor series, with reciprocals as constants (a division costs 10× a product).
    let s = x
        * (1.0
            - x2 * (1.0 / 6.0)
                * (1.0
                    - x2 * (1.0 / 20.0)
                        * (1.0
                            - x2 * (1.0 / 42.0)
                                * (1.0 - x2 * (1.0 / 72.0) * (1.0 - x2 * (1.0 / 110.0))))));
    let c = 1.0
        - x2 * 0.5
            * (1.0
                - x2 * (1.0 / 12.0)
                    * (1.0
                        - x2 * (1.0 / 30.0)
                            * (1.0
                                - x2 * (1.0 / 56.0)
                                    * (1.0 - x2 * (1.0 / 90.0) * (1.0 - x2 * (1.0 / 132.0))))));
    (s, c)
}

/// Largest distance between a cubic Bézier and its chord polyline of `n` uniform segments:
/// on a parameter interval of length h a curve is within h²/8 · max|C″| of its chord, and C″ is
/// linear in u between 6(a − 2b + c) and 6(b − 2c + d).
fn polyline_error(b: &CubicBezier, n: usize) -> f32 {
    let [a, b, c, d] = b.0;
    let m2 = (a - b * 2.0 + c).length().max((b - c * 2.0 + d).length());
    let h = 1.0 / n as f32;
    h * h / 8.0 * 6.0 * m2
}

/// The squared length below which a derivative of this curve counts as zero.
fn tiny2(b: &CubicBezier) -> f32 {
    let l = b.control_polygon_length() * 1e-6;
    l * l
}

impl FrameWire {
    /// Prepares a wire from its base and deformed segments, drop-off `radius` (> 0) and `scale`.
    pub(super) fn new(
        base: &CubicBezier,
        deformed: &CubicBezier,
        radius: f32,
        scale: f32,
    ) -> FrameWire {
        let power = Power::from_bezier(base);
        let deformed_power = Power::from_bezier(deformed);
        // The polyline (its ends are the knots exactly).
        let mut samples: [Vec3A; SEGMENTS + 1] =
            std::array::from_fn(|i| power.eval(i as f32 / SEGMENTS as f32));
        samples[SEGMENTS] = base.0[3].into();
        // Float slack on the inflation: what is computed as within r of the curve must be inside.
        let max_abs = base
            .0
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        let inflate = Vec3A::splat(radius * (1.0 + 1e-5) + max_abs * 1e-6);
        let mut lo = Vec3A::splat(f32::INFINITY);
        let mut hi = Vec3A::splat(f32::NEG_INFINITY);
        let pieces = std::array::from_fn(|k| {
            // The piece's Bézier control points bound it (convex hull property).
            let t0 = k as f32 / PIECES as f32;
            let t1 = (k + 1) as f32 / PIECES as f32;
            let (_, right) = base.split(t0);
            let (piece, _) = right.split((t1 - t0) / (1.0 - t0));
            let mut plo = Vec3A::splat(f32::INFINITY);
            let mut phi = Vec3A::splat(f32::NEG_INFINITY);
            for &p in &piece.0 {
                plo = plo.min(p.into());
                phi = phi.max(p.into());
            }
            // The polyline points are on the curve piece, so inside its hull already; include
            // them anyway so rounding in `split` cannot leave a sample outside.
            for s in &samples[k * SEGMENTS_PER_PIECE..=(k + 1) * SEGMENTS_PER_PIECE] {
                plo = plo.min(*s);
                phi = phi.max(*s);
            }
            plo -= inflate;
            phi += inflate;
            lo = lo.min(plo);
            hi = hi.max(phi);
            let i0 = k * SEGMENTS_PER_PIECE;
            let a: [Vec3A; SEGMENTS_PER_PIECE] = std::array::from_fn(|j| samples[i0 + j]);
            let d: [Vec3A; SEGMENTS_PER_PIECE] =
                std::array::from_fn(|j| samples[i0 + j + 1] - samples[i0 + j]);
            let lane = |f: fn(Vec3A) -> f32, v: &[Vec3A; SEGMENTS_PER_PIECE]| {
                Vec4::new(f(v[0]), f(v[1]), f(v[2]), f(v[3]))
            };
            let inv = |d: Vec3A| {
                let l2 = d.length_squared();
                if l2 > 0.0 {
                    1.0 / l2
                } else {
                    0.0
                }
            };
            Piece {
                lo: plo,
                hi: phi,
                ax: lane(|v| v.x, &a),
                ay: lane(|v| v.y, &a),
                az: lane(|v| v.z, &a),
                dx: lane(|v| v.x, &d),
                dy: lane(|v| v.y, &d),
                dz: lane(|v| v.z, &d),
                inv_len2: lane(inv, &d),
                u0: Vec4::new(0.0, 1.0, 2.0, 3.0) * (1.0 / SEGMENTS as f32)
                    + Vec4::splat(i0 as f32 / SEGMENTS as f32),
            }
        });
        let poly_eps = polyline_error(base, SEGMENTS) * (1.0 + 1e-5) + radius * 1e-6;
        let reach = radius + poly_eps + radius * 1e-5;
        FrameWire {
            lo,
            hi,
            pieces,
            base: power,
            deformed: deformed_power,
            base4: Power4::new(&power),
            deformed4: Power4::new(&deformed_power),
            radius2: radius * radius,
            inv_radius2: 1.0 / (radius * radius),
            poly_reach2: reach * reach,
            poly_eps,
            scale_minus_one: scale - 1.0,
            base_tiny2: tiny2(base),
            deformed_tiny2: tiny2(deformed),
        }
    }

    /// Whether `p` is inside the union of the piece boxes (the first, cheapest test).
    #[cfg(test)]
    pub(super) fn holds(&self, p: Vec3A) -> bool {
        (p.cmpge(self.lo) & p.cmple(self.hi)).all()
    }

    /// The inflated piece boxes, `(min, max)`.
    pub(super) fn piece_boxes(&self) -> impl Iterator<Item = (Vec3A, Vec3A)> + '_ {
        self.pieces.iter().map(|p| (p.lo, p.hi))
    }

    /// The foot of `p` on the base curve (closest parameter u, R(u), R′(u), |R(u) − p|²), or
    /// `None` when no piece box holds `p` or the polyline is beyond reach (then so is the curve)
    /// — the second value says whether a query (polyline scan) was made.
    #[cfg(test)]
    pub(super) fn closest(&self, p: Vec3A) -> (Option<Foot>, bool) {
        let px = Vec4::splat(p.x);
        let py = Vec4::splat(p.y);
        let pz = Vec4::splat(p.z);
        // Only segments of pieces whose box holds p are scanned: a piece whose inflated box does
        // not hold p is farther than r from it, so cannot hold the foot of a point in reach.
        let inside: [bool; PIECES] = std::array::from_fn(|k| self.pieces[k].holds(p));
        if !inside.iter().any(|&i| i) {
            return (None, false);
        }
        let seg: [(Vec4, Vec4); PIECES] = std::array::from_fn(|k| {
            let piece = &self.pieces[k];
            if !inside[k] {
                return (Vec4::INFINITY, Vec4::ZERO);
            }
            let rx = px - piece.ax;
            let ry = py - piece.ay;
            let rz = pz - piece.az;
            let t = ((rx * piece.dx + ry * piece.dy + rz * piece.dz) * piece.inv_len2)
                .max(Vec4::ZERO)
                .min(Vec4::ONE);
            let ex = rx - t * piece.dx;
            let ey = ry - t * piece.dy;
            let ez = rz - t * piece.dz;
            (
                ex * ex + ey * ey + ez * ez,
                piece.u0 + t * (1.0 / SEGMENTS as f32),
            )
        });
        let seg_d2 = seg.map(|s| s.0);
        let seg_u = seg.map(|s| s.1);
        let lanes = |v: [glam::BVec4A; PIECES]| {
            v.iter().enumerate().fold(0u32, |m, (q, b)| {
                m | (b.bitmask() << (SEGMENTS_PER_PIECE * q))
            })
        };
        let d_min = seg_d2[0]
            .min(seg_d2[1])
            .min(seg_d2[2].min(seg_d2[3]))
            .min_element();
        if !(d_min < self.poly_reach2) {
            return (None, true);
        }
        let k = lanes(seg_d2.map(|v| v.cmple(Vec4::splat(d_min)))).trailing_zeros() as usize;
        let u_of = |j: usize| seg_u[j / SEGMENTS_PER_PIECE][j % SEGMENTS_PER_PIECE];
        let mut best = self.refine(p, u_of(k));
        // Another basin can only hold a nearer point if its polyline comes within ε of the best
        // distance found (the polyline is within ε of the curve): refine those too, so the
        // closest point is the global one. Segments next to the best share its bracket.
        let limit = best.d2.sqrt() + self.poly_eps;
        let neighbours = if k == 0 { 0b11 } else { 0b111 << (k - 1) };
        let mut others = lanes(seg_d2.map(|v| v.cmplt(Vec4::splat(limit * limit)))) & !neighbours;
        while others != 0 {
            let j = others.trailing_zeros() as usize;
            others &= others - 1;
            let other = self.refine(p, u_of(j));
            if other.d2 < best.d2 {
                best = other;
            }
        }
        (Some(best), true)
    }

    /// Refines the polyline's parameter `u0` to the nearest local minimum of
    /// g(u) = |R(u) − p|² / 2: first a bracket [lo, hi] one segment either side of `u0` is walked
    /// (a few segments at most) until g′ changes sign from − to + inside it or it reaches an end
    /// of the curve; then Newton steps on g′ = 0 inside the bracket, which shrinks with the sign
    /// of g′, with bisection wherever Newton would leave it or g is not convex. Returns
    /// `(u, R(u), |R(u) − p|²)`.
    #[inline]
    pub(super) fn refine(&self, p: Vec3A, u0: f32) -> Foot {
        // Fast path: plain Newton from u0, kept only while it stays within a segment of u0 on a
        // convex stretch of g and converges in a few steps — the rule on curvenet splines.
        let h = 1.0 / SEGMENTS as f32;
        let (lo, hi) = ((u0 - h).max(0.0), (u0 + h).min(1.0));
        let mut u = u0;
        for _ in 0..4 {
            let c = self.base.eval(u);
            let diff = c - p;
            let d1 = self.base.d1(u);
            let g2 = d1.length_squared() + diff.dot(self.base.d2(u));
            if !(g2 > 0.0) {
                break;
            }
            let step = diff.dot(d1) / g2;
            if step.abs() < 1e-7 {
                return Foot {
                    u,
                    at: c,
                    tangent: d1,
                    d2: diff.length_squared(),
                };
            }
            u -= step;
            if !(u >= lo && u <= hi) {
                break;
            }
        }
        self.refine_bracketed(p, u0)
    }

    /// [`refine`](Self::refine)'s general case.
    #[inline(never)]
    pub(super) fn refine_bracketed(&self, p: Vec3A, u0: f32) -> Foot {
        let h = 1.0 / SEGMENTS as f32;
        let gp = |u: f32| (self.base.eval(u) - p).dot(self.base.d1(u));
        let at = |u: f32| {
            let c = self.base.eval(u);
            Foot {
                u,
                at: c,
                tangent: self.base.d1(u),
                d2: (c - p).length_squared(),
            }
        };
        let (mut lo, mut hi) = ((u0 - h).max(0.0), (u0 + h).min(1.0));
        let (mut glo, mut ghi) = (gp(lo), gp(hi));
        let mut bracketed = false;
        for _ in 0..4 {
            if glo < 0.0 && ghi > 0.0 {
                bracketed = true;
                break;
            }
            // Walk towards decreasing distance: left if g′ ≥ 0 at both ends (or at a maximum of
            // the distance inside, when the left end is nearer), right otherwise.
            let left = if glo >= 0.0 && ghi >= 0.0 {
                true
            } else if glo <= 0.0 && ghi <= 0.0 {
                false
            } else {
                at(lo).d2 <= at(hi).d2
            };
            if left {
                if lo == 0.0 {
                    return at(0.0);
                }
                (hi, ghi) = (lo, glo);
                lo = (lo - h).max(0.0);
                glo = gp(lo);
            } else {
                if hi == 1.0 {
                    return at(1.0);
                }
                (lo, glo) = (hi, ghi);
                hi = (hi + h).min(1.0);
                ghi = gp(hi);
            }
        }
        if !bracketed {
            // Still no sign change (a curve folding on itself): the best sampled candidate.
            let best = [at(u0), at(lo), at(hi)];
            return best
                .into_iter()
                .fold(best[0], |a, b| if b.d2 < a.d2 { b } else { a });
        }
        let mut u = u0.clamp(lo, hi);
        for _ in 0..MAX_NEWTON {
            let diff = self.base.eval(u) - p;
            let d1 = self.base.d1(u);
            let g1 = diff.dot(d1);
            if g1 < 0.0 {
                lo = u;
            } else if g1 > 0.0 {
                hi = u;
            } else {
                break;
            }
            let g2 = d1.length_squared() + diff.dot(self.base.d2(u));
            if g2 > 0.0 {
                let step = g1 / g2;
                if step.abs() < 1e-7 {
                    break; // the next correction is below f32 resolution in u
                }
                let newton = u - step;
                if newton > lo && newton < hi {
                    u = newton;
                    continue;
                }
            }
            u = 0.5 * (lo + hi);
            if hi - lo < 1e-7 {
                break;
            }
        }
        at(u)
    }

    /// The falloff and displacement of `p` by this wire alone (Singh and Fiume §3): scale about
    /// R(u) by 1 + (s − 1)F, rotate by `rotation`·F·θ about R(u) (θ the angle from R′(u) to
    /// W′(u), axis R′ × W′), translate by F·(W(u) − R(u)).
    #[cfg(test)]
    pub(super) fn evaluate(&self, p: Vec3A, rotation: f32) -> Outcome {
        if !self.holds(p) {
            return Outcome::Outside;
        }
        let (found, queried) = self.closest(p);
        let Some(Foot {
            u,
            at: r_u,
            tangent: r_tangent,
            d2,
        }) = found
        else {
            return if queried {
                Outcome::OutOfReach
            } else {
                Outcome::Outside
            };
        };
        if !(d2 < self.radius2) {
            return Outcome::OutOfReach;
        }
        let x = 1.0 - d2 * self.inv_radius2;
        let f = x * x;
        if !(f > 0.0) {
            return Outcome::OutOfReach;
        }
        let v = p - r_u;
        // Each term is a difference from P, so with s = 1, θ = 0 and W = R it is exactly zero.
        let scaled = v * (self.scale_minus_one * f);
        let vs = v + scaled;
        let mut dp = scaled + (self.deformed.eval(u) - r_u) * f;
        if rotation != 0.0 {
            if let (Some(tr), Some(tw)) = (
                self.base.tangent_from(r_tangent, u, self.base_tiny2),
                self.deformed.tangent(u, self.deformed_tiny2),
            ) {
                let n = tr.cross(tw);
                let sin = n.length();
                let cos = tr.dot(tw);
                let axis_angle = if sin > 0.0 {
                    Some((n / sin, atan2_upper(sin, cos)))
                } else if cos < 0.0 {
                    // Opposite tangents: every axis normal to R′ turns it onto W′; take one.
                    Some((
                        tr.normalize().any_orthonormal_vector(),
                        std::f32::consts::PI,
                    ))
                } else {
                    None
                };
                if let Some((axis, theta)) = axis_angle {
                    // Rodrigues, with 1 − cos φ = 2 sin²(φ/2) for accuracy at small angles.
                    let (sh, ch) = sin_cos_quadrant(0.5 * rotation * f * theta);
                    dp += axis.cross(vs) * (2.0 * sh * ch)
                        + (axis * axis.dot(vs) - vs) * (2.0 * sh * sh);
                }
            }
        }
        Outcome::InReach(dp, f)
    }
}
