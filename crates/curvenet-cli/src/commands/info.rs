//! `curvenet info`: what a stage holds, in rigging terms.

use anyhow::Result;
use curvenet_model::{BlendShapes, Scene, SkelBinding};
use curvenet_usd::tokens::UsdToken;
use curvenet_usd::StageReader;
use serde_json::json;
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

/// A binding as `info --json` reports it.
fn binding_json(scene: &Scene, b: Option<&SkelBinding>) -> serde_json::Value {
    json!({
        "skeleton": b.map(|b| &scene.skeletons[b.skeleton].path),
        "influencesPerPoint": b.map(|b| b.influences.per_point()),
        "rigid": b.map(|b| b.influences.is_rigid()),
        "skinningMethod": b.map(|b| b.method.token()),
    })
}

/// The names of a prim's blend shapes, as `info --json` reports them.
fn shape_names(shapes: Option<&BlendShapes>) -> &[String] {
    shapes.map_or(&[], |s| s.names.as_slice())
}

/// Merges `b`'s fields into `a` (both JSON objects).
fn merged(mut a: serde_json::Value, b: serde_json::Value) -> serde_json::Value {
    if let (Some(a), serde_json::Value::Object(b)) = (a.as_object_mut(), b) {
        a.extend(b);
    }
    a
}

/// What `info --json` prints: the stage's meshes, the other prims UsdSkel skins (`pointBased`),
/// moves as a whole (`rigid`) or skips with a reason (`unskinned`), skeletons, animations, curvenets (every
/// setting, schema fallbacks included), adjustments and frame range. Also the Python `Stage`'s.
pub fn report(
    stage: &Path,
    reader: &StageReader,
    scene: &Scene,
) -> Result<serde_json::Value, curvenet_usd::UsdError> {
    let frames = curvenet_eval::default_frames(reader, scene)?;
    let meshes: Vec<_> = scene
        .meshes
        .iter()
        .map(|m| {
            let own = json!({
                "path": m.path,
                "points": m.mesh.points.len(),
                "faces": m.mesh.num_faces(),
                "subdivisionScheme": m.subdivision.token(),
                "blendShapes": shape_names(m.blend_shapes.as_ref()),
                "curvenets": scene.curvenets_on(&m.path).iter().map(|&c| &scene.curvenets[c].path).collect::<Vec<_>>(),
            });
            merged(own, binding_json(scene, m.binding.as_ref()))
        })
        .collect();
    let point_based: Vec<_> = scene
        .point_based
        .iter()
        .map(|p| {
            let own = json!({
                "path": p.path,
                "points": p.points.len(),
                "blendShapes": shape_names(p.blend_shapes.as_ref()),
            });
            merged(own, binding_json(scene, p.binding.as_ref()))
        })
        .collect();
    let rigid: Vec<_> = scene
        .rigid
        .iter()
        .map(|r| {
            merged(
                json!({"path": r.path}),
                binding_json(scene, Some(&r.binding)),
            )
        })
        .collect();
    let unskinned: Vec<_> = scene
        .unskinned
        .iter()
        .map(|u| json!({"path": u.path, "reason": u.reason}))
        .collect();
    let skeletons: Vec<_> = scene
        .skeletons
        .iter()
        .map(|s| json!({"path": s.path, "joints": s.skeleton.len(), "animation": s.animation.map(|a| &scene.animations[a].path)}))
        .collect();
    let animations: Vec<_> = scene
        .animations
        .iter()
        .map(|a| json!({"path": a.path, "joints": a.joints.len()}))
        .collect();
    let curvenets: Vec<_> = scene
        .curvenets
        .iter()
        .map(|c| {
            json!({
                "path": c.path,
                "surface": c.surface,
                "controlPoints": c.curvenet.points.len(),
                "splines": c.curvenet.splines.len(),
                "knots": c.curvenet.knots().len(),
                "knotIndices": c.curvenet.knots(),
                "knotPositions": c.curvenet.knots().iter().map(|&k| c.curvenet.points[k as usize].to_array()).collect::<Vec<_>>(),
                "skeleton": c.binding.as_ref().map(|b| &scene.skeletons[b.skeleton].path),
                "settings": c.curvenet,
            })
        })
        .collect();
    let adjustments: Vec<_> = scene
        .adjustments
        .iter()
        .map(|a| json!({"path": a.path, "curvenet": scene.curvenets[a.curvenet].path, "knot": a.knot}))
        .collect();
    let report = json!({
        "stage": stage.display().to_string(),
        "upAxis": scene.up_axis,
        "metersPerUnit": scene.meters_per_unit,
        "timeCodesPerSecond": scene.time.time_codes_per_second,
        "framesPerSecond": scene.time.frames_per_second,
        "frameRange": frames.first().map(|f| [*f, *frames.last().unwrap_or(f)]),
        "meshes": meshes,
        "pointBased": point_based,
        "rigid": rigid,
        "unskinned": unskinned,
        "skeletons": skeletons,
        "animations": animations,
        "curvenets": curvenets,
        "adjustments": adjustments,
    });
    Ok(report)
}
