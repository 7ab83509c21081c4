//! Wire deformer benchmark: a 100k-point cylinder carrying a 200-spline curvenet (13 rings of 8
//! arcs and 8 lines of 12 spans, sharing their 104 knots), deformed wires animated by a smooth
//! travelling wave on every control point (so the wires translate, bend and turn).
//!
//! Prints, for the drop-off that puts about a fifth of the points within reach and for multiples
//! of it: points in reach, evaluations, time per frame with the grid and without it (every point
//! against every wire, the baseline), and evaluations per second.
//!
//! ```sh
//! cargo run --ignore-rust-version --release -p curvenet-wire --example bench_wire [-- --frames N]
//! ```
//!
//! For profiling: `--r0 R` skips the drop-off search, `--profile` times only the culled path at
//! r0. `RAYON_NUM_THREADS=1` measures one core. Figures and their reading: `docs/wire.md`.

use curvenet_model::{Basis, Curvenet, DeformerMethod, RestPose, WireParams};
use curvenet_testkit::{Axis, Tube};
use curvenet_wire::{WireDeformer, WireStats};
use glam::Vec3;
use std::f32::consts::TAU;
use std::time::Instant;

const AROUND: usize = 250;
const ALONG: usize = 400;
const HEIGHT: f32 = 8.0;
const RINGS: usize = 13;
const LINES: usize = 8;
/// Fraction of the mesh the base drop-off should bring within reach.
const TARGET_REACH: f64 = 0.20;

/// The mesh's points: rings along y, every other one turned by half a quad.
fn cylinder() -> Vec<Vec3> {
    Tube::new(AROUND as u32, ALONG as u32 - 1)
        .axis(Axis::Y)
        .heights((0..ALONG).map(|j| -0.5 * HEIGHT + HEIGHT * j as f32 / (ALONG - 1) as f32))
        .staggered()
        .points()
}

/// The curvenet's control-point pool (knots first) and splines.
fn net() -> (Vec<Vec3>, Vec<[u32; 4]>) {
    let knot = |ring: usize, line: usize| (ring * LINES + line % LINES) as u32;
    let mut pool: Vec<Vec3> = Vec::new();
    for r in 0..RINGS {
        let y = -0.5 * HEIGHT + HEIGHT * r as f32 / (RINGS - 1) as f32;
        for l in 0..LINES {
            let a = TAU * (l as f32 + 0.3) / LINES as f32;
            pool.push(Vec3::new(a.cos(), y, a.sin()));
        }
    }
    let mut splines = Vec::new();
    // Ring arcs: the standard cubic approximation of a circular arc.
    let da = TAU / LINES as f32;
    let k = 4.0 / 3.0 * (da / 4.0).tan();
    for r in 0..RINGS {
        for l in 0..LINES {
            let (a, b) = (knot(r, l), knot(r, l + 1));
            let (pa, pb) = (pool[a as usize], pool[b as usize]);
            let ta = Vec3::new(-pa.z, 0.0, pa.x);
            let tb = Vec3::new(-pb.z, 0.0, pb.x);
            let h = pool.len() as u32;
            pool.extend([pa + ta * k, pb - tb * k]);
            splines.push([a, h, h + 1, b]);
        }
    }
    // Lines along the cylinder.
    for l in 0..LINES {
        for r in 0..RINGS - 1 {
            let (a, b) = (knot(r, l), knot(r + 1, l));
            let (pa, pb) = (pool[a as usize], pool[b as usize]);
            let h = pool.len() as u32;
            pool.extend([pa.lerp(pb, 1.0 / 3.0), pa.lerp(pb, 2.0 / 3.0)]);
            splines.push([a, h, h + 1, b]);
        }
    }
    (pool, splines)
}

/// The animator's adjustment at frame `t`: a travelling wave, radial plus a little along the axis.
fn animate(base: &[Vec3], t: f32) -> Vec<Vec3> {
    base.iter()
        .map(|p| {
            let phase = 1.3 * p.y + 2.0 * p.z.atan2(p.x) + 0.2 * t;
            let radial = Vec3::new(p.x, 0.0, p.z).normalize_or_zero();
            *p + radial * (0.08 * phase.sin()) + Vec3::Y * (0.04 * (0.7 * phase).cos())
        })
        .collect()
}

fn curvenet(pool: Vec<Vec3>, splines: Vec<[u32; 4]>, dropoff: f32) -> Curvenet {
    // The schema's fallbacks but for what the benchmark sets.
    let fallback = Curvenet::new(Basis::Bezier);
    Curvenet {
        points: pool,
        splines,
        deformer: DeformerMethod::Wire,
        rest_pose: RestPose::Preceding,
        wire: WireParams {
            dropoff_distance: dropoff,
            ..fallback.wire.clone()
        },
        ..fallback
    }
}

struct Run {
    stats: WireStats,
    /// Median wall time per frame (the machine is shared: the median resists other processes'
    /// bursts, which the mean does not).
    median_ms: f64,
    /// Fastest frame.
    best_ms: f64,
}

fn run(
    wire: &WireDeformer,
    base: &[Vec3],
    frames: &[Vec<Vec3>],
    mesh: &[Vec3],
    brute: bool,
) -> Result<Run, String> {
    let mut points = mesh.to_vec();
    let mut stats = WireStats::default();
    let go = |deformed: &Vec<Vec3>, points: &mut Vec<Vec3>| {
        if brute {
            wire.deform_brute_force(base, deformed, points)
        } else {
            wire.deform(base, deformed, points)
        }
        .map_err(|e| e.to_string())
    };
    go(&frames[0], &mut points)?; // warm-up
    let mut ms = Vec::with_capacity(frames.len());
    for deformed in frames {
        points.copy_from_slice(mesh);
        let start = Instant::now();
        stats = go(deformed, &mut points)?;
        ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    Ok(Run {
        stats,
        median_ms: ms[ms.len() / 2],
        best_ms: ms[0],
    })
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let frames_n: usize = match args.iter().position(|a| a == "--frames") {
        Some(i) => args
            .get(i + 1)
            .and_then(|s| s.parse().ok())
            .ok_or("--frames needs a number")?,
        None => 40,
    };
    let mesh = cylinder();
    let (pool, splines) = net();
    let frames: Vec<Vec<Vec3>> = (0..frames_n).map(|t| animate(&pool, t as f32)).collect();

    // The drop-off that brings TARGET_REACH of the points within reach (bisection on one frame).
    let reach_at = |r: f32| -> Result<f64, String> {
        let b = WireDeformer::new(&curvenet(pool.clone(), splines.clone(), r))
            .map_err(|e| e.to_string())?;
        let mut p = mesh.clone();
        let s = b
            .deform(&pool, &frames[0], &mut p)
            .map_err(|e| e.to_string())?;
        Ok(s.points_in_reach as f64 / mesh.len() as f64)
    };
    let (mut lo, mut hi) = (1e-3f32, 0.5f32);
    let given_r0: Option<f32> = args
        .iter()
        .position(|a| a == "--r0")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok());
    if let Some(r) = given_r0 {
        (lo, hi) = (r, r);
    }
    for _ in 0..if given_r0.is_some() { 0 } else { 30 } {
        let mid = 0.5 * (lo + hi);
        if reach_at(mid)? < TARGET_REACH {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r0 = 0.5 * (lo + hi);
    if args.iter().any(|a| a == "--profile") {
        // Only the culled path at r0, for a profiler.
        let wire = WireDeformer::new(&curvenet(pool.clone(), splines.clone(), r0))
            .map_err(|e| e.to_string())?;
        let culled = run(&wire, &pool, &frames, &mesh, false)?;
        println!(
            "r0 = {r0}: {:.3} ms per frame median (best {:.3}), {:?}",
            culled.median_ms, culled.best_ms, culled.stats
        );
        return Ok(());
    }

    println!(
        "wire deformer: {} points, {} splines ({} control points), {} frames, {} threads",
        mesh.len(),
        splines.len(),
        pool.len(),
        frames_n,
        rayon::current_num_threads()
    );
    println!(
        "base drop-off r0 = {r0:.4} (chosen so {:.0}% of the points are in reach)",
        TARGET_REACH * 100.0
    );
    println!();
    println!("times per frame: median (best) over the frames; brute force = every point against every wire");
    println!();
    println!(
        "{:>5} {:>7} {:>8} {:>6} {:>8} {:>8} {:>16} {:>16} {:>7} {:>10} {:>9} {:>12}",
        "r/r0",
        "r",
        "in reach",
        "%mesh",
        "queries",
        "in-reach",
        "grid ms",
        "brute ms",
        "speedup",
        "queries/s",
        "ns/query",
        "ns/pt-reach"
    );
    let brute_frames = frames.get(..frames_n.min(5)).unwrap_or(&frames);
    let mut headline = None;
    for factor in [0.25f32, 0.5, 1.0, 2.0, 4.0] {
        let r = r0 * factor;
        let wire = WireDeformer::new(&curvenet(pool.clone(), splines.clone(), r))
            .map_err(|e| e.to_string())?;
        let culled = run(&wire, &pool, &frames, &mesh, false)?;
        let brute = run(&wire, &pool, brute_frames, &mesh, true)?;
        let s = culled.stats;
        if s.pairs_in_reach != brute.stats.pairs_in_reach {
            return Err(format!(
                "culled and brute force disagree: {s:?} vs {:?}",
                brute.stats
            ));
        }
        let ms = culled.median_ms;
        println!(
            "{:>5} {:>7.4} {:>8} {:>5.1}% {:>8} {:>8} {:>8.3} ({:>5.3}) {:>8.3} ({:>5.3}) {:>6.1}x {:>9.1}M {:>9.1} {:>12.1}",
            factor,
            r,
            s.points_in_reach,
            100.0 * s.points_in_reach as f64 / s.points as f64,
            s.closest_point_queries,
            s.pairs_in_reach,
            ms,
            culled.best_ms,
            brute.median_ms,
            brute.best_ms,
            brute.median_ms / ms,
            s.closest_point_queries as f64 / (ms * 1e-3) / 1e6,
            ms * 1e6 / s.closest_point_queries.max(1) as f64,
            ms * 1e6 / s.points_in_reach.max(1) as f64,
        );
        if factor == 1.0 {
            headline = Some((s, culled, brute));
        }
    }
    if let Some((s, culled, brute)) = headline {
        let rate = |n: u64, ms: f64| n as f64 / (ms * 1e-3) / 1e6;
        println!();
        println!(
            "at r0: {:.3} ms per frame median, {:.3} best ({:.3} / {:.3} ms brute force); {} of {} points in reach",
            culled.median_ms, culled.best_ms, brute.median_ms, brute.best_ms, s.points_in_reach, s.points
        );
        println!(
            "       {} grid candidates, {} closest-point queries (point-wire evaluations), {} pairs in reach, {} grid cells",
            s.candidate_pairs, s.closest_point_queries, s.pairs_in_reach, s.grid_cells
        );
        println!(
            "       {:.1} M point-wire evaluations per second at the median frame ({:.1} M at the best); {:.1} M in-reach pairs per second",
            rate(s.closest_point_queries, culled.median_ms),
            rate(s.closest_point_queries, culled.best_ms),
            rate(s.pairs_in_reach, culled.median_ms)
        );
    }
    Ok(())
}
