//! The whole profile deformer at the paper's mesh sizes (Table 1: about 1.4k, 22k and 94k
//! vertices), and the volume a twisted cylinder keeps (paper: 93 % at 90°, 81 % at 180°).
//!
//! Each size runs in a child process of its own so that its peak memory (VmHWM) is its own. The
//! mesh is a closed quad cylinder (radius 1, height 4, triangle-fan caps); the curvenet a lattice of five rings and
//! six axial lines meeting at shared knots (3- and 4-valent intersections), drawn off the mesh's
//! edges as a rigger drawing freehand would leave it, so the sample count grows with the
//! resolution as the paper's does (5 samples per mean edge length of control polygon).
//!
//! `cargo run --ignore-rust-version --release -p curvenet-profile --example bench_profile`
//! (`-- SIZE` runs one size: 1k, 22k, 94k, 200k or 1M; `-- scale` the two largest, which the
//! default run leaves out; `-- twist` the volume test alone; `-- bind` one 94k bind, for
//! profilers).

use curvenet_geom::mesh::PolyMesh;
use curvenet_model::Curvenet;
use curvenet_profile::deformer::{DeformerOptions, ProfileDeformer, Reach};
use glam::{DQuat, DVec3, Vec3};
use std::error::Error;
use std::process::Command;
use std::time::{Duration, Instant};

#[path = "common/lattice.rs"]
mod lattice;
use lattice::{cylinder, lattice, HEIGHT, HEIGHTS};

/// (name, sides around, rings along): 48 × 30, 192 × 116 and 400 × 235 side vertices.
const SIZES: [(&str, usize, usize); 3] = [("1k", 48, 29), ("22k", 192, 115), ("94k", 400, 234)];

/// Beyond the paper: 580 × 346 and 1300 × 770 side vertices, for how bind, solve and memory grow.
const SCALE: [(&str, usize, usize); 2] = [("200k", 580, 345), ("1M", 1300, 769)];

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|kb| kb.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Twists every control point about the axis by `angle` × its height fraction.
fn twist(cn: &Curvenet, angle: f64) -> Vec<Vec3> {
    cn.points
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            (DQuat::from_rotation_z(angle * p.z / HEIGHT) * p).as_vec3()
        })
        .collect()
}

/// A bend of the upper part about the x axis, growing with the frame.
fn bend(cn: &Curvenet, f: usize) -> Vec<Vec3> {
    let angle = 0.6 * (f as f64 / 20.0);
    cn.points
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            let pivot = DVec3::new(0.0, 0.0, HEIGHT / 2.0);
            let w = ((p.z - 1.5) / 1.0).clamp(0.0, 1.0);
            (pivot + DQuat::from_rotation_x(angle * w) * (p - pivot)).as_vec3()
        })
        .collect()
}

fn run_size(name: &str, around: usize, rings: usize) -> Result<(), Box<dyn Error>> {
    let mesh = cylinder(around, rings);
    let cn = lattice(&HEIGHTS, 6);
    let t = Instant::now();
    let deformer = ProfileDeformer::bind(&mesh, &cn, &whole_mesh())?;
    let bind = t.elapsed();
    let r = deformer.bind_report();
    let mut out = vec![Vec3::ZERO; deformer.num_vertices()];
    let frames = 20;
    let (mut total, mut solve, mut tri) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    for f in 0..frames {
        let report = deformer.deform(&bend(&cn, f), &mut out)?;
        total += report.total;
        solve += report.solve.harmonic + report.solve.poisson;
        tri += report.solve.harmonic_solve + report.solve.poisson_solve;
    }
    let n = frames as f64;
    // Peak memory of one bound deformer, before a second (two-thread) one is bound.
    let peak = peak_rss_mb();
    let two = ProfileDeformer::bind(
        &mesh,
        &cn,
        &DeformerOptions {
            solve: curvenet_profile::solve::SolveOptions {
                threads: 2,
                ..Default::default()
            },
            ..whole_mesh()
        },
    )?;
    let (mut solve_two, mut tri_two) = (Duration::ZERO, Duration::ZERO);
    for f in 0..frames {
        let report = two.deform(&bend(&cn, f), &mut out)?;
        solve_two += report.solve.harmonic + report.solve.poisson;
        tri_two += report.solve.harmonic_solve + report.solve.poisson_solve;
    }
    println!(
        "| {name} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.0} |",
        mesh.points.len(),
        r.samples,
        ms(r.analysis),
        ms(r.cut),
        ms(r.factor),
        ms(bind),
        ms(solve) / n,
        ms(solve_two) / n,
        ms(total) / n,
        peak
    );
    let b = deformer.solver().build_stats();
    eprintln!(
        "  {name}: triangular solves {:.2} ms a frame, {:.2} with 2 threads",
        ms(tri) / n,
        ms(tri_two) / n
    );
    eprintln!(
        "  {name}: factor = assembly {:.1} + symbolic {:.1} + numeric {:.1} ms; K nnz {}, factor nnz {}; \
         {} cut faces, {} unknowns, {} constraints",
        ms(b.assembly),
        ms(b.symbolic),
        ms(b.numeric),
        b.k_nnz,
        b.factor_nnz,
        r.cut_faces,
        r.unknowns,
        r.constraints
    );
    Ok(())
}

/// The enclosed volume of a closed mesh (divergence theorem over its fan triangles).
fn volume(mesh: &PolyMesh, points: &[Vec3]) -> f64 {
    let mut v = 0.0;
    for face in mesh.faces() {
        let Some(&first) = face.first() else { continue };
        let a = points[first as usize].as_dvec3();
        for w in face[1..].windows(2) {
            let (b, c) = (
                points[w[0] as usize].as_dvec3(),
                points[w[1] as usize].as_dvec3(),
            );
            v += a.dot(b.cross(c)) / 6.0;
        }
    }
    v
}

fn run_twist() -> Result<(), Box<dyn Error>> {
    let mesh = cylinder(96, 96);
    let rest = volume(&mesh, &mesh.points);
    for (what, cn) in [
        ("rings", lattice(&HEIGHTS, 0)),
        ("lattice", lattice(&HEIGHTS, 6)),
    ] {
        let d = ProfileDeformer::bind(&mesh, &cn, &whole_mesh())?;
        let mut out = vec![Vec3::ZERO; mesh.points.len()];
        let mut line = format!(
            "twist, {what} curvenet ({} samples):",
            d.bind_report().samples
        );
        for degrees in [90.0f64, 180.0] {
            d.deform(&twist(&cn, degrees.to_radians()), &mut out)?;
            line += &format!(
                " {degrees}° keeps {:.1} %",
                100.0 * volume(&mesh, &out) / rest
            );
        }
        println!("{line} (paper: 93 % and 81 %)");
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(arg) = args.first() {
        if arg == "twist" {
            return run_twist();
        }
        if arg == "bind" {
            // One 94k bind and nothing else: for instruction-counting profilers.
            let (_, around, rings) = SIZES[2];
            let d = ProfileDeformer::bind(
                &cylinder(around, rings),
                &lattice(&HEIGHTS, 6),
                &whole_mesh(),
            )?;
            println!("{:?}", d.bind_report());
            return Ok(());
        }
        if arg == "scale" {
            return run_children(&SCALE);
        }
        let (name, around, rings) = SIZES
            .iter()
            .chain(&SCALE)
            .find(|(n, _, _)| n == arg)
            .ok_or_else(|| {
                format!("unknown size {arg}; one of 1k, 22k, 94k, 200k, 1M, scale, twist")
            })?;
        return run_size(name, *around, *rings);
    }
    run_children(&SIZES)?;
    run_twist()
}

/// Each size in a child process of its own (for its own peak memory), under one table header.
fn run_children(sizes: &[(&str, usize, usize)]) -> Result<(), Box<dyn Error>> {
    println!("| mesh | vertices | samples | analysis ms | cut ms | factor ms | bind ms | solve ms/frame | solve, 2 threads | frame ms | peak MB |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let me = std::env::current_exe()?;
    for (name, _, _) in sizes {
        let status = Command::new(&me).arg(name).status()?;
        if !status.success() {
            return Err(format!("size {name} failed: {status}").into());
        }
    }
    Ok(())
}

/// The benchmark measures the solve over the whole mesh (the paper's unlimited reach), so its
/// figures compare across versions; a derived reach pins what lies beyond it and solves less.
fn whole_mesh() -> DeformerOptions {
    DeformerOptions {
        reach: Reach::Unlimited,
        ..DeformerOptions::default()
    }
}
