//! Reading what a refinement carries along, from the composed stage.

use super::FloatArray;
use crate::error::UsdError;
use crate::read::StageReader;
use crate::tokens::{
    ACCELERATIONS, ELEMENT_FACE, ELEMENT_SIZE, ELEMENT_TYPE, EXTENT, FACE_VERTEX_COUNTS,
    FACE_VERTEX_INDICES, GEOM_SUBSET, HOLE_INDICES, INDICES_SUFFIX, INTERPOLATION, JOINT_INDICES,
    JOINT_WEIGHTS, NORMALS, POINTS, PRIMVARS_PREFIX, SKEL_BLEND_SHAPES, SUBSET_INDICES, UNIFORM,
    VARYING, VELOCITIES, VERTEX,
};
use crate::tokens::{
    CONSTANT, CORNER_INDICES, CORNER_SHARPNESSES, CREASE_INDICES, CREASE_LENGTHS,
    CREASE_SHARPNESSES,
};
use openusd::usd;
use std::collections::HashSet;

/// An attribute's authored values: its default and each time sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Timed<T> {
    pub default: Option<T>,
    pub samples: Vec<(f64, T)>,
}

/// Everything of one mesh that a refinement rewrites, besides the cage the scene holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RefineInputs {
    pub path: String,
    /// Whether `points` has an authored default, or no time samples (the refined layer then
    /// authors a default from the cage it refines).
    pub points_default: bool,
    /// `points` at each authored time sample; `None` where the sample is not a float array.
    pub point_samples: Vec<(f64, Option<FloatArray>)>,
    /// `holeIndices`, where authored.
    pub holes: Option<Vec<i32>>,
    /// Authored primvars (and `normals`, `velocities`, `accelerations`) that are not constant,
    /// in the prim's attribute order; UsdSkel's influences are in `skinning` instead.
    pub primvars: Vec<PrimvarInput>,
    /// Per-point UsdSkel influences (rigid, constant ones follow no point and are left out).
    pub skinning: Option<SkinningInput>,
    pub has_blend_shapes: bool,
    /// `GeomSubset` children with authored indices.
    pub subsets: Vec<SubsetInput>,
}

/// One non-constant primvar. Values are read only where a refinement can use them: per point
/// (`vertex`, `varying`) the default and samples, `uniform` the value count.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimvarInput {
    pub name: String,
    pub type_name: String,
    /// As authored, or the fallback (`vertex` for the builtins, else `constant`).
    pub interpolation: String,
    pub element_size: i32,
    /// Whether `name:indices` has a value (an indexed primvar).
    pub indexed: bool,
    /// The `:indices` array of an indexed per-point or uniform primvar; `Err` says why it is not
    /// an `int[]`.
    pub indices: Option<Result<Vec<i32>, String>>,
    /// Per point: each value as floats, `None` where the type cannot be interpolated.
    pub values: Timed<Option<FloatArray>>,
    /// Uniform, not indexed: how many elements the default holds (`None`: no array value).
    pub default_len: Option<usize>,
}

impl PrimvarInput {
    pub fn index_name(&self) -> String {
        format!("{}{INDICES_SUFFIX}", self.name)
    }
}

/// UsdSkel's per-point joint influences, in its layout.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinningInput {
    pub element_size: i32,
    pub indices: Vec<i32>,
    pub weights: Vec<f32>,
}

/// One `GeomSubset` under the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct SubsetInput {
    pub path: String,
    /// `name.indices`, as reports name it.
    pub label: String,
    /// The face indices; `None` for a point or edge subset.
    pub faces: Option<Vec<i32>>,
}

/// Properties rewritten from the refinement itself, never read as primvars.
const TOPOLOGY: [&str; 10] = [
    POINTS,
    FACE_VERTEX_COUNTS,
    FACE_VERTEX_INDICES,
    EXTENT,
    CREASE_INDICES,
    CREASE_LENGTHS,
    CREASE_SHARPNESSES,
    CORNER_INDICES,
    CORNER_SHARPNESSES,
    HOLE_INDICES,
];

/// Reads what refining the mesh at `path` rewrites.
pub fn read_refine_inputs(reader: &StageReader, path: &str) -> Result<RefineInputs, UsdError> {
    let file = reader.file();
    let has_default = reader.value(path, POINTS, None)?.is_some();
    let times = reader.sample_times(path, POINTS)?;
    let mut point_samples = Vec::new();
    for &t in &times {
        if let Some(v) = reader.value(path, POINTS, Some(t))? {
            point_samples.push((t, FloatArray::from_value(&v)));
        }
    }
    let holes = match reader.is_authored(path, HOLE_INDICES) {
        true => reader
            .value(path, HOLE_INDICES, None)?
            .map(|v| crate::value::typed(v, "int[]"))
            .transpose()
            .map_err(|m| UsdError::property(file, path, HOLE_INDICES, m))?,
        false => None,
    };
    let prim = reader
        .stage()
        .prim(path)
        .map_err(|e| UsdError::prim(file, path, e))?;
    Ok(RefineInputs {
        path: path.to_string(),
        points_default: has_default || times.is_empty(),
        point_samples,
        holes,
        primvars: primvars(reader, path, &prim)?,
        skinning: skinning(reader, path)?,
        has_blend_shapes: reader.value(path, SKEL_BLEND_SHAPES, None)?.is_some(),
        subsets: subsets(reader, path, &prim)?,
    })
}

fn primvars(
    reader: &StageReader,
    path: &str,
    prim: &usd::Prim,
) -> Result<Vec<PrimvarInput>, UsdError> {
    let file = reader.file();
    let err = |name: &str, e: &dyn std::fmt::Display| UsdError::property(file, path, name, e);
    let attrs = prim
        .attributes()
        .map_err(|e| UsdError::prim(file, path, e))?;
    let names: HashSet<String> = attrs.iter().map(|a| a.name().to_string()).collect();
    let mut out = Vec::new();
    for attr in &attrs {
        let name = attr.name().to_string();
        let builtin = matches!(name.as_str(), NORMALS | VELOCITIES | ACCELERATIONS);
        let primvar = name.starts_with(PRIMVARS_PREFIX) && !name.ends_with(INDICES_SUFFIX);
        if TOPOLOGY.contains(&name.as_str()) || !(builtin || primvar) {
            continue;
        }
        // Schema attributes are listed with their fallbacks; only opinions need refining.
        if name == JOINT_INDICES || name == JOINT_WEIGHTS || !reader.is_authored(path, &name) {
            continue;
        }
        let type_name = attr
            .type_name()
            .map_err(|e| err(&name, &e))?
            .map(|t| t.to_string())
            .unwrap_or_default();
        let interp: Option<openusd::tf::Token> = attr
            .get_metadata(INTERPOLATION)
            .map_err(|e| err(&name, &e))?;
        let interpolation = interp
            .map(|t| t.as_str().to_string())
            .unwrap_or_else(|| if builtin { VERTEX } else { CONSTANT }.to_string());
        if interpolation == CONSTANT {
            continue;
        }
        let element_size: i32 = attr
            .get_metadata(ELEMENT_SIZE)
            .map_err(|e| err(&name, &e))?
            .unwrap_or(1);
        let index_name = format!("{name}{INDICES_SUFFIX}");
        let indexed =
            names.contains(&index_name) && reader.value(path, &index_name, None)?.is_some();
        let mut input = PrimvarInput {
            name,
            type_name,
            interpolation,
            element_size,
            indexed,
            indices: None,
            values: Timed {
                default: None,
                samples: Vec::new(),
            },
            default_len: None,
        };
        read_primvar_values(reader, path, &mut input)?;
        out.push(input);
    }
    Ok(out)
}

/// The values a refinement of `input`'s interpolation uses.
fn read_primvar_values(
    reader: &StageReader,
    path: &str,
    input: &mut PrimvarInput,
) -> Result<(), UsdError> {
    let interp = input.interpolation.as_str();
    if !matches!(interp, UNIFORM | VERTEX | VARYING) {
        return Ok(());
    }
    if input.indexed {
        input.indices = reader
            .value(path, &input.index_name(), None)?
            .map(|v| crate::value::typed::<Vec<i32>>(v, "int[]"));
    }
    if interp == UNIFORM {
        if !input.indexed {
            input.default_len = reader.value(path, &input.name, None)?.and_then(|v| {
                match crate::value::to_json(&v) {
                    serde_json::Value::Array(a) => Some(a.len()),
                    _ => None,
                }
            });
        }
        return Ok(());
    }
    input.values.default = reader
        .value(path, &input.name, None)?
        .map(|v| FloatArray::from_value(&v));
    for t in reader.sample_times(path, &input.name)? {
        if let Some(v) = reader.value(path, &input.name, Some(t))? {
            input.values.samples.push((t, FloatArray::from_value(&v)));
        }
    }
    Ok(())
}

/// UsdSkel's per-point joint influences; constant (rigid) ones follow no point and are `None`.
fn skinning(reader: &StageReader, path: &str) -> Result<Option<SkinningInput>, UsdError> {
    let file = reader.file();
    let (Some(iv), Some(wv)) = (
        reader.value(path, JOINT_INDICES, None)?,
        reader.value(path, JOINT_WEIGHTS, None)?,
    ) else {
        return Ok(None);
    };
    let attr = reader
        .stage()
        .attribute(format!("{path}.{JOINT_INDICES}").as_str())
        .map_err(|e| UsdError::property(file, path, JOINT_INDICES, e))?;
    let meta = |e: openusd::Error| UsdError::property(file, path, JOINT_INDICES, e);
    let interp: Option<openusd::tf::Token> = attr.get_metadata(INTERPOLATION).map_err(meta)?;
    // No interpolation is USD's fallback, constant: rigid influences.
    if interp.as_ref().is_none_or(|t| t.as_str() == CONSTANT) {
        return Ok(None);
    }
    let element_size: i32 = attr.get_metadata(ELEMENT_SIZE).map_err(meta)?.unwrap_or(1);
    Ok(Some(SkinningInput {
        element_size,
        indices: crate::value::typed(iv, "int[]")
            .map_err(|m| UsdError::property(file, path, JOINT_INDICES, m))?,
        weights: crate::value::typed(wv, "float[]")
            .map_err(|m| UsdError::property(file, path, JOINT_WEIGHTS, m))?,
    }))
}

fn subsets(
    reader: &StageReader,
    path: &str,
    prim: &usd::Prim,
) -> Result<Vec<SubsetInput>, UsdError> {
    let file = reader.file();
    let children = prim.children().map_err(|e| UsdError::prim(file, path, e))?;
    let mut out = Vec::new();
    for child in children {
        let is_subset = child
            .type_name()
            .ok()
            .flatten()
            .is_some_and(|t| t.as_str() == GEOM_SUBSET);
        if !is_subset {
            continue;
        }
        let subset = child.path().to_string();
        let element: Option<openusd::tf::Token> = reader
            .value(&subset, ELEMENT_TYPE, None)?
            .and_then(|v| v.try_into().ok());
        let label = format!(
            "{}.{SUBSET_INDICES}",
            child.path().name().unwrap_or_default()
        );
        let Some(v) = reader.value(&subset, SUBSET_INDICES, None)? else {
            continue;
        };
        let faces = match element.as_ref().is_some_and(|t| t.as_str() != ELEMENT_FACE) {
            true => None,
            false => Some(
                crate::value::typed(v, "int[]")
                    .map_err(|m| UsdError::property(file, &subset, SUBSET_INDICES, m))?,
            ),
        };
        out.push(SubsetInput {
            path: subset,
            label,
            faces,
        });
    }
    Ok(out)
}
