//! Sampling the curvenet into polylines, once, in the projection pose (de Goes et al. 2022, §4).
//!
//! Each spline gets
//!
//! ```text
//! segments = max(1, round(samplesPerSpline × controlPolygonLength / meanEdgeLength))
//! ```
//!
//! segments (rounded half away from zero), so the polyline is as fine as the mesh it will cut,
//! whatever the mesh's scale. The spline is refined uniformly in parameter, its arc length
//! integrated on each refined interval, and the samples placed at equal arc length; a spline's two
//! knots are always samples. The counts and the parameters are computed once, from the pose passed
//! to [`sample`], and then fixed: [`Sampling::positions`] evaluates every sample at the same
//! `(spline, parameter)` in any pose, so sample `i` is the same material point in every pose.
//!
//! Samples are numbered curve by curve in [`Topology::curves`] order and, within a curve, in its
//! walking order. A curve's samples run across its splines with each shared interior knot sampled
//! once. A knot where curves meet is sampled once *per curve end*: the two sides of every curve need
//! their own constraint values there. An isolated closed curve does not repeat its first sample at
//! the end (its last segment wraps around to the first sample); a curve that starts and ends at the
//! same knot — closed or a loop on one intersection — is given at least three segments so that no
//! segment doubles back on the one before it.

use crate::analysis::{checked_spline, Curve, SplineFault, Topology};
use curvenet_geom::CubicBezier;
use curvenet_model::Curvenet;
use glam::{DVec3, Vec3};
use std::ops::Range;

#[cfg(test)]
mod tests;

/// The most segments one spline may be given; beyond this the mean edge length is almost
/// certainly in other units than the curvenet.
pub const MAX_SEGMENTS_PER_SPLINE: usize = 100_000;

/// Why a curvenet could not be sampled or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SamplingError {
    #[error("samples per spline is {0}; it must be at least 1")]
    BadSamplesPerSpline(i32),
    #[error("the mean mesh edge length is {0}; it must be positive and finite")]
    BadEdgeLength(f64),
    #[error("spline {spline} would need {segments} segments, more than {max}; is the mean edge length in the curvenet's units?", max = MAX_SEGMENTS_PER_SPLINE)]
    TooManySegments { spline: usize, segments: f64 },
    #[error("spline {spline} is missing or names a control point outside the pool")]
    MissingSpline { spline: usize },
    #[error("control point {point} (used by spline {spline}) is not finite")]
    NonFinitePoint { spline: usize, point: u32 },
    #[error("spline {spline} has no arc length")]
    ZeroLengthSpline { spline: usize },
    #[error("curve {curve} has no splines")]
    EmptyCurve { curve: usize },
}

/// Where a sample sits: a spline and a parameter on it (in the spline's own direction, whatever
/// the direction the curve walks it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Index into [`Curvenet::splines`].
    pub spline: usize,
    /// Parameter in `[0, 1]`; exactly 0 or 1 at the spline's knots.
    pub t: f64,
    /// The control point this sample coincides with, if it is a knot.
    pub knot: Option<u32>,
}

/// The samples of one curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveSamples {
    /// In walking order.
    pub samples: Vec<Sample>,
    /// The last segment joins the last sample back to the first.
    pub closed: bool,
    /// Global index of the first sample.
    pub first: usize,
}

impl CurveSamples {
    /// Segments of this curve: one fewer than its samples, or as many when closed.
    pub fn segment_count(&self) -> usize {
        if self.closed {
            self.samples.len()
        } else {
            self.samples.len().saturating_sub(1)
        }
    }

    /// Global sample indices of this curve.
    pub fn range(&self) -> Range<usize> {
        self.first..self.first + self.samples.len()
    }
}

/// The fixed sampling of a curvenet.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampling {
    /// Segments given to each spline, by spline index.
    pub segments_per_spline: Vec<usize>,
    /// Parallel to [`Topology::curves`].
    pub curves: Vec<CurveSamples>,
}

impl Sampling {
    /// Total number of samples.
    pub fn len(&self) -> usize {
        self.curves.iter().map(|c| c.samples.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The samples in global order.
    pub fn samples(&self) -> impl Iterator<Item = &Sample> {
        self.curves.iter().flat_map(|c| c.samples.iter())
    }

    /// Every sample evaluated over `points` (the control-point pool in any pose), in global order.
    pub fn positions(
        &self,
        curvenet: &Curvenet,
        points: &[Vec3],
    ) -> Result<Vec<DVec3>, SamplingError> {
        let beziers = checked_beziers(curvenet, points)?;
        self.samples()
            .map(|s| {
                beziers
                    .get(s.spline)
                    .map(|b| b.eval(s.t))
                    .ok_or(SamplingError::MissingSpline { spline: s.spline })
            })
            .collect()
    }
}

/// The number of segments a spline with control polygon length `polygon` gets.
pub fn segment_count(
    samples_per_spline: i32,
    polygon: f64,
    mean_edge_length: f64,
) -> Result<usize, SamplingError> {
    if samples_per_spline < 1 {
        return Err(SamplingError::BadSamplesPerSpline(samples_per_spline));
    }
    if !(mean_edge_length > 0.0 && mean_edge_length.is_finite()) {
        return Err(SamplingError::BadEdgeLength(mean_edge_length));
    }
    let n = (f64::from(samples_per_spline) * polygon / mean_edge_length).round();
    // NaN (a non-finite polygon) fails this test too.
    if n.is_nan() || n > MAX_SEGMENTS_PER_SPLINE as f64 {
        return Err(SamplingError::TooManySegments {
            spline: 0,
            segments: n,
        });
    }
    Ok((n as usize).max(1))
}

/// Samples every curve of `topology` over `points` (the projection pose), with
/// `curvenet.samples_per_spline` and the mesh's mean edge length.
pub fn sample(
    curvenet: &Curvenet,
    topology: &Topology,
    points: &[Vec3],
    mean_edge_length: f64,
) -> Result<Sampling, SamplingError> {
    let beziers = checked_beziers(curvenet, points)?;
    let mut segments_per_spline = Vec::with_capacity(beziers.len());
    for (s, b) in beziers.iter().enumerate() {
        let n = segment_count(
            curvenet.samples_per_spline,
            b.control_polygon_length(),
            mean_edge_length,
        )
        .map_err(|e| match e {
            SamplingError::TooManySegments { segments, .. } => SamplingError::TooManySegments {
                spline: s,
                segments,
            },
            e => e,
        })?;
        segments_per_spline.push(n);
    }
    fold_free_loops(topology, &mut segments_per_spline)?;

    let mut params: Vec<Vec<f64>> = Vec::with_capacity(beziers.len());
    for (s, b) in beziers.iter().enumerate() {
        let n = segments_per_spline[s];
        params.push(
            arc_length_parameters(b, n).ok_or(SamplingError::ZeroLengthSpline { spline: s })?,
        );
    }

    let mut curves = Vec::with_capacity(topology.curves.len());
    let mut first = 0;
    for (c, curve) in topology.curves.iter().enumerate() {
        let samples = curve_samples(curvenet, c, curve, &params)?;
        let len = samples.len();
        curves.push(CurveSamples {
            samples,
            closed: curve.is_closed(),
            first,
        });
        first += len;
    }
    Ok(Sampling {
        segments_per_spline,
        curves,
    })
}

/// Gives a curve that comes back to its first knot at least three segments, so that none folds
/// onto the one before it: one more to each of its splines in turn.
fn fold_free_loops(
    topology: &Topology,
    segments_per_spline: &mut [usize],
) -> Result<(), SamplingError> {
    for (c, curve) in topology.curves.iter().enumerate() {
        if curve.start_knot != curve.end_knot {
            continue;
        }
        if curve.splines.is_empty() {
            return Err(SamplingError::EmptyCurve { curve: c });
        }
        let mut total: usize = curve
            .splines
            .iter()
            .map(|u| segments_per_spline.get(u.spline).copied().unwrap_or(0))
            .sum();
        let mut i = 0;
        while total < 3 {
            let u = curve.splines[i % curve.splines.len()];
            if let Some(n) = segments_per_spline.get_mut(u.spline) {
                *n += 1;
            }
            total += 1;
            i += 1;
        }
    }
    Ok(())
}

/// The samples of curve `c` in walking order, from each spline's parameters `params`.
fn curve_samples(
    curvenet: &Curvenet,
    c: usize,
    curve: &Curve,
    params: &[Vec<f64>],
) -> Result<Vec<Sample>, SamplingError> {
    if curve.splines.is_empty() {
        return Err(SamplingError::EmptyCurve { curve: c });
    }
    let mut samples = Vec::new();
    for (k, u) in curve.splines.iter().enumerate() {
        let ts = params
            .get(u.spline)
            .ok_or(SamplingError::MissingSpline { spline: u.spline })?;
        let ids = curvenet
            .splines
            .get(u.spline)
            .ok_or(SamplingError::MissingSpline { spline: u.spline })?;
        let (a, b) = crate::analysis::spline_ends(curvenet.basis, *ids);
        let last = ts.len().saturating_sub(1);
        let ordered: Box<dyn Iterator<Item = (usize, &f64)>> = if u.reversed {
            Box::new(ts.iter().enumerate().rev())
        } else {
            Box::new(ts.iter().enumerate())
        };
        // Each spline after the first starts on the knot the previous one ended on.
        for (j, &t) in ordered.skip(usize::from(k > 0)) {
            let knot = if j == 0 {
                Some(a)
            } else if j == last {
                Some(b)
            } else {
                None
            };
            samples.push(Sample {
                spline: u.spline,
                t,
                knot,
            });
        }
    }
    // A closed curve's last sample is its first.
    if curve.is_closed() {
        samples.pop();
    }
    Ok(samples)
}

/// Every spline's Bézier over `points`, checked ([`checked_spline`]).
fn checked_beziers(
    curvenet: &Curvenet,
    points: &[Vec3],
) -> Result<Vec<CubicBezier<DVec3>>, SamplingError> {
    (0..curvenet.splines.len())
        .map(|s| {
            checked_spline(curvenet, points, s).map_err(|fault| match fault {
                SplineFault::Missing | SplineFault::OutOfRange { .. } => {
                    SamplingError::MissingSpline { spline: s }
                }
                SplineFault::NonFinite { point } => {
                    SamplingError::NonFinitePoint { spline: s, point }
                }
            })
        })
        .collect()
}

fn speed(b: &CubicBezier<DVec3>, t: f64) -> f64 {
    b.derivative(t).length()
}

/// Five-point Gauss–Legendre nodes and weights on [-1, 1]. The speed of a cubic is the square root
/// of a quartic; on a straight spline it is a quadratic, which this rule integrates exactly.
const GAUSS5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// Arc length of `b` between parameters `a` and `c`.
fn arc(b: &CubicBezier<DVec3>, a: f64, c: f64) -> f64 {
    let (mid, half) = (0.5 * (a + c), 0.5 * (c - a));
    half * GAUSS5
        .iter()
        .map(|&(x, w)| w * speed(b, mid + half * x))
        .sum::<f64>()
}

/// Parameters of `n + 1` samples at equal arc length along `b`, from 0 to 1 inclusive. `None` when
/// the spline has no arc length.
fn arc_length_parameters(b: &CubicBezier<DVec3>, n: usize) -> Option<Vec<f64>> {
    // Uniform refinement in parameter; each interval's length by quadrature.
    let m = 8 * n + 16;
    let step = 1.0 / m as f64;
    let mut cumulative = Vec::with_capacity(m + 1);
    cumulative.push(0.0);
    let mut total = 0.0;
    for j in 0..m {
        total += arc(b, j as f64 * step, (j + 1) as f64 * step);
        cumulative.push(total);
    }
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let mut ts = Vec::with_capacity(n + 1);
    ts.push(0.0);
    for k in 1..n {
        let target = total * k as f64 / n as f64;
        // The refined interval holding the target, then a safeguarded Newton solve inside it.
        let j = cumulative
            .partition_point(|&s| s <= target)
            .saturating_sub(1)
            .min(m - 1);
        let (lo_s, hi_s) = (cumulative[j], cumulative[j + 1]);
        let (mut lo, mut hi) = (j as f64 * step, (j + 1) as f64 * step);
        let start = lo;
        let mut t = if hi_s > lo_s {
            lo + (target - lo_s) / (hi_s - lo_s) * step
        } else {
            lo
        };
        for _ in 0..60 {
            let g = lo_s + arc(b, start, t) - target;
            if g.abs() <= 1e-15 * total {
                break;
            }
            if g > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            let d = speed(b, t);
            let newton = t - g / d;
            t = if d > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= 1e-16 {
                break;
            }
        }
        ts.push(t);
    }
    ts.push(1.0);
    Some(ts)
}
