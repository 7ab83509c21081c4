//! Splitting a spline in two (thesis algorithms 6 and 7).

use crate::draw::spline_indices;
use crate::error::{AuthorError, End};
use crate::influences::blend;
use crate::net::{handle_slot, knot_slot, BoundCurvenet};
use curvenet_geom::{CubicBezier, Surface};
use glam::Vec3;

/// Where to split a spline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SplitAt {
    /// At curve parameter `t`, strictly between 0 and 1.
    Parameter(f32),
    /// At the curve point nearest to a position (the thesis' locator and nearestPointOnCurve).
    NearestTo(Vec3),
}

/// The result of a split.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// The new knot between the two halves.
    pub knot: u32,
    /// The first half: the split spline's index, now ending at `knot`.
    pub first: usize,
    /// The second half, appended after every existing spline.
    pub second: usize,
    /// The parameter of the original curve where it was split.
    pub t: f32,
}

/// Parameters within this of an end count as the end.
const END_PARAMETER: f32 = 1e-4;

impl BoundCurvenet {
    /// Splits spline `spline` in two with an exact de Casteljau subdivision: before projection the
    /// halves trace the original curve exactly. With a surface, the new knot then moves onto its
    /// closest surface point and its two handles move with it by the same offset, so the curve
    /// stays smooth through the knot. The first half keeps the spline's index; the second is
    /// appended. The new knot's binding blends its two ends' by the split parameter; its handles
    /// follow it; its width interpolates theirs.
    pub fn split(
        &mut self,
        surface: Option<&Surface>,
        spline: usize,
        at: SplitAt,
    ) -> Result<Split, AuthorError> {
        self.edit(|net| {
            net.check_spline(spline)?;
            let bez = net.bezier(spline);
            let t = match at {
                SplitAt::Parameter(t) => {
                    if !(t > 0.0 && t < 1.0) {
                        return Err(AuthorError::ParameterOutOfRange { spline, t });
                    }
                    t
                }
                SplitAt::NearestTo(p) => {
                    if !p.is_finite() {
                        return Err(AuthorError::NonFinite {
                            what: "split position",
                        });
                    }
                    let t = nearest_parameter(&CubicBezier(bez), p);
                    if t <= END_PARAMETER {
                        return Err(AuthorError::SplitAtEnd {
                            spline,
                            end: End::Start,
                        });
                    }
                    if t >= 1.0 - END_PARAMETER {
                        return Err(AuthorError::SplitAtEnd {
                            spline,
                            end: End::End,
                        });
                    }
                    t
                }
            };
            let (l, r) = CubicBezier(bez).split(t);
            let (mut l, mut r) = (l.0, r.0);
            if let Some(surface) = surface {
                let d = surface.closest(l[3])?.position - l[3];
                l[3] += d;
                l[2] += d;
                r[0] += d;
                r[1] += d;
            }
            let basis = net.basis();
            let idx = net.curvenet.splines[spline];
            let (k0, h0) = (
                idx[knot_slot(basis, End::Start)],
                idx[handle_slot(basis, End::Start)],
            );
            let (k3, h3) = (
                idx[knot_slot(basis, End::End)],
                idx[handle_slot(basis, End::End)],
            );
            let inf = blend(&[
                (net.influences.of_point(k0), 1.0 - t),
                (net.influences.of_point(k3), t),
            ]);
            let w = net.widths[k0 as usize] * (1.0 - t) + net.widths[k3 as usize] * t;
            let m = net.push_point(l[3], inf.clone(), w)?;
            let hl = net.push_point(l[2], inf.clone(), w)?;
            let hr = net.push_point(r[1], inf, w)?;
            net.curvenet.splines[spline] = spline_indices(basis, k0, h0, m, hl);
            let second = net.push_spline(spline_indices(basis, m, hr, k3, h3), Some(spline));
            net.write_bezier(spline, l);
            net.write_bezier(second, r);
            Ok(Split {
                knot: m,
                first: spline,
                second,
                t,
            })
        })
    }
}

/// The parameter of the point of `c` nearest to `p`: the best of 64 uniform samples, refined by
/// golden-section search between its neighbours.
pub fn nearest_parameter(c: &CubicBezier, p: Vec3) -> f32 {
    const N: usize = 64;
    let d = |t: f32| c.eval(t).distance_squared(p);
    let mut best = (0usize, f32::INFINITY);
    for i in 0..=N {
        let v = d(i as f32 / N as f32);
        if v < best.1 {
            best = (i, v);
        }
    }
    let mut lo = best.0.saturating_sub(1) as f32 / N as f32;
    let mut hi = (best.0 + 1).min(N) as f32 / N as f32;
    let g = 0.618_034_f32;
    let mut a = hi - g * (hi - lo);
    let mut b = lo + g * (hi - lo);
    let (mut fa, mut fb) = (d(a), d(b));
    for _ in 0..60 {
        if fa < fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = d(a);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = d(b);
        }
    }
    // The squared distance is flat at its minimum, so f32 golden-section search stops about
    // √ε short; Newton steps on its derivative (C(t) - p) · C'(t), which crosses zero steeply,
    // finish the job.
    let mut t = 0.5 * (lo + hi);
    let [p0, p1, p2, p3] = c.0;
    for _ in 0..4 {
        let d1 = c.derivative(t);
        let d2 = ((p2 - p1 * 2.0 + p0) * (1.0 - t) + (p3 - p2 * 2.0 + p1) * t) * 6.0;
        let r = c.eval(t) - p;
        let g = r.dot(d1);
        let gp = d1.dot(d1) + r.dot(d2);
        if gp.is_nan() || gp <= 0.0 {
            break;
        }
        let next = (t - g / gp).clamp(0.0, 1.0);
        if !next.is_finite() || d(next) > d(t) * (1.0 + 1e-6) {
            break;
        }
        t = next;
    }
    // The ends themselves may be nearer than any interior point.
    [(t, d(t)), (0.0, d(0.0)), (1.0, d(1.0))]
        .into_iter()
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map_or(t, |x| x.0)
}
