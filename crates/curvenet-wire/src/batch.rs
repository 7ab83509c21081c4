//! Four points against one wire at once: the evaluation of `eval.rs` with the points in the
//! lanes of `Vec4`s (structure of arrays), which is where the deformer spends its time.
//!
//! Every lane computes exactly what the scalar reference ([`FrameWire::evaluate`]) computes for
//! its point, with the same operations in the same order, and nothing in a lane depends on the
//! other lanes (work is skipped only where its result would be masked out anyway). So a pair's
//! result does not depend on which points share its batch — which is what keeps the culled and
//! unculled paths bit-for-bit equal — and the rare branches of the scalar code (bracketed
//! refinement, a second basin, a vanishing tangent, opposite tangents) run lane by lane through
//! the scalar code itself.

use super::eval::{FrameWire, Power, PIECES, SEGMENTS, SEGMENTS_PER_PIECE};
use glam::{BVec4A, Mat4, Vec3A, Vec4};
use std::ops::{Add, Mul, Sub};

/// Four 3-vectors, one per lane.
#[derive(Clone, Copy, Debug)]
pub(super) struct V3 {
    pub(super) x: Vec4,
    pub(super) y: Vec4,
    pub(super) z: Vec4,
}

impl V3 {
    pub(super) const ZERO: V3 = V3 {
        x: Vec4::ZERO,
        y: Vec4::ZERO,
        z: Vec4::ZERO,
    };

    fn splat(v: Vec3A) -> V3 {
        V3 {
            x: Vec4::splat(v.x),
            y: Vec4::splat(v.y),
            z: Vec4::splat(v.z),
        }
    }

    /// Transposes four points into lanes (eight shuffles, through `Mat4::transpose`).
    pub(super) fn from_points(p: &[Vec3A; 4]) -> V3 {
        let m = Mat4::from_cols(
            p[0].extend(0.0),
            p[1].extend(0.0),
            p[2].extend(0.0),
            p[3].extend(0.0),
        )
        .transpose();
        V3 {
            x: m.x_axis,
            y: m.y_axis,
            z: m.z_axis,
        }
    }

    pub(super) fn lane(&self, i: usize) -> Vec3A {
        Vec3A::new(self.x[i], self.y[i], self.z[i])
    }

    fn set_lane(&mut self, i: usize, v: Vec3A) {
        self.x[i] = v.x;
        self.y[i] = v.y;
        self.z[i] = v.z;
    }

    /// `(x·x′ + y·y′) + z·z′`, glam's order for `Vec3A::dot`.
    #[inline]
    fn dot(self, o: V3) -> Vec4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The same products and differences as glam's `Vec3A::cross`.
    #[inline]
    fn cross(self, o: V3) -> V3 {
        V3 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }

    #[inline]
    fn select(m: BVec4A, a: V3, b: V3) -> V3 {
        V3 {
            x: Vec4::select(m, a.x, b.x),
            y: Vec4::select(m, a.y, b.y),
            z: Vec4::select(m, a.z, b.z),
        }
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline]
    fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline]
    fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl Mul<Vec4> for V3 {
    type Output = V3;
    #[inline]
    fn mul(self, s: Vec4) -> V3 {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

/// [`Power`] with its coefficients broadcast, evaluated at four parameters.
#[derive(Clone, Copy, Debug)]
pub(super) struct Power4 {
    c0: V3,
    c1: V3,
    c2: V3,
    c3: V3,
    /// `c2 * 2`, as the scalar derivatives compute it (exactly).
    two_c2: V3,
}

impl Power4 {
    pub(super) fn new(p: &Power) -> Power4 {
        Power4 {
            c0: V3::splat(p.c0),
            c1: V3::splat(p.c1),
            c2: V3::splat(p.c2),
            c3: V3::splat(p.c3),
            two_c2: V3::splat(p.c2 * 2.0),
        }
    }

    #[inline]
    fn eval(&self, u: Vec4) -> V3 {
        self.c0 + (self.c1 + (self.c2 + self.c3 * u) * u) * u
    }

    #[inline]
    fn d1(&self, u: Vec4) -> V3 {
        self.c1 + (self.two_c2 + self.c3 * (Vec4::splat(3.0) * u)) * u
    }

    #[inline]
    fn d2(&self, u: Vec4) -> V3 {
        self.two_c2 + self.c3 * (Vec4::splat(6.0) * u)
    }
}

/// Square root lane by lane (glam has none for `Vec4`; LLVM turns this into one `sqrtps`).
#[inline]
fn sqrt4(v: Vec4) -> Vec4 {
    Vec4::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt(), v.w.sqrt())
}

/// [`super::eval::atan2_upper`] lane by lane, the branches turned into selects.
#[inline]
fn atan2_upper4(y: Vec4, x: Vec4) -> Vec4 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let ax = x.abs();
    let swap = y.cmpgt(ax);
    let num = Vec4::select(swap, ax, y);
    let den = Vec4::select(swap, y, ax);
    let t = num / den;
    let reduce = t.cmpgt(Vec4::splat(0.414_213_57));
    let one = Vec4::ONE;
    let z = Vec4::select(reduce, (t - one) / (t + one), t);
    let base = Vec4::select(reduce, Vec4::splat(FRAC_PI_4), Vec4::ZERO);
    let z2 = z * z;
    let a = base
        + (((Vec4::splat(8.053_744_5e-2) * z2 - Vec4::splat(1.387_768_6e-1)) * z2
            + Vec4::splat(1.997_771_1e-1))
            * z2
            - Vec4::splat(3.333_295e-1))
            * z2
            * z
        + z;
    let a = Vec4::select(swap, Vec4::splat(FRAC_PI_2) - a, a);
    let a = Vec4::select(x.cmplt(Vec4::ZERO), Vec4::splat(PI) - a, a);
    Vec4::select(den.cmpgt(Vec4::ZERO), a, Vec4::ZERO)
}

/// [`super::eval::sin_cos_quadrant`] lane by lane.
#[inline]
fn sin_cos_quadrant4(psi: Vec4) -> (Vec4, Vec4) {
    let x = psi
        .max(Vec4::ZERO)
        .min(Vec4::splat(std::f32::consts::FRAC_PI_2));
    let x2 = x * x;
    let k = |c: f32| Vec4::splat(c);
    let one = Vec4::ONE;
    let s = x
        * (one
            - x2 * k(1.0 / 6.0)
                * (one
                    - x2 * k(1.0 / 20.0)
                        * (one
                            - x2 * k(1.0 / 42.0)
                                * (one - x2 * k(1.0 / 72.0) * (one - x2 * k(1.0 / 110.0))))));
    let c = one
        - x2 * k(0.5)
            * (one
                - x2 * k(1.0 / 12.0)
                    * (one
                        - x2 * k(1.0 / 30.0)
                            * (one
                                - x2 * k(1.0 / 56.0)
                                    * (one - x2 * k(1.0 / 90.0) * (one - x2 * k(1.0 / 132.0))))));
    (s, c)
}

/// What four evaluations found, lane by lane.
#[derive(Clone, Copy, Debug)]
pub(super) struct Lanes {
    /// A closest-point query was made (the point is inside a piece box).
    pub(super) queried: BVec4A,
    /// The point is within reach (F > 0); `dp` and `f` hold only there.
    pub(super) in_reach: BVec4A,
    pub(super) dp: V3,
    pub(super) f: Vec4,
}

impl Lanes {
    /// Per lane `(ΔP, F)` as `(x, y, z, F)` (a transpose).
    pub(super) fn columns(&self) -> [Vec4; 4] {
        let m = Mat4::from_cols(self.dp.x, self.dp.y, self.dp.z, self.f).transpose();
        [m.x_axis, m.y_axis, m.z_axis, m.w_axis]
    }
}

/// The lanes set in `m`, lowest first.
#[inline]
fn lanes_of(m: BVec4A) -> impl Iterator<Item = usize> {
    let mut bits = m.bitmask();
    std::iter::from_fn(move || {
        if bits == 0 {
            return None;
        }
        let i = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        Some(i)
    })
}

impl FrameWire {
    /// [`FrameWire::evaluate`] for four points (repeat one to fill a batch; lanes are
    /// independent).
    #[inline(never)]
    pub(super) fn evaluate4(&self, pts: &[Vec3A; 4], rotation: f32) -> Lanes {
        let p = V3::from_points(pts);
        let no = BVec4A::splat(false);
        let mut out = Lanes {
            queried: no,
            in_reach: no,
            dp: V3::ZERO,
            f: Vec4::ZERO,
        };
        let inside: [BVec4A; PIECES] = std::array::from_fn(|k| {
            let (lo, hi) = (self.pieces[k].lo, self.pieces[k].hi);
            p.x.cmpge(Vec4::splat(lo.x))
                & p.x.cmple(Vec4::splat(hi.x))
                & p.y.cmpge(Vec4::splat(lo.y))
                & p.y.cmple(Vec4::splat(hi.y))
                & p.z.cmpge(Vec4::splat(lo.z))
                & p.z.cmple(Vec4::splat(hi.z))
        });
        let queried = inside[0] | inside[1] | inside[2] | inside[3];
        out.queried = queried;
        if !queried.any() {
            return out;
        }

        // Polyline scan, segment by segment, each lane masked to its own pieces, keeping the
        // first nearest segment (as the scalar scan does).
        let h = 1.0 / SEGMENTS as f32;
        let mut seg_d2 = [Vec4::INFINITY; SEGMENTS];
        let mut seg_u = [Vec4::ZERO; SEGMENTS];
        let (mut best_d2, mut best_u, mut best_i) = (Vec4::INFINITY, Vec4::ZERO, Vec4::ZERO);
        for (k, piece) in self.pieces.iter().enumerate() {
            if !inside[k].any() {
                continue;
            }
            for j in 0..SEGMENTS_PER_PIECE {
                let rx = p.x - Vec4::splat(piece.ax[j]);
                let ry = p.y - Vec4::splat(piece.ay[j]);
                let rz = p.z - Vec4::splat(piece.az[j]);
                let (dx, dy, dz) = (
                    Vec4::splat(piece.dx[j]),
                    Vec4::splat(piece.dy[j]),
                    Vec4::splat(piece.dz[j]),
                );
                let t = ((rx * dx + ry * dy + rz * dz) * Vec4::splat(piece.inv_len2[j]))
                    .max(Vec4::ZERO)
                    .min(Vec4::ONE);
                let ex = rx - t * dx;
                let ey = ry - t * dy;
                let ez = rz - t * dz;
                let i = k * SEGMENTS_PER_PIECE + j;
                let d2 = Vec4::select(inside[k], ex * ex + ey * ey + ez * ez, Vec4::INFINITY);
                let su = Vec4::splat(piece.u0[j]) + t * h;
                let closer = d2.cmplt(best_d2);
                best_d2 = Vec4::select(closer, d2, best_d2);
                best_u = Vec4::select(closer, su, best_u);
                best_i = Vec4::select(closer, Vec4::splat(i as f32), best_i);
                seg_d2[i] = d2;
                seg_u[i] = su;
            }
        }
        let valid = queried & best_d2.cmplt(Vec4::splat(self.poly_reach2));
        if !valid.any() {
            return out;
        }

        // Newton from the polyline's parameter (the scalar `refine` fast path).
        let base4 = &self.base4;
        let lo = (best_u - Vec4::splat(h)).max(Vec4::ZERO);
        let hi = (best_u + Vec4::splat(h)).min(Vec4::ONE);
        let mut u = best_u;
        let mut active = valid;
        let mut slow = no;
        // A lane that is done keeps its u, so the last pass recomputes its foot exactly: the
        // foot of every lane is what the last pass evaluated.
        let (mut fc, mut ft, mut fe) = (V3::ZERO, V3::ZERO, Vec4::INFINITY);
        for _ in 0..4 {
            if !active.any() {
                break;
            }
            let c = base4.eval(u);
            let diff = c - p;
            let d1 = base4.d1(u);
            let g2 = d1.dot(d1) + diff.dot(base4.d2(u));
            let convex = g2.cmpgt(Vec4::ZERO);
            let step = diff.dot(d1) / g2;
            let done = active & convex & step.abs().cmplt(Vec4::splat(1e-7));
            (fc, ft, fe) = (c, d1, diff.dot(diff));
            let next = u - step;
            let kept = next.cmpge(lo) & next.cmple(hi);
            let failed = active & !done & (!convex | !kept);
            slow |= failed;
            active = active & !done & !failed;
            u = Vec4::select(active, next, u);
        }
        let mut fu = u;
        slow |= active;
        for i in lanes_of(slow) {
            let foot = self.refine_bracketed(pts[i], best_u[i]);
            fu[i] = foot.u;
            fc.set_lane(i, foot.at);
            ft.set_lane(i, foot.tangent);
            fe[i] = foot.d2;
        }
        // A second basin (see `closest`): lanes where another segment comes within ε.
        let limit = sqrt4(fe) + Vec4::splat(self.poly_eps);
        let limit2 = limit * limit;
        let limit2 = Vec4::select(valid, limit2, Vec4::ZERO);
        for (i, (&d2, &su)) in seg_d2.iter().zip(&seg_u).enumerate() {
            if !inside[i / SEGMENTS_PER_PIECE].any() {
                continue; // not scanned: infinitely far for every lane
            }
            let far = (best_i - Vec4::splat(i as f32)).abs().cmpgt(Vec4::ONE);
            for l in lanes_of(d2.cmplt(limit2) & far) {
                let other = self.refine(pts[l], su[l]);
                if other.d2 < fe[l] {
                    fu[l] = other.u;
                    fc.set_lane(l, other.at);
                    ft.set_lane(l, other.tangent);
                    fe[l] = other.d2;
                }
            }
        }

        // Falloff and displacement.
        let x = Vec4::ONE - fe * Vec4::splat(self.inv_radius2);
        let f = x * x;
        let reach = valid & fe.cmplt(Vec4::splat(self.radius2)) & f.cmpgt(Vec4::ZERO);
        out.in_reach = reach;
        if !reach.any() {
            return out;
        }
        let v = p - fc;
        let scaled = v * (Vec4::splat(self.scale_minus_one) * f);
        let vs = v + scaled;
        let mut dp = scaled + (self.deformed4.eval(fu) - fc) * f;
        if rotation != 0.0 {
            let mut tr = ft;
            let mut tw = self.deformed4.d1(fu);
            let mut turn = reach;
            // Vanishing derivatives: the scalar fallback (chord) lane by lane.
            let tiny = tr.dot(tr).cmple(Vec4::splat(self.base_tiny2))
                | tw.dot(tw).cmple(Vec4::splat(self.deformed_tiny2));
            for l in lanes_of(tiny & reach) {
                let a = self.base.tangent_from(tr.lane(l), fu[l], self.base_tiny2);
                let b = self
                    .deformed
                    .tangent_from(tw.lane(l), fu[l], self.deformed_tiny2);
                match (a, b) {
                    (Some(a), Some(b)) => {
                        tr.set_lane(l, a);
                        tw.set_lane(l, b);
                    }
                    _ => turn.set(l, false),
                }
            }
            let n = tr.cross(tw);
            let sin = sqrt4(n.dot(n));
            let cos = tr.dot(tw);
            let parallel = sin.cmple(Vec4::ZERO);
            let mut axis = V3 {
                x: n.x / sin,
                y: n.y / sin,
                z: n.z / sin,
            };
            let mut theta = atan2_upper4(sin, cos);
            // Parallel tangents do not turn; opposite ones turn half a turn about some normal.
            for l in lanes_of(parallel & turn) {
                if cos[l] < 0.0 {
                    axis.set_lane(l, tr.lane(l).normalize().any_orthonormal_vector());
                    theta[l] = std::f32::consts::PI;
                } else {
                    turn.set(l, false);
                }
            }
            let (sh, ch) = sin_cos_quadrant4(Vec4::splat(0.5 * rotation) * f * theta);
            let two_sh = Vec4::splat(2.0) * sh;
            let turned =
                dp + (axis.cross(vs) * (two_sh * ch) + (axis * axis.dot(vs) - vs) * (two_sh * sh));
            dp = V3::select(turn, turned, dp);
        }
        out.dp = dp;
        out.f = f;
        out
    }
}
