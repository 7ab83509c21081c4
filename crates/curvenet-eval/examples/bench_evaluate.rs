//! In-process timings of one stage's evaluation, for bench/skinning.py (JSON on stdout):
//! `cargo r --release -p curvenet-eval --example bench_evaluate -- STAGE [REPEATS]`.
//!
//! * `evaluateSeconds`: every frame through `Evaluator::evaluate` (pose reads, transforms,
//!   skinning), results dropped as it goes, so memory is reused as a long-running process would.
//! * `kernelSeconds`: the skinning kernel alone (linear or dual-quaternion, as each mesh's
//!   binding says) over the same points and frames.
//!
//! Each is the best of REPEATS runs (default 5).
use curvenet_eval::Evaluator;
use curvenet_model::SkinningMethod;
use curvenet_skin::{dqs, lbs};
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
        let (rest, id) = (&mesh.mesh.points, glam::DMat4::IDENTITY);
        kernel += best(&mut || {
            for _ in &frames {
                match b.method {
                    SkinningMethod::ClassicLinear => {
                        lbs::skin_points(rest, &b.geom_bind, &skin, &id, &b.influences, &mut out)
                    }
                    SkinningMethod::DualQuaternion => dqs::skin_points(
                        rest,
                        &b.geom_bind,
                        &skin,
                        b.joints.as_deref(),
                        &id,
                        &b.influences,
                        &mut out,
                    ),
                }
            }
        });
    }
    println!(
        "{{\"frames\": {}, \"skinnedPoints\": {points}, \"evaluateSeconds\": {evaluate}, \"kernelSeconds\": {kernel}}}",
        frames.len()
    );
}
