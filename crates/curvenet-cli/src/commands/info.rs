//! `curvenet info`: what a stage holds, in rigging terms.

use anyhow::Result;
use curvenet_model::{BlendShapes, Scene, SkelBinding};
use curvenet_usd::tokens::UsdToken;
use curvenet_usd::StageReader;
use std::path::Path;
use std::process::ExitCode;

pub fn run(stage: &Path, as_json: bool) -> Result<ExitCode> {
    // A report reads the stage; it binds no deformer (a rig that cannot bind is still described).
    let mut reader = StageReader::open(stage)?;
    let scene = &reader.read_scene()?;
    let frames = curvenet_eval::default_frames(&reader, scene)?;
    if as_json {
        let report = report(stage, &reader, scene)?;
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", stage.display());
    match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => println!(
            "  frames {a}..{b} at {} time codes per second",
            scene.time.time_codes_per_second
        ),
        _ => println!("  no frame range"),
    }
    println!(
        "  up axis {}, {} metres per unit",
        scene.up_axis, scene.meters_per_unit
    );
    for m in &scene.meshes {
        let skin = match &m.binding {
            Some(b) => skinned_to(scene, b),
            None => "not skinned".into(),
        };
        println!(
            "  mesh {}: {} points, {} faces, {skin}{}",
            m.path,
            m.mesh.points.len(),
            m.mesh.num_faces(),
            shapes_note(m.blend_shapes.as_ref())
        );
    }
    for p in &scene.point_based {
        let skin = match &p.binding {
            Some(b) => skinned_to(scene, b),
            None => "not skinned".into(),
        };
        println!(
            "  point-based {}: {} points, {skin}{}",
            p.path,
            p.points.len(),
            shapes_note(p.blend_shapes.as_ref())
        );
    }
    for r in &scene.rigid {
        println!(
            "  rigid {}: moved as a whole, {}",
            r.path,
            skinned_to(scene, &r.binding)
        );
    }
    for u in &scene.unskinned {
        println!("  not skinned {}: {}", u.path, u.reason);
    }
    for s in &scene.skeletons {
        let anim = s.animation.map_or("no animation".to_string(), |a| {
            format!("animated by {}", scene.animations[a].path)
        });
        println!("  skeleton {}: {} joints, {anim}", s.path, s.skeleton.len());
    }
    for a in &scene.animations {
        println!("  animation {}: {} joints", a.path, a.joints.len());
    }
    for c in &scene.curvenets {
        println!(
            "  curvenet {}: {} splines, {} knots, on {}, {:?} deformer",
            c.path,
            c.curvenet.splines.len(),
            c.curvenet.knots().len(),
            c.surface.as_deref().unwrap_or("(no surface)"),
            c.curvenet.deformer
        );
    }
    for a in &scene.adjustments {
        println!(
            "  adjustment {}: knot {} of {}",
            a.path, a.knot, scene.curvenets[a.curvenet].path
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// "skinned to SKELETON (METHOD, N influences per point[, rigid])".
fn skinned_to(scene: &Scene, b: &SkelBinding) -> String {
    format!(
        "skinned to {} ({}, {} influences per point{})",
        scene.skeletons[b.skeleton].path,
        b.method.token(),
        b.influences.per_point(),
        if b.influences.is_rigid() {
            ", rigid"
        } else {
            ""
        }
    )
}

/// ", N blend shape(s)" when there are any.
fn shapes_note(shapes: Option<&BlendShapes>) -> String {
    match shapes.map(|s| s.names.len()) {
        Some(1) => ", 1 blend shape".to_string(),
        Some(n) => format!(", {n} blend shapes"),
        None => String::new(),
    }
}

/// What `info --json` prints: the library's [`curvenet_eval::report::SceneReport`] of the stage
/// (keys sorted, as every `--json` document prints them).
pub fn report(
    stage: &Path,
    reader: &StageReader,
    scene: &Scene,
) -> Result<serde_json::Value, curvenet_usd::UsdError> {
    let report = curvenet_eval::report::SceneReport::new(stage, reader, scene)?;
    serde_json::to_value(&report).map_err(|e| curvenet_usd::UsdError {
        file: stage.to_path_buf(),
        prim: None,
        property: None,
        message: format!("the scene report: {e}"),
    })
}
