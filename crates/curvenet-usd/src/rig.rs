//! Editing rig layers: authoring curvenets into one named layer and nothing else.
//!
//! A rig edit opens the target layer on its own (not through the stage), changes only the specs of
//! the curvenet it is told about, and saves atomically: the layer is exported to a temporary file
//! beside the original and renamed over it. Every other spec, value and metadata in the layer is
//! carried through untouched (openusd keeps the data; text formatting may be normalised).

use crate::error::UsdError;
use crate::layer::{LayerFile, Specs};
use crate::tokens::{
    BASIS, DEFORMER, ELEMENT_SIZE, EXTENT, GEOM_BIND_TRANSFORM, INTERPOLATION, JOINT_INDICES,
    JOINT_WEIGHTS, POINTS, REST_POSE, SKEL_BINDING_API, SKEL_JOINTS, SKEL_SKELETON, SPLINE_INDICES,
    SURFACE, VERTEX, WIDTHS,
};
use crate::value::to_gf_vec3f;
use curvenet_model::{Param, ParamValue};
use glam::{DMat4, Vec3};
use openusd::sdf::{self, AuthoringError, Value};
use openusd::tf::Token;
use std::path::Path;

/// Joint influences to author on a curvenet's control points, in UsdSkel's layout.
#[derive(Clone, Debug, PartialEq)]
pub struct BindingSpec {
    /// The Skeleton prim the curvenet binds to.
    pub skeleton: String,
    /// `skel:joints`: the joint names `indices` refer to (a subset/order of the skeleton's).
    pub joints: Vec<String>,
    /// `elementSize` influences per control point.
    pub element_size: usize,
    pub indices: Vec<i32>,
    pub weights: Vec<f32>,
    /// `primvars:skel:geomBindTransform`: the curvenet's space to the skeleton's at bind time,
    /// so that UsdSkel's skinning reproduces the drawn points at the bind pose.
    pub geom_bind: DMat4,
}

/// What one edit authors on a Curvenet prim. `None` fields are left as they are.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurvenetSpec {
    pub points: Option<Vec<Vec3>>,
    pub spline_indices: Option<Vec<i32>>,
    /// Display sizes of the control points (the inherited `widths`), one per point.
    pub widths: Option<Vec<f32>>,
    pub basis: Option<String>,
    pub surface: Option<String>,
    pub deformer: Option<String>,
    /// `projection` | `preceding`.
    pub rest_pose: Option<String>,
    /// `Some(Some(b))` binds, `Some(None)` removes the binding.
    pub binding: Option<Option<BindingSpec>>,
    /// Settings to author (after `basis`, `deformer` and `restPose` above, which they override),
    /// each as the schema declares it.
    pub settings: Vec<(Param, ParamValue)>,
}

/// A layer opened for editing.
pub struct RigLayer {
    file: LayerFile,
}

/// What removing a binding takes off the curvenet.
const BINDING_PROPERTIES: [&str; 5] = [
    SKEL_SKELETON,
    SKEL_JOINTS,
    JOINT_INDICES,
    JOINT_WEIGHTS,
    GEOM_BIND_TRANSFORM,
];

impl RigLayer {
    /// Opens `path` for editing, or starts a new empty layer there if it does not exist.
    pub fn open_or_create(path: &Path) -> Result<RigLayer, UsdError> {
        Ok(RigLayer {
            file: LayerFile::open_editable(path, "rig layers")?,
        })
    }

    pub fn path(&self) -> &Path {
        self.file.path()
    }

    pub fn was_created(&self) -> bool {
        self.file.was_created()
    }

    /// The layer as usda text (for dry runs and reviews).
    pub fn to_text(&self) -> Result<String, UsdError> {
        self.file.to_text()
    }

    /// Puts the layer back as `text` (an earlier [`to_text`](Self::to_text)); the file is not
    /// touched.
    pub fn restore(&mut self, text: &str) -> Result<(), UsdError> {
        self.file.restore(text)
    }

    fn edit(
        &mut self,
        f: impl FnOnce(&mut Specs<'_, '_>) -> Result<(), AuthoringError>,
    ) -> Result<(), UsdError> {
        self.file.edit("cannot edit layer", f)
    }

    /// Adds `sublayer` (an asset path as authored, e.g. `./arms.usda`) as the strongest sublayer, unless present.
    pub fn add_sublayer(&mut self, sublayer: &str) -> Result<bool, UsdError> {
        if self.file.sublayers().iter().any(|s| s == sublayer) {
            return Ok(false);
        }
        self.edit(|s| s.insert_sublayer(sublayer))?;
        Ok(true)
    }

    /// Makes sure `prim` is a Curvenet in this layer (`def` when new, else the existing spec is
    /// kept) and authors every field `spec` sets.
    pub fn write_curvenet(
        &mut self,
        prim: &str,
        spec: &CurvenetSpec,
        define: bool,
    ) -> Result<(), UsdError> {
        self.edit(|s| {
            if define && !s.has_prim(prim)? {
                s.define(prim, crate::schema::CURVENET)?;
            } else {
                s.over(prim)?;
            }
            write_geometry(s, prim, spec)?;
            write_settings(s, prim, spec)?;
            match &spec.binding {
                None => Ok(()),
                Some(Some(b)) => write_binding(s, prim, b),
                Some(None) => remove_binding(s, prim),
            }
        })
        .map_err(|e| UsdError {
            prim: Some(prim.to_string()),
            ..e
        })
    }

    /// Removes the prim spec at `prim` (and everything under it) from this layer.
    pub fn remove_prim(&mut self, prim: &str) -> Result<bool, UsdError> {
        let path = sdf::Path::new(prim).map_err(|e| UsdError::prim(self.path(), prim, e))?;
        let mut removed = false;
        self.edit(|s| {
            removed = s.remove(&path)?;
            Ok(())
        })?;
        Ok(removed)
    }

    /// Writes the layer back atomically (temporary file beside it, then rename).
    pub fn save(&self) -> Result<(), UsdError> {
        self.file.save()
    }
}

/// The pool (with its extent and display widths) and the spline indices.
fn write_geometry(
    s: &mut Specs<'_, '_>,
    prim: &str,
    spec: &CurvenetSpec,
) -> Result<(), AuthoringError> {
    let vec3f = |v: &[Vec3]| Value::Vec3fVec(v.iter().copied().map(to_gf_vec3f).collect());
    if let Some(points) = &spec.points {
        s.attribute(prim, POINTS, "point3f[]")?
            .set_default(vec3f(points))?;
        let extent = curvenet_geom::Aabb::from_points(points).to_extent();
        s.attribute(prim, EXTENT, "float3[]")?
            .set_default(vec3f(&extent))?;
    }
    if let Some(widths) = &spec.widths {
        s.attribute(prim, WIDTHS, "float[]")?
            .set_default(Value::FloatVec(widths.clone()))?
            .set_metadata(INTERPOLATION, Value::token(VERTEX));
    }
    if let Some(indices) = &spec.spline_indices {
        s.attribute(prim, SPLINE_INDICES, "int[]")?
            .set_default(Value::IntVec(indices.clone()))?;
    }
    Ok(())
}

/// The uniform token settings, then the settings the spec lists, and the surface relationship.
fn write_settings(
    s: &mut Specs<'_, '_>,
    prim: &str,
    spec: &CurvenetSpec,
) -> Result<(), AuthoringError> {
    for (name, token) in [
        (BASIS, &spec.basis),
        (DEFORMER, &spec.deformer),
        (REST_POSE, &spec.rest_pose),
    ] {
        if let Some(token) = token {
            s.uniform(prim, name, "token")?
                .set_default(Value::token(token.as_str()))?;
        }
    }
    for (p, v) in &spec.settings {
        let (type_name, uniform) = crate::settings::declared_type(*p);
        let name = crate::tokens::param_property(*p);
        let mut attr = match uniform {
            true => s.uniform(prim, name, &type_name)?,
            false => s.attribute(prim, name, &type_name)?,
        };
        attr.set_default(crate::settings::to_usd(v))?;
    }
    if let Some(surface) = &spec.surface {
        s.set_targets(prim, SURFACE, &[surface.as_str()])?;
    }
    Ok(())
}

/// SkelBindingAPI applied and the binding authored. The geomBindTransform is always rewritten:
/// any other value than the curvenet's place relative to the skeleton moves the knots off the
/// drawn points at the bind pose (a curvenet outside its skeleton's transforms would mirror).
fn write_binding(s: &mut Specs<'_, '_>, prim: &str, b: &BindingSpec) -> Result<(), AuthoringError> {
    s.apply_api(prim, SKEL_BINDING_API)?;
    s.set_targets(prim, SKEL_SKELETON, &[b.skeleton.as_str()])?;
    let joints: Vec<Token> = b.joints.iter().map(|j| Token::from(j.clone())).collect();
    s.uniform(prim, SKEL_JOINTS, "token[]")?
        .set_default(Value::TokenVec(joints))?;
    for (name, ty, value) in [
        (JOINT_INDICES, "int[]", Value::IntVec(b.indices.clone())),
        (JOINT_WEIGHTS, "float[]", Value::FloatVec(b.weights.clone())),
    ] {
        s.attribute(prim, name, ty)?
            .set_default(value)?
            .set_metadata(INTERPOLATION, Value::token(VERTEX))
            .set_metadata(ELEMENT_SIZE, Value::Int(b.element_size as i32));
    }
    let rows = curvenet_geom::xform::to_usd_rows(&b.geom_bind);
    s.attribute(prim, GEOM_BIND_TRANSFORM, "matrix4d")?
        .set_default(Value::Matrix4d(openusd::gf::Matrix4d(rows)))?;
    Ok(())
}

fn remove_binding(s: &mut Specs<'_, '_>, prim: &str) -> Result<(), AuthoringError> {
    s.remove_api(prim, SKEL_BINDING_API)?;
    for name in BINDING_PROPERTIES {
        s.remove_property(prim, name)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
