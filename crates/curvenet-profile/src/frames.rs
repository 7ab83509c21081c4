//! Scaled frames on each side of every curve segment, and the deformation gradients they define
//! (de Goes et al. 2022, §4 and Appendix A).
//!
//! A curve alone says how far along it the surface stretches and where its tangent turns, but not
//! how the surface on either side of it tilts or widens. The curvenet does: at an intersection the
//! neighbouring curves span the surface between them. Each segment (two consecutive samples) gets
//! a tangent `t` and length `l`, and each of its two **sides** a normal `n` and a width `w`:
//!
//! * **At an intersection** with spokes `i` in counter-clockwise order (leaving tangents `tᵢ`,
//!   first-segment lengths `lᵢ`), the corner vector `cᵢ = tᵢ × tᵢ₊₁` spans the sector between
//!   spoke `i` and the next. Its unit `mᵢ` is the normal there; where the two tangents are nearly
//!   parallel (the bar of a T) the cross product carries no direction and the normal is taken from
//!   the neighbouring corners, `mᵢ ∝ cᵢ₊₁ + cᵢ₋₁`; if those cancel too, from the surface normal
//!   (`normal_at`). Spoke `i` has the sector `i` on its left and `i − 1` on its right:
//!   `nᵢ⁺ = mᵢ`, `nᵢ⁻ = mᵢ₋₁`, `wᵢ⁺ = lᵢ + |cᵢ|(lᵢ₊₁ − lᵢ)`, `wᵢ⁻ = lᵢ + |cᵢ₋₁|(lᵢ₋₁ − lᵢ)`. A
//!   curve *arriving* at an intersection walks against its spoke, so there its left and right swap.
//! * **Along a curve**, per side, the normal is parallel-transported from segment to segment by the
//!   smallest rotation taking `tⱼ` to `tⱼ₊₁`. From an intersection to an anchor the width stays the
//!   intersection's. Between two intersections the transported normal `Ωₖn₁` generally misses the
//!   far end's `nₖ` by a twist `θ = atan2((Ωₖn₁)·(nₖ × tₖ), (Ωₖn₁)·nₖ)`; segment `j` is turned by
//!   `αⱼθ` about its tangent, `αⱼ` its normalised arc length (at segment midpoints, 0 at the first
//!   segment and 1 at the last), and its width is `(1 − αⱼ)w₁ + αⱼwₖ`.
//! * **Isolated curves** (closed rings, anchor-to-anchor chains) have no neighbours. Their frames
//!   start from the surface normal at their first sample (`normal_at`) and are transported, with
//!   width equal to the segment length; the gradient ignores them (below).
//!
//! Then `b = n × t` (pointing into the curve's left), `h = √(l w)`, `B = [t b n]`,
//! `S = diag(l, w, h)`, and per segment side
//!
//! ```text
//! F = (B S)(B̆ S̆)⁻¹ = (l/l̆) t⊗t̆ + (w/w̆) b⊗b̆ + (h/h̆) n⊗n̆
//! ```
//!
//! with `˘` the rest pose. Both sides share the tangential part; they differ across the curve, and
//! that difference is the hinge: averaging the sides instead would bow the surface. For isolated
//! curves `F = (l/l̆) R(t̆ → t)`, the length ratio times the smallest rotation between the tangents
//! (so a twist about such a curve is not seen). Rest and posed frames are computed the same way,
//! each from its own pose: corner vectors and lengths from the posed samples give the posed side
//! normals and widths, transported along posed tangents. Only the counter-clockwise order is fixed
//! (from [`Topology`]).
//!
//! Choices this module makes where the method leaves room (each is documented where it is made):
//!
//! * **Corner orientation.** `tᵢ × tᵢ₊₁` points against the surface for a sector wider than a half
//!   turn (three curves fanned within a half-plane). Every corner vector is therefore oriented to
//!   agree with the fan normal `Σⱼ cⱼ`, which for a counter-clockwise fan always lies on the
//!   surface-normal side (sine is subadditive on `[0, π]`) and is computed from the pose itself;
//!   only if the fan normal vanishes is `normal_at` asked.
//! * **Near-parallel test.** `|cᵢ| <` [`NEAR_PARALLEL`].
//! * **Torsion branch.** `θ` is only known modulo a full turn. [`frames`] takes the principal value;
//!   [`frames_near`] takes the value nearest a reference's (the rest frames), so a curve whose rest
//!   twist is close to a half turn does not jump a full turn when posed.
//! * **A single segment between two intersections** takes `α = ½`: half of each end's frame.
//!
//! Output order: [`gradients`] returns one `F` per sample and side; [`SampleGradients::rows`]
//! stacks them as the solver's `f_c` — row `2k` is sample `k`'s left side, row `2k + 1` its right
//! side, each the nine entries of `F` in row-major order. Samples are numbered as in
//! [`crate::sampling`]; an interior sample averages its two segments per side, a curve's end
//! sample copies its one segment (each curve has its own end sample at an intersection).

use crate::analysis::{CurveEnd, Topology};
use crate::sampling::Sampling;
use glam::{DMat3, DVec3};

#[cfg(test)]
mod tests;

/// Below this `|tᵢ × tᵢ₊₁|` (about 1.1°) two spokes are treated as parallel.
pub const NEAR_PARALLEL: f64 = 0.02;

/// Why frames or gradients could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("the topology has {topology} curves but the sampling {sampling}")]
    CurveCount { topology: usize, sampling: usize },
    #[error("curve {curve} is closed in one of topology and sampling but not the other")]
    ClosedMismatch { curve: usize },
    #[error("{actual} sample positions given for {expected} samples")]
    PositionCount { expected: usize, actual: usize },
    #[error("sample {sample} is not finite")]
    NonFiniteSample { sample: usize },
    #[error("curve {curve} has {samples} samples, too few for a segment")]
    TooFewSamples { curve: usize, samples: usize },
    #[error("segment {segment} of curve {curve} has no length in this pose")]
    ZeroLengthSegment { curve: usize, segment: usize },
    #[error("intersection {intersection} lists curve {curve} as a spoke, but that curve does not end there")]
    BadSpoke { intersection: usize, curve: usize },
    #[error("curve {curve} ends at an intersection that does not list it (at its {}) ", if *at_end { "end" } else { "start" })]
    MissingSpoke { curve: usize, at_end: bool },
    #[error("no usable surface normal at sample {sample}, the start of isolated curve {curve}")]
    NoNormal { curve: usize, sample: usize },
    #[error("no usable surface normal at intersection {intersection} (knot {knot})")]
    NoIntersectionNormal { intersection: usize, knot: u32 },
    #[error("the normal of segment {segment} of curve {curve} is parallel to its tangent")]
    DegenerateNormal { curve: usize, segment: usize },
    #[error("curve {curve} differs between the frames being compared")]
    Mismatch { curve: usize },
    #[error("segment {segment} of curve {curve} has no length or width in the rest pose")]
    DegenerateRestFrame { curve: usize, segment: usize },
}

/// A side of a curve, looking along its walking direction with the surface normal up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// `+`: towards `n × t`.
    Left,
    /// `−`.
    Right,
}

/// A side's normal and width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideFrame {
    /// Unit, perpendicular to the segment's tangent.
    pub normal: DVec3,
    pub width: f64,
}

/// A segment's tangent and length, and the frame of each side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFrame {
    /// Unit, from the segment's first sample to its second.
    pub tangent: DVec3,
    pub length: f64,
    pub left: SideFrame,
    pub right: SideFrame,
}

impl SegmentFrame {
    pub fn side(&self, side: Side) -> &SideFrame {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }

    /// `b = n × t`: in the tangent plane of that side, pointing to the curve's left.
    pub fn binormal(&self, side: Side) -> DVec3 {
        self.side(side).normal.cross(self.tangent)
    }

    /// `h = √(l w)`: the scale along the normal, the geometric mean of the other two.
    pub fn height(&self, side: Side) -> f64 {
        (self.length * self.side(side).width).sqrt()
    }

    /// `B S = [t·l, b·w, n·h]` (columns).
    pub fn scaled_frame(&self, side: Side) -> DMat3 {
        let s = self.side(side);
        DMat3::from_cols(
            self.tangent * self.length,
            self.binormal(side) * s.width,
            s.normal * self.height(side),
        )
    }
}

/// The frames of one curve's segments.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveFrames {
    /// In walking order; for a closed curve the last joins the last sample to the first.
    pub segments: Vec<SegmentFrame>,
    pub closed: bool,
    /// No intersection at either end: the gradient is a stretch and a tangent turn only.
    pub isolated: bool,
    /// The twist `θ` spread along the curve, left and right side (zero unless both ends are
    /// intersections).
    pub torsion: [f64; 2],
}

impl CurveFrames {
    /// Samples of this curve.
    pub fn sample_count(&self) -> usize {
        if self.closed {
            self.segments.len()
        } else {
            self.segments.len() + 1
        }
    }
}

/// Per-segment, per-side frames of a curvenet in one pose; parallel to [`Topology::curves`].
#[derive(Clone, Debug, PartialEq)]
pub struct Frames {
    pub curves: Vec<CurveFrames>,
}

/// Frames for the sample `positions` (global order, as [`Sampling::positions`] returns) of one
/// pose. `normal_at(p)` gives the surface normal near `p` in this pose (any length); it is asked
/// for the first sample of each isolated curve and, rarely, at an intersection whose corner
/// vectors all cancel.
pub fn frames(
    topology: &Topology,
    sampling: &Sampling,
    positions: &[DVec3],
    normal_at: impl FnMut(DVec3) -> Option<DVec3>,
) -> Result<Frames, FrameError> {
    build(topology, sampling, positions, normal_at, None)
}

/// As [`frames`], taking each curve's twist on the branch nearest the twist in `reference`
/// (normally the rest frames), so poses near a half-turn twist stay continuous.
pub fn frames_near(
    topology: &Topology,
    sampling: &Sampling,
    positions: &[DVec3],
    normal_at: impl FnMut(DVec3) -> Option<DVec3>,
    reference: &Frames,
) -> Result<Frames, FrameError> {
    build(topology, sampling, positions, normal_at, Some(reference))
}

/// The rotation by `angle` about the unit `axis`, applied to `v` (Rodrigues).
fn rotate(v: DVec3, axis: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

/// `n` carried by the smallest rotation taking unit `from` to unit `to`.
fn transport(n: DVec3, from: DVec3, to: DVec3) -> DVec3 {
    let c = from.dot(to);
    let v = from.cross(to);
    if 1.0 + c < 1e-12 {
        // The tangent reverses (a cusp). A half turn about the normal itself reverses the tangent
        // and keeps the normal, which is the least arbitrary choice.
        return n;
    }
    n + v.cross(n) + v.cross(v.cross(n)) / (1.0 + c)
}

/// The smallest rotation taking unit `from` to unit `to`. Opposite vectors turn half way around
/// the coordinate axis least aligned with `from`, made perpendicular to it.
pub fn smallest_rotation(from: DVec3, to: DVec3) -> DMat3 {
    let c = from.dot(to);
    let v = from.cross(to);
    if 1.0 + c < 1e-12 {
        let a = from.abs();
        let e = if a.x <= a.y && a.x <= a.z {
            DVec3::X
        } else if a.y <= a.z {
            DVec3::Y
        } else {
            DVec3::Z
        };
        let u = (e - from * from.dot(e)).normalize_or_zero();
        return outer(u, u) * 2.0 - DMat3::IDENTITY;
    }
    let k = DMat3::from_cols(
        DVec3::new(0.0, v.z, -v.y),
        DVec3::new(-v.z, 0.0, v.x),
        DVec3::new(v.y, -v.x, 0.0),
    );
    DMat3::IDENTITY + k + k * k * (1.0 / (1.0 + c))
}

/// `a ⊗ b = a bᵀ`.
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// `n` made unit and perpendicular to unit `t`; `None` if it has no component off `t`.
fn perpendicular(n: DVec3, t: DVec3) -> Option<DVec3> {
    let n = n.normalize_or_zero();
    let p = n - t * n.dot(t);
    (p.length() > 1e-9).then(|| p.normalize())
}

/// `x` wrapped to `(−π, π]`.
fn wrap_angle(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = x - tau * (x / tau).round();
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

/// Segment tangents and lengths of every curve.
fn segments(
    sampling: &Sampling,
    positions: &[DVec3],
) -> Result<Vec<Vec<(DVec3, f64)>>, FrameError> {
    let mut out = Vec::with_capacity(sampling.curves.len());
    for (c, cs) in sampling.curves.iter().enumerate() {
        let pts = positions.get(cs.range()).ok_or(FrameError::PositionCount {
            expected: sampling.len(),
            actual: positions.len(),
        })?;
        let n = pts.len();
        if n < if cs.closed { 3 } else { 2 } {
            return Err(FrameError::TooFewSamples {
                curve: c,
                samples: n,
            });
        }
        let count = cs.segment_count();
        let mut segs = Vec::with_capacity(count);
        for j in 0..count {
            let d = pts[(j + 1) % n] - pts[j];
            let l = d.length();
            if !(l > 0.0 && l.is_finite()) {
                return Err(FrameError::ZeroLengthSegment {
                    curve: c,
                    segment: j,
                });
            }
            segs.push((d / l, l));
        }
        out.push(segs);
    }
    Ok(out)
}

/// A curve end's two side frames, in the curve's own left/right.
type EndFrames = [SideFrame; 2];

/// Corner normals and widths at every intersection, handed to the curves that meet there.
fn intersection_frames(
    topology: &Topology,
    sampling: &Sampling,
    positions: &[DVec3],
    segs: &[Vec<(DVec3, f64)>],
    normal_at: &mut impl FnMut(DVec3) -> Option<DVec3>,
) -> Result<Vec<[Option<EndFrames>; 2]>, FrameError> {
    let mut ends: Vec<[Option<EndFrames>; 2]> = vec![[None, None]; topology.curves.len()];
    for (i, x) in topology.intersections.iter().enumerate() {
        let bad = |curve| FrameError::BadSpoke {
            intersection: i,
            curve,
        };
        // Leaving tangent, first-segment length and position of each spoke.
        let mut spokes = Vec::with_capacity(x.spokes.len());
        for sp in &x.spokes {
            let curve = topology.curves.get(sp.curve).ok_or(bad(sp.curve))?;
            let end = if sp.at_end { curve.end } else { curve.start };
            if end != CurveEnd::Intersection(i) {
                return Err(bad(sp.curve));
            }
            // The sampling has as many curves as the topology, each with a segment at least
            // and its samples among `positions` ([`segments`] checked).
            let cs = &sampling.curves[sp.curve];
            let cseg = &segs[sp.curve];
            let (tangent, length, sample) = if sp.at_end {
                let (t, l) = cseg[cseg.len() - 1];
                (-t, l, cs.range().end - 1)
            } else {
                let (t, l) = cseg[0];
                (t, l, cs.first)
            };
            spokes.push((tangent, length, positions[sample]));
        }
        let k = spokes.len();
        if k == 0 {
            continue;
        }
        let at = |j: usize| spokes[j % k];
        let mut surface = None;
        let mut surface_normal = || -> Result<DVec3, FrameError> {
            if let Some(n) = surface {
                return Ok(n);
            }
            let n = normal_at(at(0).2)
                .filter(|n| n.is_finite() && n.length() > 0.0)
                .ok_or(FrameError::NoIntersectionNormal {
                    intersection: i,
                    knot: x.knot,
                })?
                .normalize();
            surface = Some(n);
            Ok(n)
        };

        let mut corners: Vec<DVec3> = (0..k).map(|j| at(j).0.cross(at(j + 1).0)).collect();
        let fan: DVec3 = corners.iter().sum();
        let up = if fan.length() > 1e-6 {
            fan
        } else {
            surface_normal()?
        };
        for c in &mut corners {
            if c.dot(up) < 0.0 {
                *c = -*c;
            }
        }
        let corner = |j: usize| corners[j % k];
        let mut normals = Vec::with_capacity(k);
        for j in 0..k {
            let c = corner(j);
            let m = if c.length() >= NEAR_PARALLEL {
                c.normalize()
            } else {
                let v = corner(j + 1) + corner(j + k - 1);
                if v.length() >= NEAR_PARALLEL {
                    v.normalize()
                } else {
                    surface_normal()?
                }
            };
            normals.push(m);
        }

        for (j, sp) in x.spokes.iter().enumerate() {
            let (prev, next) = ((j + k - 1) % k, (j + 1) % k);
            let l = at(j).1;
            let left = SideFrame {
                normal: normals[j],
                width: l + corner(j).length() * (at(next).1 - l),
            };
            let right = SideFrame {
                normal: normals[prev],
                width: l + corner(prev).length() * (at(prev).1 - l),
            };
            let slot = &mut ends[sp.curve][usize::from(sp.at_end)];
            if slot.is_some() {
                return Err(bad(sp.curve));
            }
            // Arriving at the intersection, the curve walks against its spoke.
            *slot = Some(if sp.at_end {
                [right, left]
            } else {
                [left, right]
            });
        }
    }
    Ok(ends)
}

fn build(
    topology: &Topology,
    sampling: &Sampling,
    positions: &[DVec3],
    mut normal_at: impl FnMut(DVec3) -> Option<DVec3>,
    reference: Option<&Frames>,
) -> Result<Frames, FrameError> {
    if topology.curves.len() != sampling.curves.len() {
        return Err(FrameError::CurveCount {
            topology: topology.curves.len(),
            sampling: sampling.curves.len(),
        });
    }
    if positions.len() != sampling.len() {
        return Err(FrameError::PositionCount {
            expected: sampling.len(),
            actual: positions.len(),
        });
    }
    if let Some(sample) = positions.iter().position(|p| !p.is_finite()) {
        return Err(FrameError::NonFiniteSample { sample });
    }
    for (c, (curve, cs)) in topology.curves.iter().zip(&sampling.curves).enumerate() {
        if curve.is_closed() != cs.closed {
            return Err(FrameError::ClosedMismatch { curve: c });
        }
    }
    let segs = segments(sampling, positions)?;
    let ends = intersection_frames(topology, sampling, positions, &segs, &mut normal_at)?;

    let mut curves = Vec::with_capacity(segs.len());
    for (c, ((curve, cs), seg)) in topology
        .curves
        .iter()
        .zip(&sampling.curves)
        .zip(&segs)
        .enumerate()
    {
        let [start, end] = ends[c];
        for (at_end, kind, frame) in [(false, curve.start, start), (true, curve.end, end)] {
            if matches!(kind, CurveEnd::Intersection(_)) && frame.is_none() {
                return Err(FrameError::MissingSpoke { curve: c, at_end });
            }
        }
        let tangents: Vec<DVec3> = seg.iter().map(|s| s.0).collect();
        let isolated = curve.is_isolated();
        let mut sides: [Vec<SideFrame>; 2] = [Vec::new(), Vec::new()];
        let mut torsion = [0.0; 2];
        if isolated {
            let n0 = normal_at(positions[cs.first])
                .filter(|n| n.is_finite())
                .ok_or(FrameError::NoNormal {
                    curve: c,
                    sample: cs.first,
                })?;
            let normals = transported(c, n0, &tangents, false)?;
            let side: Vec<SideFrame> = normals
                .into_iter()
                .zip(seg)
                .map(|(normal, &(_, width))| SideFrame { normal, width })
                .collect();
            sides = [side.clone(), side];
        } else {
            for (s, out) in sides.iter_mut().enumerate() {
                let a = start.map(|e| e[s]);
                let b = end.map(|e| e[s]);
                let reference_twist = match reference {
                    None => None,
                    Some(r) => Some(
                        r.curves
                            .get(c)
                            .map(|f| f.torsion[s])
                            .ok_or(FrameError::Mismatch { curve: c })?,
                    ),
                };
                let (frames, theta) = side_frames(c, seg, &tangents, a, b, reference_twist)?;
                *out = frames;
                torsion[s] = theta;
            }
        }
        let [left, right] = sides;
        let segments = seg
            .iter()
            .zip(left.into_iter().zip(right))
            .map(|(&(tangent, length), (left, right))| SegmentFrame {
                tangent,
                length,
                left,
                right,
            })
            .collect();
        curves.push(CurveFrames {
            segments,
            closed: cs.closed,
            isolated,
            torsion,
        });
    }
    Ok(Frames { curves })
}

/// `n0` made perpendicular to the first (or, `backward`, the last) tangent and carried along the
/// curve by parallel transport.
fn transported(
    curve: usize,
    n0: DVec3,
    tangents: &[DVec3],
    backward: bool,
) -> Result<Vec<DVec3>, FrameError> {
    let k = tangents.len();
    let order: Vec<usize> = if backward {
        (0..k).rev().collect()
    } else {
        (0..k).collect()
    };
    let mut out = vec![DVec3::ZERO; k];
    let mut previous: Option<(DVec3, DVec3)> = None;
    for j in order {
        let t = tangents[j];
        let n = match previous {
            None => perpendicular(n0, t),
            Some((pt, pn)) => {
                let moved = transport(pn, pt, t);
                // Re-projection keeps rounding from tilting the normal off the tangent over a
                // long curve.
                Some(perpendicular(moved, t).unwrap_or(moved))
            }
        }
        .ok_or(FrameError::DegenerateNormal { curve, segment: j })?;
        out[j] = n;
        previous = Some((t, n));
    }
    Ok(out)
}

/// One side of a non-isolated curve: transported normals, the twist between two intersections,
/// and widths. Returns the side frames and the twist `θ`.
fn side_frames(
    curve: usize,
    seg: &[(DVec3, f64)],
    tangents: &[DVec3],
    start: Option<SideFrame>,
    end: Option<SideFrame>,
    reference_twist: Option<f64>,
) -> Result<(Vec<SideFrame>, f64), FrameError> {
    let k = seg.len();
    let constant = |normals: Vec<DVec3>, width: f64| {
        normals
            .into_iter()
            .map(|normal| SideFrame { normal, width })
            .collect()
    };
    match (start, end) {
        (Some(a), None) => Ok((
            constant(transported(curve, a.normal, tangents, false)?, a.width),
            0.0,
        )),
        (None, Some(b)) => Ok((
            constant(transported(curve, b.normal, tangents, true)?, b.width),
            0.0,
        )),
        (Some(a), Some(b)) => {
            let mut normals = transported(curve, a.normal, tangents, false)?;
            // Every curve has a segment ([`segments`]).
            let last = k - 1;
            let t_k = tangents[last];
            let n_k = perpendicular(b.normal, t_k).ok_or(FrameError::DegenerateNormal {
                curve,
                segment: last,
            })?;
            let arrived = normals[last];
            let principal = arrived.dot(n_k.cross(t_k)).atan2(arrived.dot(n_k));
            let theta = match reference_twist {
                Some(r) => r + wrap_angle(principal - r),
                None => principal,
            };
            // Normalised arc length at segment midpoints: 0 on the first segment, 1 on the last.
            let mut mids = Vec::with_capacity(k);
            let mut s = 0.0;
            for &(_, l) in seg {
                mids.push(s + 0.5 * l);
                s += l;
            }
            let (s0, s1) = (mids[0], mids[last]);
            let mut out = Vec::with_capacity(k);
            for (j, n) in normals.iter_mut().enumerate() {
                let alpha = if s1 > s0 {
                    (mids[j] - s0) / (s1 - s0)
                } else {
                    0.5
                };
                let t = tangents[j];
                *n = rotate(*n, t, alpha * theta);
                out.push(SideFrame {
                    normal: *n,
                    width: (1.0 - alpha) * a.width + alpha * b.width,
                });
            }
            Ok((out, theta))
        }
        (None, None) => Err(FrameError::MissingSpoke {
            curve,
            at_end: false,
        }),
    }
}

/// The gradient of one side of one segment, rest frame `r` to posed frame `p`.
fn side_gradient(r: &SegmentFrame, p: &SegmentFrame, side: Side) -> DMat3 {
    let (rs, ps) = (r.side(side), p.side(side));
    outer(p.tangent, r.tangent) * (p.length / r.length)
        + outer(p.binormal(side), r.binormal(side)) * (ps.width / rs.width)
        + outer(ps.normal, rs.normal) * (p.height(side) / r.height(side))
}

/// Deformation gradients of one curve's segments.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveGradients {
    /// Per segment, left side.
    pub left: Vec<DMat3>,
    /// Per segment, right side.
    pub right: Vec<DMat3>,
    pub closed: bool,
}

/// `F` per segment side, from rest frames to posed frames of the same sampling.
pub fn segment_gradients(rest: &Frames, posed: &Frames) -> Result<Vec<CurveGradients>, FrameError> {
    if rest.curves.len() != posed.curves.len() {
        return Err(FrameError::Mismatch {
            curve: rest.curves.len().min(posed.curves.len()),
        });
    }
    let mut out = Vec::with_capacity(rest.curves.len());
    for (c, (r, p)) in rest.curves.iter().zip(&posed.curves).enumerate() {
        if r.segments.len() != p.segments.len() || r.closed != p.closed || r.isolated != p.isolated
        {
            return Err(FrameError::Mismatch { curve: c });
        }
        let mut g = CurveGradients {
            left: Vec::with_capacity(r.segments.len()),
            right: Vec::with_capacity(r.segments.len()),
            closed: r.closed,
        };
        for (j, (rs, ps)) in r.segments.iter().zip(&p.segments).enumerate() {
            let usable = |x: f64| x > 0.0 && x.is_finite();
            if !(usable(rs.length) && usable(rs.left.width) && usable(rs.right.width)) {
                return Err(FrameError::DegenerateRestFrame {
                    curve: c,
                    segment: j,
                });
            }
            if r.isolated {
                let f = smallest_rotation(rs.tangent, ps.tangent) * (ps.length / rs.length);
                g.left.push(f);
                g.right.push(f);
            } else {
                g.left.push(side_gradient(rs, ps, Side::Left));
                g.right.push(side_gradient(rs, ps, Side::Right));
            }
        }
        out.push(g);
    }
    Ok(out)
}

/// Per-sample, per-side deformation gradients: the solver's constraint values.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleGradients {
    /// By global sample index.
    pub left: Vec<DMat3>,
    /// By global sample index.
    pub right: Vec<DMat3>,
}

impl SampleGradients {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.left.len()
    }

    pub fn is_empty(&self) -> bool {
        self.left.is_empty()
    }

    pub fn get(&self, sample: usize, side: Side) -> Option<DMat3> {
        match side {
            Side::Left => self.left.get(sample).copied(),
            Side::Right => self.right.get(sample).copied(),
        }
    }

    /// The constraint index of a sample's side: `2k` for the left of sample `k`, `2k + 1` for
    /// its right.
    pub fn constraint_index(sample: usize, side: Side) -> usize {
        2 * sample + usize::from(side == Side::Right)
    }

    /// One `F` per constraint, in [`SampleGradients::constraint_index`] order — what the
    /// solver's harmonic step takes as `f_c`.
    pub fn constraints(&self) -> Vec<DMat3> {
        self.left
            .iter()
            .zip(&self.right)
            .flat_map(|(l, r)| [*l, *r])
            .collect()
    }

    /// `f_c`: `2 × samples` rows; row `2k` is sample `k`'s left `F`, row `2k + 1` its right,
    /// each in row-major order (`row[3r + c] = F[r][c]`).
    pub fn rows(&self) -> Vec<[f64; 9]> {
        self.left
            .iter()
            .zip(&self.right)
            .flat_map(|(l, r)| [l.transpose().to_cols_array(), r.transpose().to_cols_array()])
            .collect()
    }
}

/// Segment gradients remapped to samples, in global sample order: an interior sample averages the
/// segments before and after it (per side), an open curve's end sample copies its one segment.
pub fn remap_to_samples(curves: &[CurveGradients]) -> SampleGradients {
    let mut out = SampleGradients {
        left: Vec::new(),
        right: Vec::new(),
    };
    for g in curves {
        for (per_segment, dst) in [(&g.left, &mut out.left), (&g.right, &mut out.right)] {
            let k = per_segment.len();
            if k == 0 {
                continue;
            }
            let at = |j: usize| per_segment[j];
            if g.closed {
                for j in 0..k {
                    dst.push((at((j + k - 1) % k) + at(j)) * 0.5);
                }
            } else {
                dst.push(at(0));
                for j in 1..k {
                    dst.push((at(j - 1) + at(j)) * 0.5);
                }
                dst.push(at(k - 1));
            }
        }
    }
    out
}

/// Per-sample, per-side `F` from rest to posed frames (see [`segment_gradients`] and
/// [`remap_to_samples`]).
pub fn gradients(rest: &Frames, posed: &Frames) -> Result<SampleGradients, FrameError> {
    Ok(remap_to_samples(&segment_gradients(rest, posed)?))
}
