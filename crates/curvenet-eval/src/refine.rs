//! Uniform refinement: a denser cage of the same limit surface, written as a layer over the
//! stage. This module drives OpenSubdiv (`curvenet_subdiv::Refinement`) on plain data;
//! `curvenet_usd::refine` reads the inputs and writes the layer.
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

use curvenet_geom::Aabb;
use curvenet_model::Influences;
use curvenet_model::MeshPrim;
use curvenet_subdiv::{Refinement, Scheme, SubdivMesh};
use curvenet_usd::refine::{
    read_refine_inputs, write_refined_layer, FloatArray, Kind, Opinion, OutValue, PrimvarInput,
    RefineInputs,
};
use curvenet_usd::tokens::{self, UsdToken};
use curvenet_usd::{StageReader, UsdError};
use glam::Vec3;
use std::collections::HashSet;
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

/// Refines `meshes` of the stage at `input` (empty: every mesh whose scheme subdivides) `level`
/// times and writes the layer over it to `out`, atomically.
pub fn refine_stage(
    input: &Path,
    out: &Path,
    level: u32,
    meshes: &[String],
) -> Result<RefineReport, UsdError> {
    curvenet_usd::write::check_output(out)?;
    if is_same_file(input, out) {
        return Err(UsdError::file(
            out,
            "is the input stage; write the refined layer to another file (it sublayers the input)",
        ));
    }
    let sublayer = curvenet_usd::layer::sublayer_path(input, out)?;
    let mut reader = StageReader::open(input)?;
    let (scene, problems) = reader.read_scene_collecting()?;
    let chosen = choose(input, &scene.meshes, &problems, meshes)?;
    let mut report = RefineReport {
        level,
        sublayer: sublayer.clone(),
        ..RefineReport::default()
    };
    let mut opinions = Vec::new();
    for m in chosen {
        let sub = m.subdiv_mesh();
        let r = Refinement::new(&sub, level).map_err(|e| UsdError::prim(input, &m.path, e))?;
        let inputs = read_refine_inputs(&reader, &m.path)?;
        let (done, ops) = refine_mesh(reader.file(), &inputs, &sub, &r)?;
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
    write_refined_layer(&reader, out, &sublayer, level, opinions)?;
    Ok(report)
}

/// The meshes to refine: those named, or every one whose scheme subdivides.
fn choose<'s>(
    input: &Path,
    all: &'s [MeshPrim],
    problems: &[UsdError],
    named: &[String],
) -> Result<Vec<&'s MeshPrim>, UsdError> {
    let mut chosen = Vec::new();
    if named.is_empty() {
        chosen.extend(
            all.iter()
                .filter(|m| m.subdiv_mesh().scheme != Scheme::None),
        );
    }
    for path in named {
        match all.iter().find(|m| &m.path == path) {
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
    if chosen.is_empty() {
        return Err(UsdError::file(
            input,
            "has no mesh whose subdivisionScheme subdivides; name one with --mesh",
        ));
    }
    Ok(chosen)
}

/// Whether `a` and `b` name the same file (both existing), or the same path.
fn is_same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => std::path::absolute(a).ok() == std::path::absolute(b).ok(),
    }
}

/// One prim's refined opinions, in the order they are written.
struct Opinions {
    prim: String,
    list: Vec<Opinion>,
}

impl Opinions {
    fn new(prim: &str) -> Opinions {
        Opinions {
            prim: prim.to_string(),
            list: Vec::new(),
        }
    }

    fn push(
        &mut self,
        name: &str,
        ty: &str,
        default: Option<OutValue>,
        samples: Vec<(f64, OutValue)>,
    ) {
        self.list.push(Opinion {
            prim: self.prim.clone(),
            name: name.to_string(),
            type_name: ty.to_string(),
            default,
            samples,
        });
    }

    fn ints(&mut self, name: &str, v: Vec<i32>) {
        self.push(name, "int[]", Some(OutValue::Ints(v)), Vec::new());
    }

    fn floats(&mut self, name: &str, v: Vec<f32>) {
        let a = FloatArray {
            kind: Kind::Float(1),
            data: v,
        };
        self.push(name, "float[]", Some(OutValue::Floats(a)), Vec::new());
    }

    fn block(&mut self, name: &str, ty: &str) {
        self.push(name, ty, Some(OutValue::Block), Vec::new());
    }
}

fn flat(points: &[Vec3]) -> Vec<f32> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

fn points_value(data: Vec<f32>) -> OutValue {
    OutValue::Floats(FloatArray {
        kind: Kind::Float(3),
        data,
    })
}

fn extent_value(flat_points: &[f32]) -> OutValue {
    let pts: Vec<Vec3> = flat_points.chunks_exact(3).map(Vec3::from_slice).collect();
    points_value(flat(&Aabb::from_points(&pts).to_extent()))
}

/// The opinions that make `inputs.path` the refined cage `r` of `sub`.
fn refine_mesh(
    file: &Path,
    inputs: &RefineInputs,
    sub: &SubdivMesh,
    r: &Refinement,
) -> Result<(RefinedMesh, Vec<Opinion>), UsdError> {
    let path = inputs.path.as_str();
    let refined = &r.mesh;
    let mut done = RefinedMesh {
        path: path.to_string(),
        scheme: sub.scheme.token(),
        cage_points: sub.mesh.points.len(),
        cage_faces: sub.mesh.face_counts.len(),
        points: refined.mesh.points.len(),
        faces: refined.mesh.face_counts.len(),
        crease_edges: refined.tags.creases.len(),
        corners: refined.tags.corners.len(),
        ..RefinedMesh::default()
    };
    let mut ops = Opinions::new(path);
    points(file, inputs, sub, r, &mut ops)?;
    topology(sub, r, &mut ops);
    if let Some(holes) = &inputs.holes {
        ops.ints(tokens::HOLE_INDICES, refined_faces(r, holes));
        done.refined.push(tokens::HOLE_INDICES.into());
    }
    for p in &inputs.primvars {
        match primvar(path, p, r) {
            Ok(mut new_ops) => {
                ops.list.append(&mut new_ops);
                done.refined.push(p.name.clone());
            }
            Err(why) => {
                ops.block(&p.name, &p.type_name);
                if p.indexed {
                    ops.block(&p.index_name(), "int[]");
                }
                done.blocked.push((p.name.clone(), why));
            }
        }
    }
    if let Some(s) = &inputs.skinning {
        // The indices are only carried through, so any joint count that holds them will do.
        let joints = s.indices.iter().max().map_or(0, |&j| j.max(0) as usize + 1);
        let cage = Influences::new(
            &s.indices,
            &s.weights,
            s.element_size.into(),
            false,
            sub.mesh.points.len(),
            None,
            joints,
        )
        .map_err(|e| UsdError::property(file, path, tokens::JOINT_INDICES, e))?;
        let inf = r
            .influences(&cage)
            .map_err(|e| UsdError::property(file, path, tokens::JOINT_WEIGHTS, e))?;
        let (indices, weights) = inf.influences.arrays();
        ops.ints(
            tokens::JOINT_INDICES,
            indices.iter().map(|&j| j as i32).collect(),
        );
        ops.floats(tokens::JOINT_WEIGHTS, weights.to_vec());
        done.refined.push(tokens::JOINT_INDICES.into());
        done.refined.push(tokens::JOINT_WEIGHTS.into());
        done.max_dropped_weight = Some(inf.max_dropped_weight);
    }
    if inputs.has_blend_shapes {
        ops.block(tokens::SKEL_BLEND_SHAPES, "token[]");
        done.blocked.push((
            tokens::SKEL_BLEND_SHAPES.into(),
            "blend shape offsets index the cage's points".into(),
        ));
    }
    let mut list = ops.list;
    // Face subsets follow their faces; point and edge subsets cannot and are blocked.
    for subset in &inputs.subsets {
        let mut s = Opinions::new(&subset.path);
        match &subset.faces {
            Some(faces) => {
                s.ints(tokens::SUBSET_INDICES, refined_faces(r, faces));
                done.refined.push(subset.label.clone());
            }
            None => {
                s.block(tokens::SUBSET_INDICES, "int[]");
                done.blocked
                    .push((subset.label.clone(), "only face subsets are refined".into()));
            }
        }
        list.append(&mut s.list);
    }
    Ok((done, list))
}

/// Points and extent: the default (what `sub` was read from, when authored) and every sample.
fn points(
    file: &Path,
    inputs: &RefineInputs,
    sub: &SubdivMesh,
    r: &Refinement,
    ops: &mut Opinions,
) -> Result<(), UsdError> {
    let path = inputs.path.as_str();
    let err = |e: &dyn std::fmt::Display| UsdError::property(file, path, tokens::POINTS, e);
    let (mut pts_default, mut ext_default) = (None, None);
    if inputs.points_default {
        let p = flat(&r.mesh.mesh.points);
        ext_default = Some(extent_value(&p));
        pts_default = Some(points_value(p));
    }
    let cage_len = 3 * sub.mesh.points.len();
    let (mut pts_samples, mut ext_samples) = (Vec::new(), Vec::new());
    for (t, v) in &inputs.point_samples {
        let data = v
            .as_ref()
            .filter(|a| a.data.len() == cage_len)
            .ok_or_else(|| {
                err(&format!(
                    "the sample at time {t} does not match the mesh's {} points",
                    sub.mesh.points.len()
                ))
            })?;
        let p = r
            .vertex_data(3, data.data.clone(), false)
            .map_err(|e| err(&e))?;
        ext_samples.push((*t, extent_value(&p)));
        pts_samples.push((*t, points_value(p)));
    }
    ops.push(tokens::POINTS, "point3f[]", pts_default, pts_samples);
    ops.push(tokens::EXTENT, "float3[]", ext_default, ext_samples);
    Ok(())
}

/// Faces, and the refined creases and corners: one two-vertex crease per refined sharp edge,
/// each with its own sharpness. Creases (and corners) are authored, possibly empty, whenever
/// either cage or refinement has any, so no stale array from the input survives.
fn topology(sub: &SubdivMesh, r: &Refinement, ops: &mut Opinions) {
    let refined = &r.mesh;
    let to_i32 = |v: &[u32]| v.iter().map(|&i| i as i32).collect::<Vec<i32>>();
    ops.ints(
        tokens::FACE_VERTEX_COUNTS,
        to_i32(&refined.mesh.face_counts),
    );
    ops.ints(
        tokens::FACE_VERTEX_INDICES,
        to_i32(&refined.mesh.face_indices),
    );
    if !(sub.tags.creases.is_empty() && refined.tags.creases.is_empty()) {
        let c = &refined.tags.creases;
        let idx = c
            .iter()
            .flat_map(|e| e.vertices.map(|v| v as i32))
            .collect();
        ops.ints(tokens::CREASE_INDICES, idx);
        ops.ints(tokens::CREASE_LENGTHS, vec![2; c.len()]);
        ops.floats(
            tokens::CREASE_SHARPNESSES,
            c.iter().map(|e| e.sharpness).collect(),
        );
    }
    if !(sub.tags.corners.is_empty() && refined.tags.corners.is_empty()) {
        let c = &refined.tags.corners;
        ops.ints(
            tokens::CORNER_INDICES,
            c.iter().map(|k| k.vertex as i32).collect(),
        );
        ops.floats(
            tokens::CORNER_SHARPNESSES,
            c.iter().map(|k| k.sharpness).collect(),
        );
    }
}

/// The refined faces lying in any of `faces` (cage face indices), ascending.
fn refined_faces(r: &Refinement, faces: &[i32]) -> Vec<i32> {
    let set: HashSet<i32> = faces.iter().copied().collect();
    (0..r.cage_faces.len() as i32)
        .filter(|&f| set.contains(&(r.cage_faces[f as usize] as i32)))
        .collect()
}

/// A primvar's refined opinions, or why it cannot follow (it is then blocked).
fn primvar(prim: &str, p: &PrimvarInput, r: &Refinement) -> Result<Vec<Opinion>, String> {
    let mut ops = Opinions::new(prim);
    match p.interpolation.as_str() {
        tokens::UNIFORM => uniform(p, r, &mut ops)?,
        tokens::VERTEX | tokens::VARYING => per_point(p, r, &mut ops)?,
        tokens::FACE_VARYING => return Err("face-varying primvars are not refined yet (the OpenSubdiv binding has no face-varying channels)".to_string()),
        other => return Err(format!("unknown interpolation \"{other}\"")),
    }
    Ok(ops.list)
}

/// A uniform primvar: refined faces index their cage face's value.
fn uniform(p: &PrimvarInput, r: &Refinement, ops: &mut Opinions) -> Result<(), String> {
    let element = p.element_size;
    if element != 1 {
        return Err(format!("uniform with elementSize {element} is not refined"));
    }
    let cage: Vec<i32> = if p.indexed {
        match &p.indices {
            Some(Ok(i)) => i.clone(),
            _ => return Err(format!("{} is not an int[]", p.index_name())),
        }
    } else {
        // One value per cage face, or the refined indices would point past the values.
        let faces = r.cage_faces.iter().max().map_or(0, |&f| f as usize + 1);
        match p.default_len {
            Some(n) if n == faces => {}
            Some(n) => {
                return Err(format!(
                    "uniform with {n} values for {faces} faces is not refined"
                ))
            }
            None => return Err("uniform with no array value is not refined".into()),
        }
        (0..faces as i32).collect()
    };
    let indices = r.face_data(1, &cage).map_err(|e| e.to_string())?;
    ops.ints(&p.index_name(), indices);
    Ok(())
}

/// A vertex or varying value, at its default and every time sample.
fn per_point(p: &PrimvarInput, r: &Refinement, ops: &mut Opinions) -> Result<(), String> {
    let index_name = p.index_name();
    let indices = match &p.indices {
        Some(Err(m)) => return Err(format!("{index_name} {m}")),
        Some(Ok(i)) => Some(i.as_slice()),
        None => None,
    };
    let element = usize::try_from(p.element_size).unwrap_or(0).max(1);
    let normal = p.type_name.starts_with("normal3");
    let varying = p.interpolation == tokens::VARYING;
    let refine_one = |v: &Option<FloatArray>| -> Result<OutValue, String> {
        let Some(a) = v else {
            return Err(format!("{} values cannot be interpolated", p.type_name));
        };
        let width = a.kind.components();
        let data = match indices {
            Some(i) => flatten(&a.data, width, i)
                .ok_or_else(|| format!("{index_name} has an index out of range"))?,
            None => a.data.clone(),
        };
        let mut out = r
            .vertex_data(width * element, data, varying)
            .map_err(|e| format!("does not have one value per point: {e}"))?;
        if normal && width == 3 {
            normalize3(&mut out);
        }
        Ok(OutValue::Floats(FloatArray {
            kind: a.kind,
            data: out,
        }))
    };
    let default = p.values.default.as_ref().map(refine_one).transpose()?;
    let mut samples = Vec::new();
    for (t, v) in &p.values.samples {
        let v = refine_one(v).map_err(|why| format!("at time {t}: {why}"))?;
        samples.push((*t, v));
    }
    ops.push(&p.name, &p.type_name, default, samples);
    if p.indexed {
        ops.block(&index_name, "int[]");
    }
    Ok(())
}

/// Each element of `values` (`width` scalars each) picked by `indices`: an indexed primvar made
/// plain. `None` when an index is out of range.
fn flatten(values: &[f32], width: usize, indices: &[i32]) -> Option<Vec<f32>> {
    let count = values.len() / width.max(1);
    let mut out = Vec::with_capacity(indices.len() * width);
    for &i in indices {
        let i = usize::try_from(i).ok().filter(|&i| i < count)?;
        out.extend_from_slice(&values[i * width..(i + 1) * width]);
    }
    Some(out)
}

/// Scales each 3-vector of `data` to unit length (refined normals are blends of unit vectors).
fn normalize3(data: &mut [f32]) {
    for v in data.chunks_exact_mut(3) {
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if len > 0.0 {
            v.iter_mut().for_each(|c| *c /= len);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexed_values_flatten() {
        let v = [0.0, 0.1, 1.0, 1.1];
        assert_eq!(
            flatten(&v, 2, &[1, 0, 1]),
            Some(vec![1.0, 1.1, 0.0, 0.1, 1.0, 1.1])
        );
        assert_eq!(flatten(&v, 2, &[2]), None);
        assert_eq!(flatten(&v, 2, &[-1]), None);
    }

    #[test]
    fn normals_come_back_unit_length() {
        let mut n = vec![3.0, 0.0, 4.0, 0.0, 0.0, 0.0];
        normalize3(&mut n);
        assert_eq!(n, vec![0.6, 0.0, 0.8, 0.0, 0.0, 0.0]);
    }
}
