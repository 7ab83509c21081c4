//! Writing the refined layer: the input sublayered, its stage metadata copied (a sublayer's do
//! not reach the stage), and every refined opinion as an `over`.

use super::FloatArray;
use crate::error::UsdError;
use crate::layer::{LayerFile, LayerHeader};
use crate::read::StageReader;
use openusd::sdf::Value;
use std::collections::BTreeSet;
use std::path::Path;

/// A value of a refined property.
#[derive(Clone, Debug, PartialEq)]
pub enum OutValue {
    Floats(FloatArray),
    Ints(Vec<i32>),
    /// Blocks the input's value: what cannot follow the refinement.
    Block,
}

impl OutValue {
    fn into_value(self) -> Value {
        match self {
            OutValue::Floats(a) => a.into_value(),
            OutValue::Ints(v) => Value::IntVec(v),
            OutValue::Block => Value::ValueBlock,
        }
    }
}

/// One property opinion of the refined layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Opinion {
    pub prim: String,
    pub name: String,
    /// The declared type, e.g. `point3f[]`.
    pub type_name: String,
    pub default: Option<OutValue>,
    pub samples: Vec<(f64, OutValue)>,
}

/// Writes `opinions` as a layer over the stage `reader` read, which the layer names by
/// `sublayer`, to `out`, atomically. Opinions with neither a default nor samples are skipped.
pub fn write_refined_layer(
    reader: &StageReader,
    out: &Path,
    sublayer: &str,
    level: u32,
    opinions: Vec<Opinion>,
) -> Result<(), UsdError> {
    let header = LayerHeader::over(
        reader,
        sublayer,
        format!(
            "Refined to level {level} by curvenet {} from {sublayer}",
            env!("CARGO_PKG_VERSION")
        ),
    );
    let mut layer = LayerFile::create(out);
    let mut prims = BTreeSet::new();
    layer.edit("cannot build the refined layer", |s| {
        s.header(&header)?;
        for o in opinions {
            if o.default.is_none() && o.samples.is_empty() {
                continue;
            }
            if prims.insert(o.prim.clone()) {
                s.over(&o.prim)?;
            }
            let mut attr = s.attribute(&o.prim, &o.name, &o.type_name)?;
            if let Some(v) = o.default {
                attr.set_default(v.into_value())?;
            }
            if !o.samples.is_empty() {
                let samples = o
                    .samples
                    .into_iter()
                    .map(|(t, v)| (t, v.into_value()))
                    .collect();
                attr.set_samples(samples);
            }
        }
        Ok(())
    })?;
    layer.save()
}
