//! `curvenet check`: one finding per problem, each naming the prim (and property) it is about.
//!
//! Reading goes through the same scene reader as the evaluator, in its collecting mode: a prim
//! that would stop a bake is a finding here, and the rest of the stage is still checked.

use curvenet_eval::Evaluator;
use curvenet_geom::{Aabb, CubicBezier, Surface};
use curvenet_model::{CurvenetPrim, DeformerMethod, Influences, MeshPrim, Scene};
use curvenet_profile::deformer::ProfileDeformer;
use curvenet_usd::{tokens, StageReader, UsdError};
use glam::{DMat4, Vec3};
use serde::Serialize;
use std::path::Path;

mod reach;

/// Default tolerance of a knot's distance to its surface, relative to the mesh's bounding-box
/// diagonal (when `curvenet:surfaceTolerance` is 0).
pub const DEFAULT_SURFACE_TOLERANCE: f32 = 1e-3;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    pub prim: Option<String>,
    pub property: Option<String>,
    /// A stable identifier for scripts: `unreadable`, `no-surface`, `knot-off-surface`, …
    pub code: &'static str,
    pub message: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub file: String,
    pub findings: Vec<Finding>,
}

impl Report {
    /// One line per finding: `file: prim.property: message [code]`.
    pub fn lines(&self) -> Vec<String> {
        self.findings
            .iter()
            .map(|f| {
                let site = match (&f.prim, &f.property) {
                    (Some(p), Some(q)) => format!(": {p}.{q}"),
                    (Some(p), None) => format!(": {p}"),
                    _ => String::new(),
                };
                format!("{}{site}: {} [{}]", self.file, f.message, f.code)
            })
            .collect()
    }
}

fn finding(prim: &str, property: Option<&str>, code: &'static str, message: String) -> Finding {
    Finding {
        prim: Some(prim.to_string()),
        property: property.map(str::to_string),
        code,
        message,
    }
}

/// Checks the stage at `path`. Errs only when the file cannot be opened as a stage at all.
pub fn check(path: &Path) -> Result<Report, UsdError> {
    check_with_overrides(path, &[])
}

/// [`check`] with some layers read from the given usda text instead of their files
/// ([`StageReader::open_with_overrides`]): checks pending, unsaved edits.
pub fn check_with_overrides(
    path: &Path,
    overrides: &[(std::path::PathBuf, String)],
) -> Result<Report, UsdError> {
    // Evaluating binds every deformer as a bake would; when that works, nothing need be bound
    // again to find a curvenet the profile deformer cannot cut along.
    if let Ok(mut evaluator) = Evaluator::open_with_overrides(path, overrides) {
        return check_evaluated(path, &mut evaluator);
    }
    let mut reader = StageReader::open_with_overrides(path, overrides)?;
    let (scene, problems) = reader.read_scene_collecting()?;
    let mut findings: Vec<Finding> = problems
        .into_iter()
        .map(|e| Finding {
            prim: e.prim,
            property: e.property,
            code: "unreadable",
            message: e.message,
        })
        .collect();
    findings.extend(scene_findings(&mut reader, &scene, true)?);
    Ok(Report {
        file: path.display().to_string(),
        findings,
    })
}

/// [`check`] of the stage `evaluator` has open (`file`, as reports name it), with the
/// deformers it bound: nothing is read or bound again (an editor checks its live state so).
/// The evaluator having bound the stage, every prim read.
pub fn check_evaluated(file: &Path, evaluator: &mut Evaluator) -> Result<Report, UsdError> {
    let (reader, scene) = evaluator.reader_and_scene();
    let mut findings = scene_findings(reader, scene, false)?;
    let far = reach::far_vertices(reader, scene)?;
    findings.extend(reach::reach_findings(evaluator, &far)?);
    Ok(Report {
        file: file.display().to_string(),
        findings,
    })
}

/// The findings about what `scene` holds (all but the evaluated ones); `bind`: whether to bind
/// each profile deformer to find out if it can (no evaluator did).
fn scene_findings(
    reader: &mut StageReader,
    scene: &Scene,
    bind: bool,
) -> Result<Vec<Finding>, UsdError> {
    let mut findings: Vec<Finding> = scene
        .unskinned
        .iter()
        .map(|u| {
            finding(
                &u.path,
                Some(tokens::JOINT_INDICES),
                "not-skinned",
                format!(
                    "has joint influences but UsdSkel does not skin it: {}",
                    u.reason
                ),
            )
        })
        .collect();
    for m in &scene.meshes {
        if let Some(b) = &m.binding {
            findings.extend(weight_sums(&m.path, &b.influences, m.mesh.points.len()));
        }
    }
    let mut sampled: Vec<(usize, Vec<Vec3>)> = Vec::new();
    for (i, c) in scene.curvenets.iter().enumerate() {
        findings.extend(check_curvenet(reader, scene, c, bind)?);
        if let Some(samples) = world_samples(reader, c, scene.time.start)? {
            sampled.push((i, samples));
        }
    }
    findings.extend(overlaps(scene, &sampled));
    Ok(findings)
}

fn weight_sums(prim: &str, infl: &Influences, points: usize) -> Option<Finding> {
    let n = if infl.is_rigid() { 1 } else { points };
    let bad: Vec<usize> = (0..n)
        .filter(|&p| {
            let s: f32 = infl.of_point(p).1.iter().sum();
            s != 0.0 && (s - 1.0).abs() > curvenet_model::WEIGHT_SUM_TOLERANCE
        })
        .collect();
    let first = *bad.first()?;
    let sum: f32 = infl.of_point(first).1.iter().sum();
    Some(finding(
        prim,
        Some(tokens::JOINT_WEIGHTS),
        "weights-not-normalized",
        format!(
            "{} point(s) have weights that do not sum to 1 (point {first}: {sum})",
            bad.len()
        ),
    ))
}

/// The findings of curvenet `c`; `bind`: whether to bind its profile deformer to find out if it
/// can (the caller's evaluator did not).
fn check_curvenet(
    reader: &mut StageReader,
    scene: &Scene,
    c: &CurvenetPrim,
    bind: bool,
) -> Result<Vec<Finding>, UsdError> {
    let mut out = Vec::new();
    let net = &c.curvenet;
    let diag = Aabb::from_points(&net.points)
        .diagonal()
        .max(f32::MIN_POSITIVE);
    if net.splines.is_empty() {
        out.push(finding(
            &c.path,
            Some(tokens::SPLINE_INDICES),
            "empty",
            "has no splines".into(),
        ));
    }
    for s in 0..net.splines.len() {
        if net.segment(&net.points, s).control_polygon_length() <= 1e-7 * diag {
            out.push(finding(
                &c.path,
                Some(tokens::SPLINE_INDICES),
                "zero-length-spline",
                format!("spline {s} has zero length"),
            ));
        }
    }
    let knots = net.knots();
    let bound = c.binding.as_ref().map_or(0, |b| {
        knots
            .iter()
            .filter(|&&k| b.influences.of_point(k as usize).1.iter().sum::<f32>() > 0.0)
            .count()
    });
    let skinned_mesh = c
        .surface
        .as_ref()
        .and_then(|s| scene.meshes.iter().find(|m| &m.path == s))
        .filter(|m| m.binding.is_some());
    if let Some(mesh) = skinned_mesh.filter(|_| bound < knots.len()) {
        // Unbound knots stay where they were drawn while skinning moves the surface under them,
        // and the deformer pulls that surface back toward them.
        out.push(finding(
            &c.path,
            Some(tokens::JOINT_WEIGHTS),
            "unbound-knots",
            format!(
                "{} of {} knots are bound to nothing, so they stay at rest while skinning moves {} \
                 under them; bind them by the skin (curvenet bind --from-skin) or to joints",
                knots.len() - bound,
                knots.len(),
                mesh.path
            ),
        ));
    } else if bound > 0 && bound < knots.len() {
        out.push(finding(
            &c.path,
            Some(tokens::JOINT_WEIGHTS),
            "partly-bound",
            format!(
                "{bound} of {} knots are bound to joints; the others have no weight",
                knots.len()
            ),
        ));
    }
    if let Some(b) = &c.binding {
        out.extend(weight_sums(&c.path, &b.influences, net.points.len()));
    }
    let Some(mesh_path) = &c.surface else {
        out.push(finding(
            &c.path,
            Some(tokens::SURFACE),
            "no-surface",
            "names no mesh".into(),
        ));
        return Ok(out);
    };
    let Some(mesh) = scene.meshes.iter().find(|m| &m.path == mesh_path) else {
        return Ok(out);
    };
    let t = scene.time.start;
    let to_mesh =
        reader.local_to_world(mesh_path, t)?.inverse() * reader.local_to_world(&c.path, t)?;
    // The surface `curvenet draw` snaps knots to: the limit surface of a subdividing mesh.
    let Ok((surface, _)) = curvenet_subdiv::authoring_surface(&mesh.subdiv_mesh()) else {
        out.push(finding(
            mesh_path,
            None,
            "bad-surface",
            "has no surface to measure knots against".into(),
        ));
        return Ok(out);
    };
    let tol_rel = if net.surface_tolerance > 0.0 {
        net.surface_tolerance
    } else {
        DEFAULT_SURFACE_TOLERANCE
    };
    let tol = tol_rel * mesh.mesh.bounds().diagonal();
    for k in net.knots() {
        let p = to_mesh
            .transform_point3(net.points[k as usize].as_dvec3())
            .as_vec3();
        if let Ok(hit) = surface.closest(p) {
            if hit.distance > tol {
                out.push(finding(
                    &c.path,
                    Some(tokens::POINTS),
                    "knot-off-surface",
                    format!(
                        "knot {k} is {:.3e} from {mesh_path} (tolerance {tol:.3e})",
                        hit.distance
                    ),
                ));
            }
        }
    }
    out.extend(bind_pose_off_surface(
        reader, scene, c, mesh, &surface, tol,
    )?);
    // Binding says nothing new about a curvenet with no splines or a collapsed one (those
    // findings already name the cause); any other finding may hide a bind failure too.
    let hopeless = out
        .iter()
        .any(|f| matches!(f.code, "empty" | "zero-length-spline"));
    if bind && !hopeless && net.deformer == DeformerMethod::Profile {
        out.extend(profile_binds(c, mesh, to_mesh));
    }
    Ok(out)
}

/// Where UsdSkel's own skinning puts a bound curvenet's knots at the bind pose (every joint at
/// its bind transform), against where the mesh is then: a geomBindTransform that does not place
/// the curvenet relative to its skeleton as it was drawn moves (or mirrors) every knot, and a
/// renderer running UsdSkel shows that.
fn bind_pose_off_surface(
    reader: &mut StageReader,
    scene: &Scene,
    c: &CurvenetPrim,
    mesh: &MeshPrim,
    surface: &Surface,
    tol: f32,
) -> Result<Option<Finding>, UsdError> {
    let Some(b) = &c.binding else {
        return Ok(None);
    };
    let t = scene.time.start;
    let skel_to_world = reader.local_to_world(&scene.skeletons[b.skeleton].path, t)?;
    let knot_to_world = skel_to_world * b.geom_bind;
    let mesh_to_world = match &mesh.binding {
        Some(m) => reader.local_to_world(&scene.skeletons[m.skeleton].path, t)? * m.geom_bind,
        None => reader.local_to_world(&mesh.path, t)?,
    };
    let to_mesh = mesh_to_world.inverse() * knot_to_world;
    let mut off = Vec::new();
    for k in c.curvenet.knots() {
        let p = to_mesh.transform_point3(c.curvenet.points[k as usize].as_dvec3());
        if let Ok(hit) = surface.closest(p.as_vec3()) {
            if hit.distance > tol {
                off.push((k, hit.distance));
            }
        }
    }
    let Some(&(k, d)) = off.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
        return Ok(None);
    };
    Ok(Some(finding(
        &c.path,
        Some(tokens::GEOM_BIND_TRANSFORM),
        "bind-pose-off-surface",
        format!(
            "at the bind pose UsdSkel skins {} of {} knots off {} (knot {k}: {d:.3e}, tolerance \
             {tol:.3e}): the geomBindTransform does not place the curvenet relative to {} as \
             drawn; `curvenet bind` authors the right one",
            off.len(),
            c.curvenet.knots().len(),
            mesh.path,
            scene.skeletons[b.skeleton].path
        ),
    )))
}

/// Binds the profile deformer as a bake would: a curvenet it cannot cut the mesh along is a
/// finding here rather than a failed bake later.
fn profile_binds(c: &CurvenetPrim, mesh: &MeshPrim, to_mesh: DMat4) -> Option<Finding> {
    let mut net = c.curvenet.clone();
    for p in &mut net.points {
        *p = to_mesh.transform_point3(p.as_dvec3()).as_vec3();
    }
    let options = curvenet_eval::profile_options(mesh, &net);
    let e = ProfileDeformer::bind(&mesh.mesh, &net, &options).err()?;
    Some(finding(
        &c.path,
        e.param().map(tokens::param_property),
        "profile-cannot-bind",
        format!("the profile deformer cannot bind: {e}"),
    ))
}

/// Points along every spline of a curvenet, in world space (for overlap tests).
fn world_samples(
    reader: &mut StageReader,
    c: &CurvenetPrim,
    time: f64,
) -> Result<Option<Vec<Vec3>>, UsdError> {
    if c.surface.is_none() {
        return Ok(None);
    }
    let xf: DMat4 = reader.local_to_world(&c.path, time)?;
    let net = &c.curvenet;
    let mut out = Vec::new();
    for s in 0..net.splines.len() {
        let seg: CubicBezier = net.segment(&net.points, s);
        for i in 0..=16 {
            out.push(
                xf.transform_point3(seg.eval(i as f32 / 16.0).as_dvec3())
                    .as_vec3(),
            );
        }
    }
    Ok(Some(out))
}

/// Two curvenets on one mesh whose curves come closer than a small fraction of the mesh size
/// would cut the same surface twice.
fn overlaps(scene: &Scene, sampled: &[(usize, Vec<Vec3>)]) -> Vec<Finding> {
    let mut out = Vec::new();
    for (a, (ia, sa)) in sampled.iter().enumerate() {
        for (ib, sb) in sampled.iter().skip(a + 1) {
            let (ca, cb) = (&scene.curvenets[*ia], &scene.curvenets[*ib]);
            if ca.surface != cb.surface {
                continue;
            }
            let Some(mesh) = scene
                .meshes
                .iter()
                .find(|m| Some(&m.path) == ca.surface.as_ref())
            else {
                continue;
            };
            let tol = 1e-3 * mesh.mesh.bounds().diagonal();
            let close = sa.iter().any(|p| sb.iter().any(|q| p.distance(*q) < tol));
            if close {
                out.push(finding(
                    &ca.path,
                    Some(tokens::SURFACE),
                    "overlapping-curvenets",
                    format!("overlaps {} on {}", cb.path, mesh.path),
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn example(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/arm")
            .join(name)
    }

    /// `shot` (an example stage) with `lines` authored on the elbow curvenet, in a layer of its
    /// own.
    fn broken(dir: &Path, shot: &str, lines: &str) -> PathBuf {
        let path = dir.join("broken.usda");
        std::fs::write(
            &path,
            format!(
                "#usda 1.0\n(\n    subLayers = [@{}@]\n)\n\nover \"Arm\"\n{{\n    over \"ElbowNet\"\n    {{\n        {lines}\n    }}\n}}\n",
                example(shot).display()
            ),
        )
        .unwrap();
        path
    }

    /// The findings of `check`, as `(code, prim, property)`.
    fn findings(path: &Path) -> Vec<(&'static str, String, Option<String>)> {
        check(path)
            .unwrap()
            .findings
            .into_iter()
            .map(|f| (f.code, f.prim.unwrap_or_default(), f.property))
            .collect()
    }

    fn one(code: &'static str, property: &str) -> Vec<(&'static str, String, Option<String>)> {
        vec![(
            code,
            "/Arm/ElbowNet".to_string(),
            Some(property.to_string()),
        )]
    }

    #[test]
    fn the_examples_are_clean() {
        for shot in ["shot.usda", "shot_wire.usda"] {
            let report = check(&example(shot)).unwrap();
            assert_eq!(report.findings, vec![], "{shot}");
        }
    }

    #[test]
    fn each_problem_is_one_finding() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (
                "shot.usda",
                "int[] curvenet:splineIndices = [0, 1, 2, 999]",
                one("unreadable", "curvenet:splineIndices"),
            ),
            (
                "shot.usda",
                "uniform int curvenet:samplesPerSpline = 0",
                one("profile-cannot-bind", "curvenet:samplesPerSpline"),
            ),
            (
                "shot_wire.usda",
                "float curvenet:wire:dropoffDistance = 0",
                // The animator's adjustment of the unreadable curvenet says so in turn.
                [
                    one("unreadable", "curvenet:wire:dropoffDistance"),
                    vec![(
                        "unreadable",
                        "/Arm/ElbowTopAdjust".to_string(),
                        Some("curvenet:adjust:curvenet".to_string()),
                    )],
                ]
                .concat(),
            ),
            (
                "shot.usda",
                "rel curvenet:surface = </Arm/Skel>",
                one("unreadable", "curvenet:surface"),
            ),
        ];
        for (shot, lines, want) in cases {
            let path = broken(dir.path(), shot, lines);
            assert_eq!(findings(&path), want, "{lines}");
        }
    }

    #[test]
    fn findings_read_as_one_line_each() {
        let dir = tempfile::tempdir().unwrap();
        let path = broken(
            dir.path(),
            "shot.usda",
            "int[] curvenet:splineIndices = [0, 1, 2, 999]",
        );
        let report = check(&path).unwrap();
        assert_eq!(
            report.lines(),
            vec![format!(
                "{}: /Arm/ElbowNet.curvenet:splineIndices: curvenet:splineIndices[3] = 999 is out of range for {} points [unreadable]",
                path.display(),
                StageReader::open(&example("shot.usda"))
                    .unwrap()
                    .read_scene()
                    .unwrap()
                    .curvenets[0]
                    .curvenet
                    .points
                    .len()
            )]
        );
    }
}
