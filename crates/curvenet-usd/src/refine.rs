//! Writing a uniformly refined layer: it sublayers the input (by relative path) and carries, for
//! each refined mesh, `over` opinions on its topology and every per-point or per-face value, so
//! the stage reads as the denser cage.
//!
//! The mesh keeps its `subdivisionScheme`: the refined points, polygons and OpenSubdiv's refined
//! crease and corner sharpness describe the *same* limit surface, so a renderer shows what it
//! showed before while tools that work on the cage get more of it. (Switching the scheme to
//! `none` would turn the proxy into a faceted approximation instead.)
//!
//! What a new point count invalidates, and what happens to it:
//!
//! * `vertex` primvars (and `normals`, `velocities`, `accelerations`) of float or double types:
//!   refined with the scheme's weights; `varying` ones linearly. Indexed ones are expanded and
//!   written plain, their `:indices` blocked. Normals are renormalised. Every time sample is
//!   refined, as are the points'.
//! * `uniform` primvars: each refined face takes its cage face's value, by authoring
//!   `:indices` (the values stay as they are).
//! * UsdSkel `jointIndices`/`jointWeights` with vertex interpolation: refined per joint like
//!   positions, keeping each point's heaviest `elementSize` joints (see
//!   [`curvenet_subdiv::Refinement::influences`]).
//! * `holeIndices` and face `GeomSubset`s: every refined face of a listed cage face.
//! * What cannot follow — face-varying primvars (OpenSubdiv's face-varying channels are not in
//!   the binding), vertex primvars of non-float types, blend shapes (their offsets index the
//!   cage's points), point or edge subsets — is *blocked* in the refined layer and reported, never
//!   left with a length that no longer matches.

mod arrays;

use crate::error::UsdError;
use crate::read::StageReader;
use crate::value::to_gf_vec3f;
use arrays::{flatten, from_floats, normalize3, to_floats};
use curvenet_geom::Aabb;
use curvenet_subdiv::{Refinement, Scheme, SubdivMesh};
use glam::Vec3;
use openusd::sdf::{
    self, AttributeSpecMut, FieldKey, LayerOffset, PrimSpecMut, Value, Variability,
};
use openusd::usd;
use std::collections::{BTreeSet, HashSet};
use std::path::Path;

/// What was done to one mesh.
#[derive(Clone, Debug, Default)]
pub struct RefinedMesh {
    pub path: String,
    pub scheme: &'static str,
    pub cage_points: usize,
    pub cage_faces: usize,
    pub points: usize,
    pub faces: usize,
    /// Refined crease edges and corners carried into the layer.
    pub crease_edges: usize,
    pub corners: usize,
    /// Properties rewritten for the refined topology (besides points and topology).
    pub refined: Vec<String>,
    /// Properties blocked because they cannot follow, each with the reason.
    pub blocked: Vec<(String, String)>,
    /// For refined skinning influences: the largest fraction of a point's weight the
    /// `elementSize` cut dropped.
    pub max_dropped_weight: Option<f32>,
}

/// What [`refine_stage`] wrote.
#[derive(Clone, Debug, Default)]
pub struct RefineReport {
    pub level: u32,
    /// The input, as the output's sublayer path names it.
    pub sublayer: String,
    pub meshes: Vec<RefinedMesh>,
    /// One line per blocked property (`file: prim.property: why`), for stderr.
    pub warnings: Vec<String>,
}

/// Properties rewritten from the refinement itself, not interpolated.
const TOPOLOGY: [&str; 10] = [
    "points",
    "faceVertexCounts",
    "faceVertexIndices",
    "extent",
    "creaseIndices",
    "creaseLengths",
    "creaseSharpnesses",
    "cornerIndices",
    "cornerSharpnesses",
    "holeIndices",
];
const JOINT_INDICES: &str = "primvars:skel:jointIndices";
const JOINT_WEIGHTS: &str = "primvars:skel:jointWeights";

/// One property opinion for the refined layer.
struct Opinion {
    prim: String,
    name: String,
    type_name: String,
    default: Option<Value>,
    samples: Vec<(f64, Value)>,
}

impl Opinion {
    fn block(prim: &str, name: &str, type_name: &str) -> Opinion {
        Opinion {
            prim: prim.to_string(),
            name: name.to_string(),
            type_name: type_name.to_string(),
            default: Some(Value::ValueBlock),
            samples: Vec::new(),
        }
    }
}

/// Refines `meshes` of the stage at `input` (empty: every mesh whose scheme subdivides) `level`
/// times and writes the layer over it to `out`, atomically.
pub fn refine_stage(
    input: &Path,
    out: &Path,
    level: u32,
    meshes: &[String],
) -> Result<RefineReport, UsdError> {
    let (dir, _) = crate::write::check_output(out)?;
    if is_same_file(input, out) {
        return Err(UsdError::file(
            out,
            "is the input stage; write the refined layer to another file (it sublayers the input)",
        ));
    }
    let sublayer = crate::bake::relative_path(input, &dir).map_err(|m| UsdError::file(input, m))?;
    let mut reader = StageReader::open(input)?;
    let (scene, problems) = reader.read_scene_collecting()?;
    let mut chosen = Vec::new();
    if meshes.is_empty() {
        chosen.extend(
            scene
                .meshes
                .iter()
                .filter(|m| m.subdiv_mesh().scheme != Scheme::None),
        );
    } else {
        for path in meshes {
            match scene.meshes.iter().find(|m| &m.path == path) {
                Some(m) => chosen.push(m),
                None => {
                    // A mesh that did not read says why; anything else is not a mesh.
                    let why = problems
                        .iter()
                        .find(|e| e.to_string().contains(path.as_str()));
                    return Err(match why {
                        Some(e) => e.clone(),
                        None => UsdError::prim(input, path, "is not a Mesh on the stage"),
                    });
                }
            }
        }
    }
    if chosen.is_empty() {
        return Err(UsdError::file(
            input,
            "has no mesh whose subdivisionScheme subdivides; name one with --mesh",
        ));
    }
    let mut report = RefineReport {
        level,
        sublayer: sublayer.clone(),
        ..RefineReport::default()
    };
    let mut opinions = Vec::new();
    for m in chosen {
        let sub = m.subdiv_mesh();
        let r = Refinement::new(&sub, level).map_err(|e| UsdError::prim(input, &m.path, e))?;
        let (done, ops) = refine_mesh(&reader, &m.path, &sub, &r)?;
        for (name, why) in &done.blocked {
            report.warnings.push(format!(
                "{}: {}.{name}: blocked: {why}",
                input.display(),
                m.path
            ));
        }
        report.meshes.push(done);
        opinions.extend(ops);
    }
    let layer = build_layer(&mut reader, out, &sublayer, level, opinions)?;
    crate::write::save_layer_atomic(&layer, out)?;
    Ok(report)
}

/// Whether `a` and `b` name the same file (both existing), or the same path.
fn is_same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => std::path::absolute(a).ok() == std::path::absolute(b).ok(),
    }
}

fn flat(points: &[Vec3]) -> Vec<f32> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

fn points_value(data: Vec<f32>) -> Value {
    from_floats(arrays::Kind::Float(3), data)
}

fn extent_value(flat_points: &[f32]) -> Value {
    let pts: Vec<Vec3> = flat_points.chunks_exact(3).map(Vec3::from_slice).collect();
    Value::Vec3fVec(
        Aabb::from_points(&pts)
            .to_extent()
            .iter()
            .copied()
            .map(to_gf_vec3f)
            .collect(),
    )
}

/// The opinions that make `path` the refined cage `r` of `sub`.
fn refine_mesh(
    reader: &StageReader,
    path: &str,
    sub: &SubdivMesh,
    r: &Refinement,
) -> Result<(RefinedMesh, Vec<Opinion>), UsdError> {
    let file = reader.file().to_path_buf();
    let err = |name: &str, e: &dyn std::fmt::Display| UsdError::property(&file, path, name, e);
    let refined = &r.mesh;
    let mut done = RefinedMesh {
        path: path.to_string(),
        scheme: curvenet_subdiv::scheme_token(sub.scheme),
        cage_points: sub.mesh.points.len(),
        cage_faces: sub.mesh.face_counts.len(),
        points: refined.mesh.points.len(),
        faces: refined.mesh.face_counts.len(),
        crease_edges: refined.tags.creases.len(),
        corners: refined.tags.corners.len(),
        ..RefinedMesh::default()
    };
    let op = |name: &str, ty: &str, default: Option<Value>, samples: Vec<(f64, Value)>| Opinion {
        prim: path.to_string(),
        name: name.to_string(),
        type_name: ty.to_string(),
        default,
        samples,
    };
    let mut ops = Vec::new();
    // Points: the default (what `sub` was read from, when authored) and every time sample.
    let cage_flat = flat(&sub.mesh.points);
    let (mut pts_default, mut ext_default) = (None, None);
    if reader.value(path, "points", None)?.is_some()
        || reader.sample_times(path, "points")?.is_empty()
    {
        let p = flat(&refined.mesh.points);
        ext_default = Some(extent_value(&p));
        pts_default = Some(points_value(p));
    }
    let (mut pts_samples, mut ext_samples) = (Vec::new(), Vec::new());
    for t in reader.sample_times(path, "points")? {
        let Some(v) = reader.value(path, "points", Some(t))? else {
            continue;
        };
        let (_, data) = to_floats(&v)
            .filter(|(_, d)| d.len() == cage_flat.len())
            .ok_or_else(|| {
                err(
                    "points",
                    &format!(
                        "the sample at time {t} does not match the mesh's {} points",
                        sub.mesh.points.len()
                    ),
                )
            })?;
        let p = r
            .vertex_data(3, data, false)
            .map_err(|e| err("points", &e))?;
        ext_samples.push((t, extent_value(&p)));
        pts_samples.push((t, points_value(p)));
    }
    ops.push(op("points", "point3f[]", pts_default, pts_samples));
    ops.push(op("extent", "float3[]", ext_default, ext_samples));
    let counts: Vec<i32> = refined.mesh.face_counts.iter().map(|&c| c as i32).collect();
    let indices: Vec<i32> = refined
        .mesh
        .face_indices
        .iter()
        .map(|&i| i as i32)
        .collect();
    ops.push(op(
        "faceVertexCounts",
        "int[]",
        Some(Value::IntVec(counts)),
        vec![],
    ));
    ops.push(op(
        "faceVertexIndices",
        "int[]",
        Some(Value::IntVec(indices)),
        vec![],
    ));
    // Creases: one two-vertex crease per refined sharp edge, each with its own sharpness;
    // authored (possibly empty) whenever either cage or refinement has any, so no stale array
    // from the input survives.
    if !(sub.tags.creases.is_empty() && refined.tags.creases.is_empty()) {
        let c = &refined.tags.creases;
        let idx = c
            .iter()
            .flat_map(|e| e.vertices.map(|v| v as i32))
            .collect();
        ops.push(op(
            "creaseIndices",
            "int[]",
            Some(Value::IntVec(idx)),
            vec![],
        ));
        ops.push(op(
            "creaseLengths",
            "int[]",
            Some(Value::IntVec(vec![2; c.len()])),
            vec![],
        ));
        let s = c.iter().map(|e| e.sharpness).collect();
        ops.push(op(
            "creaseSharpnesses",
            "float[]",
            Some(Value::FloatVec(s)),
            vec![],
        ));
    }
    if !(sub.tags.corners.is_empty() && refined.tags.corners.is_empty()) {
        let c = &refined.tags.corners;
        let idx = c.iter().map(|k| k.vertex as i32).collect();
        ops.push(op(
            "cornerIndices",
            "int[]",
            Some(Value::IntVec(idx)),
            vec![],
        ));
        let s = c.iter().map(|k| k.sharpness).collect();
        ops.push(op(
            "cornerSharpnesses",
            "float[]",
            Some(Value::FloatVec(s)),
            vec![],
        ));
    }
    let hole_value = match authored(reader, path, "holeIndices") {
        true => reader.value(path, "holeIndices", None)?,
        false => None,
    };
    if let Some(v) = hole_value {
        let holes: Vec<i32> =
            crate::value::typed(v, "int[]").map_err(|m| err("holeIndices", &m))?;
        ops.push(op(
            "holeIndices",
            "int[]",
            Some(Value::IntVec(refined_faces(r, &holes))),
            vec![],
        ));
        done.refined.push("holeIndices".into());
    }
    let prim = reader
        .stage()
        .prim(path)
        .map_err(|e| UsdError::prim(&file, path, e))?;
    let attrs = prim
        .attributes()
        .map_err(|e| UsdError::prim(&file, path, e))?;
    let names: HashSet<String> = attrs.iter().map(|a| a.name().to_string()).collect();
    for attr in &attrs {
        let name = attr.name().to_string();
        let builtin = matches!(name.as_str(), "normals" | "velocities" | "accelerations");
        let primvar = name.starts_with("primvars:") && !name.ends_with(":indices");
        if TOPOLOGY.contains(&name.as_str()) || !(builtin || primvar) {
            continue;
        }
        // Schema attributes are listed with their fallbacks; only opinions need refining.
        if name == JOINT_INDICES || name == JOINT_WEIGHTS || !authored(reader, path, &name) {
            continue;
        }
        let ty = attr
            .type_name()
            .map_err(|e| err(&name, &e))?
            .map(|t| t.to_string())
            .unwrap_or_default();
        let interp: Option<openusd::tf::Token> = attr
            .get_metadata("interpolation")
            .map_err(|e| err(&name, &e))?;
        let interp = interp
            .map(|t| t.as_str().to_string())
            .unwrap_or_else(|| if builtin { "vertex" } else { "constant" }.to_string());
        let element: i32 = attr
            .get_metadata("elementSize")
            .map_err(|e| err(&name, &e))?
            .unwrap_or(1);
        let index_name = format!("{name}:indices");
        let indexed =
            names.contains(&index_name) && reader.value(path, &index_name, None)?.is_some();
        let outcome = match interp.as_str() {
            "constant" => continue,
            "uniform" => uniform(reader, path, &name, element, indexed, r)?,
            "vertex" | "varying" => per_point(reader, path, &name, &ty, element, indexed, interp == "varying", r)?,
            "faceVarying" => Err("face-varying primvars are not refined yet (the OpenSubdiv binding has no face-varying channels)".to_string()),
            other => Err(format!("unknown interpolation \"{other}\"")),
        };
        match outcome {
            Ok(mut new_ops) => {
                ops.append(&mut new_ops);
                done.refined.push(name);
            }
            Err(why) => {
                ops.push(Opinion::block(path, &name, &ty));
                if indexed {
                    ops.push(Opinion::block(path, &index_name, "int[]"));
                }
                done.blocked.push((name, why));
            }
        }
    }
    skinning(reader, path, r, &mut ops, &mut done)?;
    if reader.value(path, "skel:blendShapes", None)?.is_some() {
        ops.push(Opinion::block(path, "skel:blendShapes", "token[]"));
        done.blocked.push((
            "skel:blendShapes".into(),
            "blend shape offsets index the cage's points".into(),
        ));
    }
    subsets(reader, &prim, r, &mut ops, &mut done)?;
    Ok((done, ops))
}

/// Whether some layer has an opinion on `prim.name`'s value (a default or time samples).
fn authored(reader: &StageReader, prim: &str, name: &str) -> bool {
    reader
        .stage()
        .attribute(format!("{prim}.{name}").as_str())
        .is_ok_and(|a| a.has_authored_value().unwrap_or(false))
        || reader.sample_times(prim, name).is_ok_and(|t| !t.is_empty())
}

/// The refined faces lying in any of `faces` (cage face indices), ascending.
fn refined_faces(r: &Refinement, faces: &[i32]) -> Vec<i32> {
    let set: HashSet<i32> = faces.iter().copied().collect();
    (0..r.cage_faces.len() as i32)
        .filter(|&f| set.contains(&(r.cage_faces[f as usize] as i32)))
        .collect()
}

/// A uniform primvar: refined faces index their cage face's value.
fn uniform(
    reader: &StageReader,
    path: &str,
    name: &str,
    element: i32,
    indexed: bool,
    r: &Refinement,
) -> Result<Result<Vec<Opinion>, String>, UsdError> {
    if element != 1 {
        return Ok(Err(format!(
            "uniform with elementSize {element} is not refined"
        )));
    }
    let cage: Vec<i32> = if indexed {
        let index_name = format!("{name}:indices");
        let v = reader.value(path, &index_name, None)?;
        match v.map(|v| crate::value::typed::<Vec<i32>>(v, "int[]")) {
            Some(Ok(i)) => i,
            _ => return Ok(Err(format!("{index_name} is not an int[]"))),
        }
    } else {
        // One value per cage face, or the refined indices would point past the values.
        let faces = r.cage_faces.iter().max().map_or(0, |&f| f as usize + 1);
        let count = reader
            .value(path, name, None)?
            .map(|v| match crate::value::to_json(&v) {
                serde_json::Value::Array(a) => Some(a.len()),
                _ => None,
            });
        match count {
            Some(Some(n)) if n == faces => {}
            Some(Some(n)) => {
                return Ok(Err(format!(
                    "uniform with {n} values for {faces} faces is not refined"
                )))
            }
            _ => return Ok(Err("uniform with no array value is not refined".into())),
        }
        (0..faces as i32).collect()
    };
    match r.face_data(1, &cage) {
        Ok(indices) => Ok(Ok(vec![Opinion {
            prim: path.to_string(),
            name: format!("{name}:indices"),
            type_name: "int[]".into(),
            default: Some(Value::IntVec(indices)),
            samples: vec![],
        }])),
        Err(e) => Ok(Err(e.to_string())),
    }
}

/// A vertex or varying value, at its default and every time sample.
#[allow(clippy::too_many_arguments)]
fn per_point(
    reader: &StageReader,
    path: &str,
    name: &str,
    ty: &str,
    element: i32,
    indexed: bool,
    varying: bool,
    r: &Refinement,
) -> Result<Result<Vec<Opinion>, String>, UsdError> {
    let index_name = format!("{name}:indices");
    let indices: Option<Vec<i32>> = match indexed {
        false => None,
        true => match reader.value(path, &index_name, None)? {
            Some(v) => match crate::value::typed::<Vec<i32>>(v, "int[]") {
                Ok(i) => Some(i),
                Err(m) => return Ok(Err(format!("{index_name} {m}"))),
            },
            None => None,
        },
    };
    let element = usize::try_from(element).unwrap_or(0).max(1);
    let normal = ty.starts_with("normal3");
    let refine_one = |v: Value| -> Result<Value, String> {
        let Some((kind, data)) = to_floats(&v) else {
            return Err(format!("{ty} values cannot be interpolated"));
        };
        let width = kind.components();
        let data = match &indices {
            Some(i) => flatten(&data, width, i)
                .ok_or_else(|| format!("{index_name} has an index out of range"))?,
            None => data,
        };
        let mut out = r
            .vertex_data(width * element, data, varying)
            .map_err(|e| format!("does not have one value per point: {e}"))?;
        if normal && width == 3 {
            normalize3(&mut out);
        }
        Ok(from_floats(kind, out))
    };
    let default = match reader.value(path, name, None)? {
        Some(v) => match refine_one(v) {
            Ok(v) => Some(v),
            Err(why) => return Ok(Err(why)),
        },
        None => None,
    };
    let mut samples = Vec::new();
    for t in reader.sample_times(path, name)? {
        if let Some(v) = reader.value(path, name, Some(t))? {
            match refine_one(v) {
                Ok(v) => samples.push((t, v)),
                Err(why) => return Ok(Err(format!("at time {t}: {why}"))),
            }
        }
    }
    let mut ops = vec![Opinion {
        prim: path.to_string(),
        name: name.to_string(),
        type_name: ty.to_string(),
        default,
        samples,
    }];
    if indexed {
        ops.push(Opinion::block(path, &index_name, "int[]"));
    }
    Ok(Ok(ops))
}

/// UsdSkel's per-point joint influences, refined; constant (rigid) ones stay as they are.
fn skinning(
    reader: &StageReader,
    path: &str,
    r: &Refinement,
    ops: &mut Vec<Opinion>,
    done: &mut RefinedMesh,
) -> Result<(), UsdError> {
    let file = reader.file();
    let (Some(iv), Some(wv)) = (
        reader.value(path, JOINT_INDICES, None)?,
        reader.value(path, JOINT_WEIGHTS, None)?,
    ) else {
        return Ok(());
    };
    let attr = reader
        .stage()
        .attribute(format!("{path}.{JOINT_INDICES}").as_str())
        .map_err(|e| UsdError::property(file, path, JOINT_INDICES, e))?;
    let meta = |e: openusd::Error| UsdError::property(file, path, JOINT_INDICES, e);
    let interp: Option<openusd::tf::Token> = attr.get_metadata("interpolation").map_err(meta)?;
    // No interpolation is USD's fallback, constant: rigid influences, which follow no point.
    if interp.as_ref().is_none_or(|t| t.as_str() == "constant") {
        return Ok(());
    }
    let element: i32 = attr.get_metadata("elementSize").map_err(meta)?.unwrap_or(1);
    let indices: Vec<i32> = crate::value::typed(iv, "int[]")
        .map_err(|m| UsdError::property(file, path, JOINT_INDICES, m))?;
    let weights: Vec<f32> = crate::value::typed(wv, "float[]")
        .map_err(|m| UsdError::property(file, path, JOINT_WEIGHTS, m))?;
    let inf = r
        .influences(&indices, &weights, usize::try_from(element).unwrap_or(0))
        .map_err(|e| UsdError::property(file, path, JOINT_WEIGHTS, e))?;
    let op = |name: &str, ty: &str, v: Value| Opinion {
        prim: path.to_string(),
        name: name.to_string(),
        type_name: ty.to_string(),
        default: Some(v),
        samples: vec![],
    };
    ops.push(op(JOINT_INDICES, "int[]", Value::IntVec(inf.indices)));
    ops.push(op(JOINT_WEIGHTS, "float[]", Value::FloatVec(inf.weights)));
    done.refined.push(JOINT_INDICES.into());
    done.refined.push(JOINT_WEIGHTS.into());
    done.max_dropped_weight = Some(inf.max_dropped_weight);
    Ok(())
}

/// Face subsets follow their faces; point and edge subsets cannot and are blocked.
fn subsets(
    reader: &StageReader,
    prim: &usd::Prim,
    r: &Refinement,
    ops: &mut Vec<Opinion>,
    done: &mut RefinedMesh,
) -> Result<(), UsdError> {
    let file = reader.file();
    let children = prim
        .children()
        .map_err(|e| UsdError::prim(file, &done.path, e))?;
    for child in children {
        let is_subset = child
            .type_name()
            .ok()
            .flatten()
            .is_some_and(|t| t.as_str() == "GeomSubset");
        if !is_subset {
            continue;
        }
        let path = child.path().to_string();
        let element: Option<openusd::tf::Token> = reader
            .value(&path, "elementType", None)?
            .and_then(|v| v.try_into().ok());
        let name = format!("{}.indices", child.path().name().unwrap_or_default());
        let Some(v) = reader.value(&path, "indices", None)? else {
            continue;
        };
        if element.as_ref().is_some_and(|t| t.as_str() != "face") {
            ops.push(Opinion::block(&path, "indices", "int[]"));
            done.blocked
                .push((name, "only face subsets are refined".into()));
            continue;
        }
        let faces: Vec<i32> = crate::value::typed(v, "int[]")
            .map_err(|m| UsdError::property(file, &path, "indices", m))?;
        ops.push(Opinion {
            prim: path.clone(),
            name: "indices".into(),
            type_name: "int[]".into(),
            default: Some(Value::IntVec(refined_faces(r, &faces))),
            samples: vec![],
        });
        done.refined.push(name);
    }
    Ok(())
}

/// The layer: the input sublayered, its stage metadata copied (a sublayer's do not reach the
/// stage), and every opinion as an `over`.
fn build_layer(
    reader: &mut StageReader,
    out: &Path,
    sublayer: &str,
    level: u32,
    opinions: Vec<Opinion>,
) -> Result<sdf::Layer, UsdError> {
    let time = reader.time_range();
    let timed = reader.has_authored_time_range();
    let up = reader.root_metadata_token("upAxis");
    let mpu = reader.root_metadata_double("metersPerUnit");
    let default_prim = reader.default_prim();
    let mut layer = sdf::Layer::new_anonymous(out.display());
    let mut prims = BTreeSet::new();
    layer
        .edit(|l| {
            {
                let mut root = l.pseudo_root_mut()?;
                root.insert_sublayer(0, sublayer.to_string(), LayerOffset::IDENTITY);
                if timed {
                    root.set_start_time_code(time.start);
                    root.set_end_time_code(time.end);
                }
                root.set_time_codes_per_second(time.time_codes_per_second);
                root.set_frames_per_second(time.frames_per_second);
                if let Some(up) = &up {
                    root.set("upAxis", Value::token(up.as_str()));
                }
                if let Some(m) = mpu {
                    root.set("metersPerUnit", Value::Double(m));
                }
                root.set_documentation(format!(
                    "Refined to level {level} by curvenet {} from {sublayer}",
                    env!("CARGO_PKG_VERSION")
                ));
            }
            if let Some(dp) = &default_prim {
                l.set_default_prim(dp.as_str())?;
            }
            for o in opinions {
                if o.default.is_none() && o.samples.is_empty() {
                    continue;
                }
                if prims.insert(o.prim.clone()) {
                    PrimSpecMut::over(l.data_mut(), o.prim.as_str())?;
                }
                let mut spec = AttributeSpecMut::new(
                    l.data_mut(),
                    format!("{}.{}", o.prim, o.name).as_str(),
                    o.type_name.as_str(),
                    Variability::Varying,
                    false,
                )?;
                if let Some(v) = o.default {
                    spec.set_default(v)?;
                }
                if !o.samples.is_empty() {
                    spec.set(
                        FieldKey::TimeSamples.as_str(),
                        Value::TimeSamples(sdf::normalize_time_samples(o.samples)),
                    );
                }
            }
            Ok(())
        })
        .map_err(|e| UsdError::file(out, format!("cannot build the refined layer: {e}")))?;
    Ok(layer)
}
