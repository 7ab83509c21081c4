//! Times the profile deformer's linear algebra on quad cylinders of the sizes the paper reports,
//! with a few rings of vertices taken over by the curvenet (constraints on both sides), and
//! prints the figures beside the paper's (18-core Xeon, times in ms).
//!
//! `cargo run --ignore-rust-version --release -p curvenet-profile --example bench_solve [CASE [FRAMES]]`
//! (CASE: run only the cases whose name contains it, e.g. `94k`; FRAMES: per case, 21 unless given)

use curvenet_profile::solve::{Corner, CutMesh, ProfileSolver, SolveOptions};
use curvenet_testkit::Tube;
use glam::{DMat3, DQuat, DVec3};
use std::error::Error;
use std::time::{Duration, Instant};

/// A cylinder of `around × rows` vertices (radius 1, height 2). Each ring in `rings` lies on a
/// closed curve: its vertices become samples, constraint 2s for the faces below the ring and
/// 2s + 1 for those above, with the corners standing on the mesh vertex.
struct Case {
    mesh: CutMesh,
    /// Rest position and ring height of every constraint.
    constraint_rest: Vec<DVec3>,
}

fn cylinder(around: usize, rows: usize, rings: &[usize]) -> Case {
    let tube = Tube::new_f64(around as u32, rows as u32 - 1).span(0.0, 2.0);
    let vertex_rest = tube.points();
    let mut sample_of = vec![None; around * rows];
    let mut constraint_rest = Vec::new();
    for &j in rings {
        for i in 0..around {
            let v = j * around + i;
            sample_of[v] = Some(constraint_rest.len() as u32 / 2);
            constraint_rest.push(vertex_rest[v]);
            constraint_rest.push(vertex_rest[v]);
        }
    }
    let mut mesh = CutMesh::new(vertex_rest, constraint_rest.len());
    for (f, quad) in tube.quads().into_iter().enumerate() {
        let bottom = f / around;
        mesh.push_face(quad.map(|v| {
            let rest = mesh.vertex_rest[v as usize];
            match sample_of[v as usize] {
                // The ring is above this face when it is the face's top row.
                Some(s) => {
                    let top_row = v as usize / around == bottom + 1;
                    let side = if top_row { 0 } else { 1 };
                    Corner::sample(2 * s + side, rest).on_vertex(v)
                }
                None => Corner::vertex(v, rest),
            }
        }));
    }
    Case {
        mesh,
        constraint_rest,
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Per-frame medians over `frames` rigid motions of the curvenet, and the worst distance of a
/// vertex from the rigidly moved rest pose.
struct FrameTimes {
    harmonic: f64,
    poisson: f64,
    harmonic_solve: f64,
    poisson_solve: f64,
    frame: f64,
    /// The fastest frame: the least disturbed by other work on the machine.
    frame_min: f64,
    worst: f64,
}

fn frames(
    case: &Case,
    solver: &ProfileSolver,
    frames: usize,
) -> Result<FrameTimes, Box<dyn Error>> {
    let mut ws = solver.workspace()?;
    let n_c = case.constraint_rest.len();
    let mut t = [Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut worst: f64 = 0.0;
    for k in 0..frames {
        let r = DMat3::from_quat(
            DQuat::from_rotation_z(0.1 * k as f64) * DQuat::from_rotation_x(0.05 * k as f64),
        );
        let shift = DVec3::new(0.01 * k as f64, 0.0, -0.02 * k as f64);
        let f_c = vec![r; n_c];
        let x_c: Vec<DVec3> = case
            .constraint_rest
            .iter()
            .map(|p| r * *p + shift)
            .collect();
        let t0 = Instant::now();
        solver.deform(&f_c, &x_c, None, &mut ws)?;
        t[4].push(ms(t0.elapsed()));
        let s = ws.stats();
        t[0].push(ms(s.harmonic));
        t[1].push(ms(s.poisson));
        t[2].push(ms(s.harmonic_solve));
        t[3].push(ms(s.poisson_solve));
        for (p, rest) in ws.positions().iter().zip(&case.mesh.vertex_rest) {
            worst = worst.max((*p - (r * *rest + shift)).length());
        }
    }
    let frame_min = t[4].iter().copied().fold(f64::INFINITY, f64::min);
    let [a, b, c, d, e] = t;
    Ok(FrameTimes {
        harmonic: median(a),
        poisson: median(b),
        harmonic_solve: median(c),
        poisson_solve: median(d),
        frame: median(e),
        frame_min,
        worst,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    // (name, vertices around, rows, paper's factor and solve in ms)
    let cases = [
        ("Hand Quad 1.4k", 40, 35, 8.9, 1.2),
        ("Human 17.6k", 133, 133, 69.9, 7.9),
        ("Panda 22.4k", 150, 150, 97.8, 9.7),
        ("Hand Dense 94k", 307, 307, 408.2, 35.4),
    ];
    // Optional: the cases whose name contains the first argument, and a frame count.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let only = args.first().cloned().unwrap_or_default();
    let n_frames = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(21);
    println!(
        "{:<15} {:>6} {:>5} | {:>8} {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} | {:>9} | {:>7} {:>7} | {:>8}",
        "case", "verts", "n_c", "assemble", "symbolic", "numeric", "factor", "harmonic", "poisson",
        "frame", "frame 2th", "paper f", "paper s", "rigid err"
    );
    for (name, around, rows, paper_factor, paper_solve) in cases {
        if !name.contains(only.as_str()) {
            continue;
        }
        let case = cylinder(around, rows, &[rows / 5, rows / 2, 4 * rows / 5]);
        let solver = ProfileSolver::new(&case.mesh, &SolveOptions::default())?;
        let stats = solver.build_stats();
        let one = frames(&case, &solver, n_frames)?;
        let split = ProfileSolver::new(
            &case.mesh,
            &SolveOptions {
                threads: 2,
                ..SolveOptions::default()
            },
        )?;
        let two = frames(&case, &split, n_frames)?;
        println!(
            "{:<15} {:>6} {:>5} | {:>8.1} {:>8.1} {:>8.1} {:>8.1} | {:>8.1} {:>8.1} {:>8.1} | {:>9.1} | {:>7.1} {:>7.1} | {:>8.1e}",
            name,
            solver.num_vertices(),
            case.constraint_rest.len(),
            ms(stats.assembly),
            ms(stats.symbolic),
            ms(stats.numeric),
            ms(stats.symbolic + stats.numeric),
            one.harmonic,
            one.poisson,
            one.frame,
            two.frame,
            paper_factor,
            paper_solve,
            one.worst.max(two.worst),
        );
        eprintln!(
            "    fastest frame {:.1}, with 2 threads {:.1}; triangular solves {:.1} (9 columns) + {:.1} (3 columns), with 2 threads {:.1} + {:.1}; K nnz {}, factor nnz {} ({:.1} per column)",
            one.frame_min,
            two.frame_min,
            one.harmonic_solve,
            one.poisson_solve,
            two.harmonic_solve,
            two.poisson_solve,
            stats.k_nnz,
            stats.factor_nnz,
            stats.factor_nnz as f64 / solver.num_unknowns().max(1) as f64
        );
    }
    println!(
        "ms; per-frame figures are medians over {n_frames} frames; harmonic = 9 right-hand sides, poisson = 3; \
         factor = symbolic + numeric; paper: 18-core Xeon"
    );
    Ok(())
}
