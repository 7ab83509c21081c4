//! `curvenet refine`: a denser cage of the same limit surface, as a layer over the stage.

use anyhow::Result;
use serde_json::json;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

pub const HELP: &str = "\
The output sublayers the input by relative path and carries `over` opinions for each refined mesh: \
points, faceVertexCounts, faceVertexIndices, extent, the refined creases and corners (OpenSubdiv's \
own refined sharpness), and every per-point or per-face value refined with them (vertex, varying \
and uniform primvars, normals, UsdSkel joint influences, holeIndices, face GeomSubsets). \
subdivisionScheme is kept: the denser cage has the same limit surface. What cannot follow \
(face-varying primvars, blend shapes, point subsets) is blocked in the output and listed on stderr. \
The file appears only when complete, and never over the input.

Needs a build with OpenSubdiv: cargo build -p curvenet-cli --features opensubdiv \
(Debian packages cmake and libclang-dev). Without it the command exits 2.

Examples:
  curvenet refine examples/arm/shot_skin.usda --level 2 --mesh /Arm/Mesh -o out/arm_level2.usdc
  curvenet refine model.usda --level 1 --mesh /Char/Body -o body_dense.usda --json";

pub fn run(
    stage: &Path,
    level: u32,
    output: &Path,
    meshes: &[String],
    as_json: bool,
) -> Result<ExitCode> {
    if !curvenet_subdiv::OPENSUBDIV {
        eprintln!(
            "curvenet: error: refine needs OpenSubdiv, which this build lacks: rebuild with `cargo build -p curvenet-cli --features opensubdiv` (needs Debian cmake and libclang-dev)"
        );
        return Ok(ExitCode::from(2));
    }
    if level > curvenet_subdiv::MAX_LEVEL {
        eprintln!(
            "curvenet: error: --level {level}: the deepest refinement is {} (each level multiplies the faces by 4)",
            curvenet_subdiv::MAX_LEVEL
        );
        return Ok(ExitCode::from(2));
    }
    if same_file(stage, output) {
        eprintln!(
            "curvenet: error: {}: -o names the input stage; the refined layer sublayers the input, so write it to another file",
            output.display()
        );
        return Ok(ExitCode::from(2));
    }
    let start = Instant::now();
    let report = curvenet_eval::refine::refine_stage(stage, output, level, meshes)?;
    let seconds = start.elapsed().as_secs_f64();
    for w in &report.warnings {
        eprintln!("curvenet: warning: {w}");
    }
    if as_json {
        let meshes: Vec<_> = report
            .meshes
            .iter()
            .map(|m| {
                json!({
                    "path": m.path,
                    "subdivisionScheme": m.scheme,
                    "cagePoints": m.cage_points,
                    "cageFaces": m.cage_faces,
                    "points": m.points,
                    "faces": m.faces,
                    "creaseEdges": m.crease_edges,
                    "corners": m.corners,
                    "refined": m.refined,
                    "blocked": m.blocked.iter().map(|(p, why)| json!({"property": p, "reason": why})).collect::<Vec<_>>(),
                    "maxDroppedWeight": m.max_dropped_weight,
                })
            })
            .collect();
        let doc = json!({
            "input": stage.display().to_string(),
            "output": output.display().to_string(),
            "sublayer": report.sublayer,
            "level": report.level,
            "meshes": meshes,
            "warnings": report.warnings,
            "seconds": seconds,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        for m in &report.meshes {
            println!(
                "{}: {} points, {} faces -> {} points, {} faces ({} crease edges, {} corners)",
                m.path, m.cage_points, m.cage_faces, m.points, m.faces, m.crease_edges, m.corners
            );
        }
        println!(
            "refined {} mesh(es) to level {} in {:.2} s, to {}",
            report.meshes.len(),
            level,
            seconds,
            output.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether `a` and `b` are one file (or, when either is missing, one path).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => std::path::absolute(a).ok() == std::path::absolute(b).ok(),
    }
}
