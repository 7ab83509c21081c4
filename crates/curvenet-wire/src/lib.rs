//! The wire deformer (Singh and Fiume 1998, with Maya's parameters), layered on skinning.
//!
//! Each spline of a curvenet is one wire. Its **base** curve R is the spline as the rig alone
//! poses it (knots skinned by their joint binding); its **deformed** curve W is the same plus the
//! animator's adjustments. Every frame, each mesh point P (already skinned) is displaced by the
//! wires within reach of it:
//!
//! * u = the parameter of the point of R closest to P, d = |P − R(u)|, r = the spline's drop-off;
//! * F = f(d / r) with f(x) = (1 − x²)² on [0, 1), 0 beyond ([`falloff`]); only F > 0 counts;
//! * one wire's displacement: scale P about R(u) by 1 + (s − 1)F, then rotate it about R(u) by
//!   ρ·F·θ around R′(u) × W′(u), θ the angle from R′(u) to W′(u) and ρ = `rotation`, then
//!   translate it by F·(W(u) − R(u)); ΔPᵢ = the result − P;
//! * several wires: ΔP = (1 − c)·Σ wᵢ ΔPᵢ / Σ wᵢ + c·Σ ΔPᵢ with c = `crossingEffect` and
//!   wᵢ = |ΔPᵢ|^m · (Fᵢ / max F)^q, m = `tension`, q = λ / (1 − λ), λ = `localInfluence`
//!   (λ = 1 keeps only the wires of largest F);
//! * P ← P + e·ΔP with e = `envelope`.
//!
//! `docs/wire.md` derives each choice, covers what Maya leaves open and measures the speed.
//!
//! Only points within reach do work: a uniform grid over the base wires' inflated bounding boxes,
//! rebuilt each frame (base wires and skinned points both move, so nothing built once at bind
//! could cull exactly), hands each point the wires that may reach it; the result is bit-for-bit
//! that of testing every wire ([`WireDeformer::deform_brute_force`]). Points run in parallel, in
//! chunks; within a chunk the (point, wire) pairs are sorted by wire and evaluated four points at
//! a time in SIMD lanes, each lane computing exactly what the scalar formula does.
//!
//! Module map: `eval` (one wire in one frame: polyline, boxes, closest point, the scalar
//! reference of the displacement), `batch` (the same for four points at once), `grid` (culling),
//! this file (parameters, the frame loop, combining several wires). The settings are validated by
//! [`Curvenet::validate_as`], which the USD reader also runs on every curvenet it reads.
//!
//! ```
//! use curvenet_wire::WireDeformer;
//! use curvenet_model::{Basis, Curvenet, DeformerMethod};
//! use glam::Vec3;
//!
//! let pool: Vec<Vec3> = (0..4).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
//! // One straight spline, every setting at the schema's fallback (drop-off distance 1).
//! let curvenet = Curvenet {
//!     points: pool.clone(),
//!     splines: vec![[0, 1, 2, 3]],
//!     deformer: DeformerMethod::Wire,
//!     ..Curvenet::new(Basis::Bezier)
//! };
//! let wire = WireDeformer::new(&curvenet)?;
//! let lifted: Vec<Vec3> = pool.iter().map(|p| *p + Vec3::Y).collect();
//! let mut points = vec![Vec3::new(1.5, 0.5, 0.0), Vec3::new(1.5, 2.0, 0.0)];
//! wire.deform(&pool, &lifted, &mut points)?;
//! assert!((points[0].y - (0.5 + 0.5625)).abs() < 1e-5); // f(0.5) = 0.5625
//! assert_eq!(points[1], Vec3::new(1.5, 2.0, 0.0)); // out of reach
//! # Ok::<(), curvenet_wire::WireError>(())
//! ```

mod batch;
mod eval;
mod grid;
#[cfg(test)]
mod tests;

use curvenet_geom::CubicBezier;
use curvenet_model::{Basis, Curvenet, DeformerMethod, Param, ParamError};
use eval::FrameWire;
use glam::{Vec3, Vec3A};
use grid::Grid;
use rayon::prelude::*;

/// Points per rayon task.
const CHUNK: usize = 2048;

/// Per-task buffers, reused from chunk to chunk.
#[derive(Default)]
struct Scratch {
    /// The points with pairs, with their first pair (a point's pairs are contiguous).
    touched: Vec<(u32, u32)>,
    /// Pairs: wire, and point within the chunk.
    wire: Vec<u32>,
    point: Vec<u32>,
    /// Pair indices sorted by wire.
    order: Vec<u32>,
    count: Vec<u32>,
    /// Each pair's displacement and falloff (0: out of reach).
    dp: Vec<Vec3A>,
    f: Vec<f32>,
    hits: Vec<(Vec3A, f32)>,
}

/// The falloff f(x) = (1 − x²)² for x in [0, 1), 0 from 1 on (x = distance / drop-off): 1 on the
/// wire, C¹ everywhere, zero value and slope at the drop-off distance — Singh and Fiume's choice.
pub fn falloff(x: f32) -> f32 {
    if (0.0..1.0).contains(&x) {
        let t = 1.0 - x * x;
        t * t
    } else if x < 0.0 {
        falloff(-x)
    } else {
        0.0
    }
}

/// Why a curvenet could not be bound as a wire or a frame was refused. Parameters are named by
/// [`Param`]; the caller spells them in its own terms (`curvenet-usd` as the schema's properties).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// A setting no wire can use (see [`Curvenet::validate`]).
    #[error("{:?}: {}", .0.param, .0.message)]
    Param(#[from] ParamError),
    #[error("spline {spline} uses point {index}, out of range for {points} points")]
    SplineIndex {
        spline: usize,
        index: u32,
        points: usize,
    },
    #[error("{what} has {len} control points; the curvenet has {expected}")]
    PoolLength {
        what: &'static str,
        len: usize,
        expected: usize,
    },
    #[error("{what}[{index}] is not finite")]
    NonFinitePoint { what: &'static str, index: usize },
}

impl WireError {
    /// The curvenet parameter at fault, when the error is about one.
    pub fn param(&self) -> Option<Param> {
        match self {
            WireError::Param(e) => Some(e.param),
            WireError::SplineIndex { .. } => Some(Param::SplineIndices),
            WireError::PoolLength { .. } | WireError::NonFinitePoint { .. } => None,
        }
    }

    /// What is wrong, without the parameter's name (which [`WireError::param`] gives).
    pub fn message(&self) -> String {
        match self {
            WireError::Param(e) => e.message.clone(),
            other => other.to_string(),
        }
    }
}

/// Counts from one frame, for benchmarks and reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WireStats {
    /// Mesh points in the frame.
    pub points: usize,
    /// (point, wire) pairs handed to the evaluation: the grid's candidates, or every pair when
    /// unculled.
    pub candidate_pairs: u64,
    /// Pairs inside one of the wire's inflated piece boxes, for which the closest point on the
    /// base wire was computed (polyline scan, then Newton steps if the polyline is near enough):
    /// the real point-wire evaluations.
    pub closest_point_queries: u64,
    /// Pairs with F > 0.
    pub pairs_in_reach: u64,
    /// Points with at least one wire in reach.
    pub points_in_reach: u64,
    /// Cells of the frame's grid (0 unculled).
    pub grid_cells: usize,
}

impl WireStats {
    fn add(mut self, o: WireStats) -> WireStats {
        self.points += o.points;
        self.candidate_pairs += o.candidate_pairs;
        self.closest_point_queries += o.closest_point_queries;
        self.pairs_in_reach += o.pairs_in_reach;
        self.points_in_reach += o.points_in_reach;
        self
    }
}

/// A curvenet bound as a wire deformer: its topology and validated parameters. Binding is cheap
/// (one pass over the splines); rebind when a parameter changes over time.
#[derive(Clone, Debug)]
pub struct WireDeformer {
    splines: Vec<[u32; 4]>,
    basis: Basis,
    pool_len: usize,
    dropoff: Vec<f32>,
    scale: Vec<f32>,
    envelope: f32,
    rotation: f32,
    tension: f32,
    crossing_effect: f32,
    local_influence: f32,
    /// λ / (1 − λ); unused when λ = 1.
    local_exponent: f32,
}

/// Each spline's value: `per_spline` if authored (validated: one per spline), else `global`.
fn per_spline(global: f32, per_spline: &[f32], splines: usize) -> Vec<f32> {
    if per_spline.is_empty() {
        vec![global; splines]
    } else {
        per_spline.to_vec()
    }
}

fn check_pool(what: &'static str, pool: &[Vec3], expected: usize) -> Result<(), WireError> {
    if pool.len() != expected {
        return Err(WireError::PoolLength {
            what,
            len: pool.len(),
            expected,
        });
    }
    match pool.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(WireError::NonFinitePoint { what, index }),
        None => Ok(()),
    }
}

impl WireDeformer {
    /// Validates the curvenet's wire parameters ([`Curvenet::validate_as`] the wire, whatever
    /// deformer the curvenet names) and its topology (spline indices inside the control-point
    /// pool).
    pub fn new(curvenet: &Curvenet) -> Result<WireDeformer, WireError> {
        curvenet.validate_as(DeformerMethod::Wire)?;
        let w = &curvenet.wire;
        let n = curvenet.splines.len();
        let dropoff = per_spline(w.dropoff_distance, &w.spline_dropoff_distances, n);
        let scale = per_spline(w.scale, &w.spline_scales, n);
        let local_influence = w.local_influence;
        let pool_len = curvenet.points.len();
        for (spline, s) in curvenet.splines.iter().enumerate() {
            if let Some(&index) = s.iter().find(|&&i| i as usize >= pool_len) {
                return Err(WireError::SplineIndex {
                    spline,
                    index,
                    points: pool_len,
                });
            }
        }
        Ok(WireDeformer {
            splines: curvenet.splines.clone(),
            basis: curvenet.basis,
            pool_len,
            dropoff,
            scale,
            envelope: curvenet.envelope,
            rotation: w.rotation,
            tension: w.tension,
            crossing_effect: w.crossing_effect,
            local_influence,
            local_exponent: if local_influence < 1.0 {
                local_influence / (1.0 - local_influence)
            } else {
                0.0
            },
        })
    }

    /// Wires (= splines) bound.
    pub fn num_wires(&self) -> usize {
        self.splines.len()
    }

    /// Each wire's drop-off distance r, after the per-spline override.
    pub fn dropoff_distances(&self) -> &[f32] {
        &self.dropoff
    }

    /// Each wire's scale s, after the per-spline override.
    pub fn scales(&self) -> &[f32] {
        &self.scale
    }

    /// One frame: `base` and `deformed` are the control-point pools of the base and deformed
    /// wires (the curvenet's topology), `points` the skinned mesh points, displaced in place.
    /// Refuses (and leaves `points` untouched) pools of the wrong size or with non-finite points.
    /// Non-finite mesh points are no wire's concern: they are left as they are.
    pub fn deform(
        &self,
        base: &[Vec3],
        deformed: &[Vec3],
        points: &mut [Vec3],
    ) -> Result<WireStats, WireError> {
        self.run(base, deformed, points, true)
    }

    /// [`deform`](Self::deform) without the grid: every point is evaluated against every wire.
    /// The reference the culled path must equal bit for bit, and the benchmark's baseline.
    pub fn deform_brute_force(
        &self,
        base: &[Vec3],
        deformed: &[Vec3],
        points: &mut [Vec3],
    ) -> Result<WireStats, WireError> {
        self.run(base, deformed, points, false)
    }

    fn segment(&self, pool: &[Vec3], s: &[u32; 4]) -> CubicBezier {
        self.basis.to_bezier(s.map(|i| pool[i as usize]))
    }

    fn run(
        &self,
        base: &[Vec3],
        deformed: &[Vec3],
        points: &mut [Vec3],
        cull: bool,
    ) -> Result<WireStats, WireError> {
        check_pool("base control points", base, self.pool_len)?;
        check_pool("deformed control points", deformed, self.pool_len)?;
        let mut stats = WireStats {
            points: points.len(),
            ..WireStats::default()
        };
        if self.envelope == 0.0 || self.splines.is_empty() {
            return Ok(stats);
        }
        let wires: Vec<FrameWire> = self
            .splines
            .iter()
            .zip(self.dropoff.iter().zip(&self.scale))
            .map(|(s, (&r, &sc))| {
                FrameWire::new(&self.segment(base, s), &self.segment(deformed, s), r, sc)
            })
            .collect();
        let grid = if cull {
            Grid::build(&wires)
        } else {
            Grid::all(wires.len())
        };
        stats.grid_cells = grid.cells();
        // The wires' boxes, packed (the test every candidate pair takes first).
        let boxes: Vec<(Vec3A, Vec3A)> = wires.iter().map(|w| (w.lo, w.hi)).collect();
        let frame = points
            .par_chunks_mut(CHUNK)
            .map_init(Scratch::default, |scratch, chunk| {
                self.chunk(&wires, &boxes, &grid, scratch, chunk)
            })
            .reduce(WireStats::default, WireStats::add);
        Ok(stats.add(frame))
    }

    /// One chunk of points: (1) each point's candidate wires whose box holds it become pairs,
    /// (2) the pairs are sorted by wire, (3) each wire evaluates its pairs four at a time,
    /// (4) each point combines its pairs in wire order.
    fn chunk(
        &self,
        wires: &[FrameWire],
        boxes: &[(Vec3A, Vec3A)],
        grid: &Grid,
        sc: &mut Scratch,
        chunk: &mut [Vec3],
    ) -> WireStats {
        let mut s = WireStats::default();
        sc.touched.clear();
        sc.wire.clear();
        sc.point.clear();
        for (q, quad) in chunk.chunks(4).enumerate() {
            // Four points at a time through the grid (the last quad repeats its last point).
            let pts: [Vec3A; 4] = std::array::from_fn(|l| Vec3A::from(quad[l.min(quad.len() - 1)]));
            let cands = grid.candidates4(&pts);
            for (l, (&p, candidates)) in pts.iter().zip(cands).take(quad.len()).enumerate() {
                let i = 4 * q + l;
                let first = sc.wire.len();
                s.candidate_pairs += candidates.len() as u64;
                for &w in candidates {
                    let (lo, hi) = boxes[w as usize];
                    if (p.cmpge(lo) & p.cmple(hi)).all() {
                        sc.wire.push(w);
                        sc.point.push(i as u32);
                    }
                }
                if sc.wire.len() > first {
                    sc.touched.push((i as u32, first as u32));
                }
            }
        }
        let pairs = sc.wire.len();
        if pairs == 0 {
            return s;
        }
        // Counting sort of the pairs by wire (stable: a wire's pairs keep their point order).
        sc.count.clear();
        sc.count.resize(wires.len() + 1, 0);
        for &w in &sc.wire {
            sc.count[w as usize + 1] += 1;
        }
        for w in 0..wires.len() {
            sc.count[w + 1] += sc.count[w];
        }
        sc.order.clear();
        sc.order.resize(pairs, 0);
        for (k, &w) in sc.wire.iter().enumerate() {
            let slot = &mut sc.count[w as usize];
            sc.order[*slot as usize] = k as u32;
            *slot += 1;
        }
        sc.dp.clear();
        sc.dp.resize(pairs, Vec3A::ZERO);
        sc.f.clear();
        sc.f.resize(pairs, 0.0);
        let mut run = 0;
        while run < pairs {
            let w = sc.wire[sc.order[run] as usize];
            let end = run
                + sc.order[run..]
                    .iter()
                    .take_while(|&&k| sc.wire[k as usize] == w)
                    .count();
            let wire = &wires[w as usize];
            for batch in sc.order[run..end].chunks(4) {
                let at = |l: usize| {
                    Vec3A::from(chunk[sc.point[batch[l.min(batch.len() - 1)] as usize] as usize])
                };
                let lanes = wire.evaluate4(&[at(0), at(1), at(2), at(3)], self.rotation);
                let (queried, reach) = (lanes.queried.bitmask(), lanes.in_reach.bitmask());
                let columns = lanes.columns();
                for (l, &k) in batch.iter().enumerate() {
                    s.closest_point_queries += u64::from(queried >> l & 1);
                    if reach >> l & 1 != 0 {
                        sc.dp[k as usize] = Vec3A::from_vec4(columns[l]);
                        sc.f[k as usize] = columns[l].w;
                    }
                }
            }
            run = end;
        }
        for (t, &(i, a)) in sc.touched.iter().enumerate() {
            let (a, b) = (
                a as usize,
                sc.touched.get(t + 1).map_or(pairs, |n| n.1 as usize),
            );
            let pt = &mut chunk[i as usize];
            if b == a + 1 && sc.f[a] == 0.0 {
                continue;
            }
            if b == a + 1 {
                // One wire: its displacement, as `combine` would return it.
                s.pairs_in_reach += 1;
                s.points_in_reach += 1;
                *pt = (Vec3A::from(*pt) + sc.dp[a] * self.envelope).into();
                continue;
            }
            sc.hits.clear();
            for k in a..b {
                if sc.f[k] > 0.0 {
                    sc.hits.push((sc.dp[k], sc.f[k]));
                }
            }
            if !sc.hits.is_empty() {
                s.pairs_in_reach += sc.hits.len() as u64;
                s.points_in_reach += 1;
                *pt = (Vec3A::from(*pt) + self.combine(&sc.hits) * self.envelope).into();
            }
        }
        s
    }

    /// The total displacement from the wires in reach, `(ΔPᵢ, Fᵢ)` in wire order.
    fn combine(&self, hits: &[(Vec3A, f32)]) -> Vec3A {
        match hits {
            [] => Vec3A::ZERO,
            [(dp, _)] => *dp,
            _ => {
                let blend = self.blend(hits);
                if self.crossing_effect == 0.0 {
                    blend
                } else {
                    let sum = hits.iter().fold(Vec3A::ZERO, |a, (dp, _)| a + *dp);
                    blend * (1.0 - self.crossing_effect) + sum * self.crossing_effect
                }
            }
        }
    }

    /// Σ wᵢ ΔPᵢ / Σ wᵢ with wᵢ = |ΔPᵢ|^m (Fᵢ / max F)^q, in the log domain so no weight
    /// overflows or underflows to a 0/0.
    fn blend(&self, hits: &[(Vec3A, f32)]) -> Vec3A {
        let m = self.tension;
        let winner = self.local_influence >= 1.0;
        let q = self.local_exponent;
        let f_max = hits.iter().fold(0.0f32, |a, h| a.max(h.1));
        let eligible = |f: f32| !winner || f == f_max;
        if !winner && q == 0.0 {
            if m == 0.0 {
                let sum = hits.iter().fold(Vec3A::ZERO, |a, (dp, _)| a + *dp);
                return sum / hits.len() as f32;
            }
            if m == 1.0 {
                let (v, w) = hits.iter().fold((Vec3A::ZERO, 0.0f32), |(v, w), (dp, _)| {
                    let l = dp.length();
                    (v + *dp * l, w + l)
                });
                return if w > 0.0 { v / w } else { Vec3A::ZERO };
            }
        }
        // A negative tension gives a zero displacement infinite weight: the blend is then zero
        // (the limit as that displacement shrinks).
        if m < 0.0
            && hits
                .iter()
                .any(|(dp, f)| eligible(*f) && *dp == Vec3A::ZERO)
        {
            return Vec3A::ZERO;
        }
        let log_w = |dp: Vec3A, f: f32| {
            let mut l = 0.0;
            if m != 0.0 {
                l += m * dp.length().ln();
            }
            if !winner && q != 0.0 {
                l += q * (f / f_max).ln();
            }
            l
        };
        let l_max = hits
            .iter()
            .filter(|h| eligible(h.1))
            .map(|h| log_w(h.0, h.1))
            .fold(f32::NEG_INFINITY, f32::max);
        if l_max == f32::NEG_INFINITY {
            // Every eligible weight is 0, which takes a zero displacement (m > 0).
            return Vec3A::ZERO;
        }
        let (v, w) = hits.iter().filter(|h| eligible(h.1)).fold(
            (Vec3A::ZERO, 0.0f32),
            |(v, w), &(dp, f)| {
                let wi = (log_w(dp, f) - l_max).exp();
                (v + dp * wi, w + wi)
            },
        );
        if w > 0.0 {
            v / w
        } else {
            Vec3A::ZERO
        }
    }
}
