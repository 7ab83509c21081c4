//! Keying animators' adjustments: `CurvenetAdjustment` prims in an animation layer, whose
//! translate, rotateXYZ and scale xformOps carry time samples.
//!
//! A key adds (or replaces) one sample per op at one time and leaves every other sample, spec
//! and metadata of the layer as it was. New ops are declared as USD's `UsdGeomXformable` API
//! declares them by default and the hand-authored examples do: `double3 xformOp:translate`,
//! `float3 xformOp:rotateXYZ` (Euler degrees, about X, then Y, then Z) and `float3 xformOp:scale`;
//! an op the stage already declares keeps its type.
//!
//! Keying an adjustment another layer defines authors an `over` here. USD takes an attribute's
//! samples whole from the strongest layer that has any, so the first key of an op in this layer
//! starts from the samples the stage composes ([`Existing`]): the key adds to them instead of
//! hiding them.

use crate::error::UsdError;
use crate::layer::{LayerFile, Specs};
use crate::read::StageReader;
use crate::schema;
use crate::tokens::{
    ADJUST_CURVENET, ADJUST_KNOT, XFORM_OP_ORDER, XFORM_OP_ROTATE_XYZ, XFORM_OP_SCALE,
    XFORM_OP_TRANSLATE,
};
use glam::DVec3;
use openusd::gf;
use openusd::sdf::{AuthoringError, Value};
use openusd::tf::Token;
use std::path::Path;

/// One of an adjustment's three controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdjustOp {
    Translate,
    /// Euler degrees, about X, then Y, then Z (`xformOp:rotateXYZ`).
    Rotate,
    Scale,
}

impl AdjustOp {
    /// In `xformOpOrder`'s usual order: translate, rotate, scale.
    pub const ALL: [AdjustOp; 3] = [AdjustOp::Translate, AdjustOp::Rotate, AdjustOp::Scale];

    /// The op's attribute, which is also its `xformOpOrder` entry.
    pub fn attribute(self) -> &'static str {
        match self {
            AdjustOp::Translate => XFORM_OP_TRANSLATE,
            AdjustOp::Rotate => XFORM_OP_ROTATE_XYZ,
            AdjustOp::Scale => XFORM_OP_SCALE,
        }
    }

    /// What a new declaration of the op is.
    fn default_type(self) -> &'static str {
        match self {
            AdjustOp::Translate => "double3",
            AdjustOp::Rotate | AdjustOp::Scale => "float3",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// A value for each of the three ops (`None`: not keyed, or not on the prim).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdjustValues {
    pub translate: Option<DVec3>,
    pub rotate: Option<DVec3>,
    pub scale: Option<DVec3>,
}

impl AdjustValues {
    pub fn get(&self, op: AdjustOp) -> Option<DVec3> {
        match op {
            AdjustOp::Translate => self.translate,
            AdjustOp::Rotate => self.rotate,
            AdjustOp::Scale => self.scale,
        }
    }

    fn set(&mut self, op: AdjustOp, v: DVec3) {
        match op {
            AdjustOp::Translate => self.translate = Some(v),
            AdjustOp::Rotate => self.rotate = Some(v),
            AdjustOp::Scale => self.scale = Some(v),
        }
    }
}

fn decode(value: &Value) -> Option<DVec3> {
    match value {
        Value::Vec3d(v) => Some(DVec3::new(v.x, v.y, v.z)),
        Value::Vec3f(v) => Some(DVec3::new(v.x.into(), v.y.into(), v.z.into())),
        Value::Vec3h(v) => Some(DVec3::new(v.x.to_f64(), v.y.to_f64(), v.z.to_f64())),
        _ => None,
    }
}

fn type_of(value: &Value) -> Option<&'static str> {
    match value {
        Value::Vec3d(_) => Some("double3"),
        Value::Vec3f(_) => Some("float3"),
        Value::Vec3h(_) => Some("half3"),
        _ => None,
    }
}

/// `v` as a value of USD type `ty` (`double3`, `float3` or `half3`).
fn encode(v: DVec3, ty: &str) -> Value {
    match ty {
        "double3" => Value::Vec3d(gf::Vec3d {
            x: v.x,
            y: v.y,
            z: v.z,
        }),
        "half3" => {
            let h = |x: f64| gf::f16::from_f64(x);
            Value::Vec3h(gf::vec3h(h(v.x), h(v.y), h(v.z)))
        }
        _ => Value::Vec3f(gf::Vec3f {
            x: v.x as f32,
            y: v.y as f32,
            z: v.z as f32,
        }),
    }
}

fn tokens(value: Option<Value>) -> Vec<String> {
    match value {
        Some(Value::TokenVec(t)) => t.iter().map(|t| t.as_str().to_string()).collect(),
        _ => Vec::new(),
    }
}

/// One op as the stage composes it: its type (`double3`, ...) and samples (stage time).
type ComposedOp = (&'static str, Vec<(f64, DVec3)>);

/// What the stage composes for an adjustment prim before this layer keys it: its
/// `xformOpOrder`, and each of its ops' type and samples (stage time).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Existing {
    order: Vec<String>,
    ops: [Option<ComposedOp>; 3],
}

impl Existing {
    /// Reads adjustment `prim` from the stage: the ops its `xformOpOrder` lists.
    pub fn read(reader: &mut StageReader, prim: &str) -> Result<Existing, UsdError> {
        let order = tokens(reader.value(prim, XFORM_OP_ORDER, None)?);
        let mut ops: [Option<ComposedOp>; 3] = Default::default();
        for op in AdjustOp::ALL {
            if !order.iter().any(|o| o == op.attribute()) {
                continue;
            }
            let name = op.attribute();
            let mut ty = None;
            let mut samples = Vec::new();
            for t in reader.sample_times(prim, name)? {
                if let Some(v) = reader.value_at(prim, name, t)? {
                    ty = ty.or(type_of(&v));
                    samples.extend(decode(&v).map(|d| (t, d)));
                }
            }
            if ty.is_none() {
                ty = reader.value(prim, name, None)?.as_ref().and_then(type_of);
            }
            ops[op.index()] = ty.map(|ty| (ty, samples));
        }
        Ok(Existing { order, ops })
    }
}

/// The composed values of adjustment `prim`'s ops at stage time `time` (the ops its
/// `xformOpOrder` lists).
pub fn values_at(
    reader: &mut StageReader,
    prim: &str,
    time: f64,
) -> Result<AdjustValues, UsdError> {
    let order = tokens(reader.value(prim, XFORM_OP_ORDER, None)?);
    let mut out = AdjustValues::default();
    for op in AdjustOp::ALL {
        if order.iter().any(|o| o == op.attribute()) {
            if let Some(v) = reader.value_at(prim, op.attribute(), time)? {
                if let Some(d) = decode(&v) {
                    out.set(op, d);
                }
            }
        }
    }
    Ok(out)
}

/// Inserts `op` into an `xformOpOrder` that lacks it, where the usual translate, rotate, scale
/// order puts it: translate first, rotate after translate, scale last.
fn insert_op(order: &mut Vec<String>, op: AdjustOp) {
    let name = op.attribute();
    if order.iter().any(|o| o == name) {
        return;
    }
    let at = match op {
        AdjustOp::Translate => 0,
        AdjustOp::Rotate => order
            .iter()
            .position(|o| o == XFORM_OP_TRANSLATE)
            .map_or(0, |i| i + 1),
        AdjustOp::Scale => order.len(),
    };
    order.insert(at, name.to_string());
}

/// Which knot a new adjustment prim adjusts.
#[derive(Clone, Copy, Debug)]
pub struct NewAdjustment<'a> {
    pub curvenet: &'a str,
    pub knot: u32,
}

/// Opens the animation layer at `path` for keying, or starts a new empty one there.
pub fn open_layer(path: &Path) -> Result<LayerFile, UsdError> {
    LayerFile::open_editable(path, "animation layers")
}

/// Keys `values` at layer time `time` on adjustment `prim` in `layer`: defined there (with its
/// curvenet and knot) when `new` says so, else an `over` of the prim the stage has (`existing`,
/// what it composes). One edit: on error the layer is unchanged.
pub fn key(
    layer: &mut LayerFile,
    prim: &str,
    new: Option<NewAdjustment<'_>>,
    existing: Option<&Existing>,
    time: f64,
    values: &AdjustValues,
) -> Result<(), UsdError> {
    layer
        .edit("cannot key the adjustment", |s| {
            match new {
                Some(n) => define(s, prim, n)?,
                None => s.over(prim)?,
            }
            key_ops(s, prim, existing, time, values)
        })
        .map_err(|e| UsdError {
            prim: Some(prim.to_string()),
            ..e
        })
}

fn define(s: &mut Specs<'_, '_>, prim: &str, n: NewAdjustment<'_>) -> Result<(), AuthoringError> {
    if s.has_prim(prim)? {
        s.over(prim)?;
    } else {
        s.define(prim, schema::ADJUSTMENT)?;
    }
    s.set_targets(prim, ADJUST_CURVENET, &[n.curvenet])?;
    let knot = i32::try_from(n.knot).unwrap_or(i32::MAX);
    s.uniform(prim, ADJUST_KNOT, "int")?
        .set_default(Value::Int(knot))?;
    Ok(())
}

fn key_ops(
    s: &mut Specs<'_, '_>,
    prim: &str,
    existing: Option<&Existing>,
    time: f64,
    values: &AdjustValues,
) -> Result<(), AuthoringError> {
    let own_order = s.default_value(prim, XFORM_OP_ORDER)?;
    let mut order = match own_order {
        Some(v) => tokens(Some(v)),
        None => existing.map(|e| e.order.clone()).unwrap_or_default(),
    };
    for op in AdjustOp::ALL {
        let Some(v) = values.get(op) else { continue };
        let name = op.attribute();
        let composed = existing.and_then(|e| e.ops[op.index()].as_ref());
        let ty = match s.attribute_type(prim, name)? {
            Some(t) => t,
            None => composed.map_or(op.default_type(), |(t, _)| t).to_string(),
        };
        let mut samples: Vec<(f64, DVec3)> = s
            .time_samples(prim, name)?
            .iter()
            .filter_map(|(t, v)| decode(v).map(|d| (*t, d)))
            .collect();
        if !s.has_attribute(prim, name)? {
            samples = composed.map(|(_, c)| c.clone()).unwrap_or_default();
        }
        samples.push((time, v));
        let encoded = samples
            .into_iter()
            .map(|(t, d)| (t, encode(d, &ty)))
            .collect();
        s.attribute(prim, name, &ty)?.set_samples(encoded);
        insert_op(&mut order, op);
    }
    let order: Vec<Token> = order.into_iter().map(Token::from).collect();
    s.uniform(prim, XFORM_OP_ORDER, "token[]")?
        .set_default(Value::TokenVec(order))?;
    Ok(())
}

#[cfg(test)]
mod tests;
