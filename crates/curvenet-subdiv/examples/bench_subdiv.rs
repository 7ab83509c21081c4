//! Limit-surface closest points and uniform refinement on a ~10k-face Catmull-Clark cage
//! (`curvenet_testkit::cube(41)`: 10 086 quads), single-threaded.
//!
//! `cargo run --ignore-rust-version --release -p curvenet-subdiv --features opensubdiv --example bench_subdiv`
//! (`-- QUERIES` sets the number of closest-point queries; default 20 000).

use curvenet_geom::glam::Vec3;
use curvenet_subdiv::{refine_uniform, LimitOptions, LimitSurface, Scheme, SubdivMesh};
use curvenet_testkit::Rng;
use std::error::Error;
use std::time::Instant;

fn main() -> Result<(), Box<dyn Error>> {
    let queries: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 20_000,
    };
    let m = SubdivMesh {
        mesh: curvenet_testkit::cube(41),
        scheme: Scheme::CatmullClark,
        ..SubdivMesh::default()
    };
    let faces = m.mesh.face_counts.len();
    println!("cage: {} points, {faces} faces", m.mesh.points.len());

    let t = Instant::now();
    let limit = LimitSurface::new(&m, &LimitOptions::default())?;
    println!(
        "limit surface: {} patches built in {:.3} s",
        limit.num_patches(),
        t.elapsed().as_secs_f64()
    );
    // Points near the surface: a random spot on a random cage face, moved up to 0.05 (about
    // one cage edge) in a random direction; the limit lies up to ~0.03 inside the cage.
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15);
    let pts: Vec<Vec3> = (0..queries)
        .map(|_| {
            let f = ((rng.next_f32() * faces as f32) as usize).min(faces - 1);
            let q = &m.mesh.face_indices[f * 4..f * 4 + 4];
            let c = |i: usize| m.mesh.points[q[i] as usize];
            let (u, v) = (rng.next_f32(), rng.next_f32());
            let on = c(0).lerp(c(1), u).lerp(c(3).lerp(c(2), u), v);
            let dir = Vec3::new(
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
                rng.next_f32() - 0.5,
            );
            on + dir.normalize_or_zero() * 0.05 * rng.next_f32()
        })
        .collect();
    let t = Instant::now();
    let mut worst = 0.0f32;
    for p in &pts {
        worst = worst.max(limit.closest(*p)?.distance);
    }
    let secs = t.elapsed().as_secs_f64();
    println!(
        "closest points: {queries} queries in {secs:.3} s = {:.0} queries/s (farthest {worst:.4})",
        queries as f64 / secs
    );

    for level in 1..=3 {
        let t = Instant::now();
        let (r, _) = refine_uniform(&m, level)?;
        println!(
            "refine level {level}: {} faces, {} points in {:.3} s",
            r.mesh.face_counts.len(),
            r.mesh.points.len(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
