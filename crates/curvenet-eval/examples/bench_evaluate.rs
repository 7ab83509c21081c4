//! In-process timings of one stage's evaluation, for bench/skinning.py (JSON on stdout):
//! `cargo r --release -p curvenet-eval --example bench_evaluate -- STAGE [REPEATS]`.
//!
//! * `evaluateSeconds`: every frame through `Evaluator::evaluate` (pose reads, transforms,
//!   skinning), results dropped as it goes, so memory is reused as a long-running process would.
//! * `kernelSeconds`: the linear-blend kernel alone over the same points and frames.
//!
//! Each is the best of REPEATS runs (default 5).
use curvenet_eval::Evaluator;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: bench_evaluate STAGE [REPEATS]");
        std::process::exit(2);
    };
    let repeats: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(5);
    let mut eval = match Evaluator::open(std::path::Path::new(&path)) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let frames = eval.default_frames().unwrap_or_default();
    let best = |f: &mut dyn FnMut()| {
        (0..repeats)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let evaluate = best(&mut || {
        for &t in &frames {
            if let Err(e) = eval.evaluate(t) {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    });
    let scene = eval.scene();
    let mut points = 0usize;
    let mut kernel = 0.0;
    for mesh in &scene.meshes {
        let Some(b) = &mesh.binding else { continue };
        points += mesh.mesh.points.len();
        let skin = vec![glam::DMat4::IDENTITY; scene.skeletons[b.skeleton].skeleton.len()];
        let mut out = vec![glam::Vec3::ZERO; mesh.mesh.points.len()];
        kernel += best(&mut || {
            for _ in &frames {
                curvenet_skin::lbs::skin_points(
                    &mesh.mesh.points,
                    &b.geom_bind,
                    &skin,
                    &glam::DMat4::IDENTITY,
                    &b.influences,
                    &mut out,
                );
            }
        });
    }
    println!(
        "{{\"frames\": {}, \"skinnedPoints\": {points}, \"evaluateSeconds\": {evaluate}, \"kernelSeconds\": {kernel}}}",
        frames.len()
    );
}
