//! Editing rig layers: authoring curvenets into one named layer and nothing else.
//!
//! A rig edit opens the target layer on its own (not through the stage), changes only the specs of
//! the curvenet it is told about, and saves atomically: the layer is exported to a temporary file
//! beside the original and renamed over it. Every other spec, value and metadata in the layer is
//! carried through untouched (openusd keeps the data; text formatting may be normalised).

use crate::error::UsdError;
use crate::value::to_gf_vec3f;
use glam::Vec3;
use openusd::sdf::{
    self, AttributeSpecMut, FieldKey, LayerOffset, PrimSpecMut, RelationshipSpecMut, Specifier,
    TokenListOp, Value, Variability,
};
use openusd::tf::Token;
use std::path::{Path, PathBuf};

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
}

/// A layer opened for editing.
pub struct RigLayer {
    path: PathBuf,
    layer: sdf::Layer,
    created: bool,
}

const POINTS: &str = "points";
const INDICES: &str = "curvenet:splineIndices";
const JI: &str = "primvars:skel:jointIndices";
const JW: &str = "primvars:skel:jointWeights";

impl RigLayer {
    /// Opens `path` for editing, or starts a new empty layer there if it does not exist.
    pub fn open_or_create(path: &Path) -> Result<RigLayer, UsdError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "usda" | "usdc" | "usd") {
            return Err(UsdError::file(
                path,
                "rig layers must be .usda, .usdc or .usd (a .usdz cannot be edited in place)",
            ));
        }
        if path.exists() {
            let abs = std::fs::canonicalize(path).map_err(|e| UsdError::file(path, e))?;
            let layer = sdf::Layer::open(abs.to_string_lossy())
                .map_err(|e| UsdError::file(path, format!("cannot open layer: {e}")))?;
            Ok(RigLayer {
                path: abs,
                layer,
                created: false,
            })
        } else {
            Ok(RigLayer {
                path: path.to_path_buf(),
                layer: sdf::Layer::new_anonymous(path.display()),
                created: true,
            })
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn was_created(&self) -> bool {
        self.created
    }

    /// The layer as usda text (for dry runs and reviews).
    pub fn to_text(&self) -> Result<String, UsdError> {
        self.layer
            .export_to_string()
            .map_err(|e| UsdError::file(&self.path, format!("cannot serialise: {e}")))
    }

    fn edit(
        &mut self,
        f: impl FnOnce(&mut sdf::LayerEdit<'_>) -> Result<(), sdf::AuthoringError>,
    ) -> Result<(), UsdError> {
        let path = self.path.clone();
        self.layer
            .edit(f)
            .map(|_| ())
            .map_err(|e| UsdError::file(&path, format!("cannot edit layer: {e}")))
    }

    /// Adds `sublayer` (an asset path as authored, e.g. `./arms.usda`) as the strongest sublayer, unless present.
    pub fn add_sublayer(&mut self, sublayer: &str) -> Result<bool, UsdError> {
        let present = self
            .layer
            .pseudo_root()
            .and_then(|r| r.get::<Vec<String>>(FieldKey::SubLayers.as_str()))
            .is_some_and(|subs| subs.iter().any(|s| s == sublayer));
        if present {
            return Ok(false);
        }
        let sublayer = sublayer.to_string();
        self.edit(|l| {
            l.pseudo_root_mut()?
                .insert_sublayer(0, sublayer, LayerOffset::IDENTITY);
            Ok(())
        })?;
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
        let file = self.path.clone();
        let spec = spec.clone();
        let prim_s = prim.to_string();
        self.edit(move |l| {
            let exists = l.prim_mut(prim_s.as_str())?.is_some();
            if define && !exists {
                PrimSpecMut::new(
                    l.data_mut(),
                    prim_s.as_str(),
                    Specifier::Def,
                    crate::schema::CURVENET,
                )?;
            } else {
                PrimSpecMut::over(l.data_mut(), prim_s.as_str())?;
            }
            let data = l.data_mut();
            if let Some(points) = &spec.points {
                set_attr(
                    data,
                    &prim_s,
                    POINTS,
                    "point3f[]",
                    Value::Vec3fVec(points.iter().copied().map(to_gf_vec3f).collect()),
                )?;
                let extent = curvenet_geom::Aabb::from_points(points).to_extent();
                set_attr(
                    data,
                    &prim_s,
                    "extent",
                    "float3[]",
                    Value::Vec3fVec(extent.iter().copied().map(to_gf_vec3f).collect()),
                )?;
            }
            if let Some(widths) = &spec.widths {
                set_attr(
                    data,
                    &prim_s,
                    "widths",
                    "float[]",
                    Value::FloatVec(widths.clone()),
                )?;
                set_field(
                    data,
                    &prim_s,
                    "widths",
                    "interpolation",
                    Value::token("vertex"),
                );
            }
            if let Some(indices) = &spec.spline_indices {
                set_attr(
                    data,
                    &prim_s,
                    INDICES,
                    "int[]",
                    Value::IntVec(indices.clone()),
                )?;
            }
            for (name, token) in [
                ("curvenet:basis", &spec.basis),
                ("curvenet:deformer", &spec.deformer),
                ("curvenet:restPose", &spec.rest_pose),
            ] {
                if let Some(token) = token {
                    set_uniform(data, &prim_s, name, "token", Value::token(token.as_str()))?;
                }
            }
            if let Some(surface) = &spec.surface {
                set_rel(data, &prim_s, "curvenet:surface", &[surface.as_str()])?;
            }
            match &spec.binding {
                None => {}
                Some(Some(b)) => write_binding(data, &prim_s, b)?,
                Some(None) => {
                    unbind_api(data, &prim_s);
                    for name in [
                        "skel:skeleton",
                        "skel:joints",
                        JI,
                        JW,
                        "primvars:skel:geomBindTransform",
                    ] {
                        l.remove_spec(&sdf::Path::new(&prop_path(&prim_s, name))?)?;
                    }
                }
            }
            Ok(())
        })
        .map_err(|e| UsdError {
            prim: Some(prim.to_string()),
            ..UsdError::file(&file, e.message)
        })
    }

    /// Removes the prim spec at `prim` (and everything under it) from this layer.
    pub fn remove_prim(&mut self, prim: &str) -> Result<bool, UsdError> {
        let file = self.path.clone();
        let path = sdf::Path::new(prim).map_err(|e| UsdError::prim(&file, prim, e))?;
        let mut removed = false;
        self.edit(|l| {
            removed = l.remove_spec(&path)?;
            Ok(())
        })?;
        Ok(removed)
    }

    /// Writes the layer back atomically (temporary file beside it, then rename).
    pub fn save(&self) -> Result<(), UsdError> {
        crate::write::save_layer_atomic(&self.layer, &self.path)
    }
}

fn prop_path(prim: &str, name: &str) -> String {
    format!("{prim}.{name}")
}

/// Sets an attribute's default, declaring the attribute if this layer has no spec for it yet
/// (an existing spec keeps its declaration: openusd refuses to re-declare).
fn set_default(
    data: &mut dyn sdf::AbstractData,
    prim: &str,
    name: &str,
    ty: &str,
    variability: Variability,
    value: Value,
) -> Result<(), sdf::AuthoringError> {
    let path = sdf::Path::new(&prop_path(prim, name))?;
    if data.spec_type(&path) != Some(sdf::SpecType::Attribute) {
        AttributeSpecMut::new(&mut *data, path.clone(), ty, variability, false)?;
    }
    data.set_field(&path, FieldKey::Default.as_str(), value);
    Ok(())
}

fn set_attr(
    data: &mut dyn sdf::AbstractData,
    prim: &str,
    name: &str,
    ty: &str,
    value: Value,
) -> Result<(), sdf::AuthoringError> {
    set_default(data, prim, name, ty, Variability::Varying, value)
}

fn set_uniform(
    data: &mut dyn sdf::AbstractData,
    prim: &str,
    name: &str,
    ty: &str,
    value: Value,
) -> Result<(), sdf::AuthoringError> {
    set_default(data, prim, name, ty, Variability::Uniform, value)
}

fn set_field(data: &mut dyn sdf::AbstractData, prim: &str, name: &str, field: &str, value: Value) {
    if let Ok(path) = sdf::Path::new(&prop_path(prim, name)) {
        data.set_field(&path, field, value);
    }
}

fn set_rel(
    data: &mut dyn sdf::AbstractData,
    prim: &str,
    name: &str,
    targets: &[&str],
) -> Result<(), sdf::AuthoringError> {
    let path = sdf::Path::new(&prop_path(prim, name))?;
    if data.spec_type(&path) != Some(sdf::SpecType::Relationship) {
        RelationshipSpecMut::new(&mut *data, path.clone(), Variability::Uniform, false)?;
    }
    let targets: Vec<sdf::Path> = targets
        .iter()
        .map(|t| sdf::Path::new(t))
        .collect::<Result<_, _>>()?;
    data.set_field(
        &path,
        FieldKey::TargetPaths.as_str(),
        Value::PathListOp(sdf::PathListOp::explicit(targets)),
    );
    Ok(())
}

fn api_schemas(data: &dyn sdf::AbstractData, prim: &str) -> TokenListOp {
    sdf::Path::new(prim)
        .ok()
        .and_then(|p| {
            data.try_field(&p, FieldKey::ApiSchemas.as_str())
                .ok()
                .flatten()
                .map(|v| v.into_owned())
        })
        .and_then(|v| match v {
            Value::TokenListOp(op) => Some(op),
            _ => None,
        })
        .unwrap_or_default()
}

fn set_api_schemas(data: &mut dyn sdf::AbstractData, prim: &str, op: TokenListOp) {
    if let Ok(p) = sdf::Path::new(prim) {
        data.set_field(&p, FieldKey::ApiSchemas.as_str(), Value::TokenListOp(op));
    }
}

fn write_binding(
    data: &mut dyn sdf::AbstractData,
    prim: &str,
    b: &BindingSpec,
) -> Result<(), sdf::AuthoringError> {
    let mut op = api_schemas(data, prim);
    let api = Token::new("SkelBindingAPI");
    op.deleted_items.retain(|t| *t != api);
    let listed = op.prepended_items.contains(&api)
        || op.explicit_items.contains(&api)
        || op.appended_items.contains(&api);
    if !listed {
        if op.explicit {
            op.explicit_items.push(api);
        } else {
            op.prepended_items.push(api);
        }
    }
    set_api_schemas(data, prim, op);
    set_rel(data, prim, "skel:skeleton", &[b.skeleton.as_str()])?;
    let joints: Vec<Token> = b.joints.iter().map(|j| Token::from(j.clone())).collect();
    set_uniform(
        data,
        prim,
        "skel:joints",
        "token[]",
        Value::TokenVec(joints),
    )?;
    for (name, ty, value) in [
        (JI, "int[]", Value::IntVec(b.indices.clone())),
        (JW, "float[]", Value::FloatVec(b.weights.clone())),
    ] {
        set_attr(data, prim, name, ty, value)?;
        set_field(data, prim, name, "interpolation", Value::token("vertex"));
        set_field(
            data,
            prim,
            name,
            "elementSize",
            Value::Int(b.element_size as i32),
        );
    }
    let identity = openusd::gf::Matrix4d::IDENTITY;
    let gbt = sdf::Path::new(&prop_path(prim, "primvars:skel:geomBindTransform"))?;
    if data.spec_type(&gbt) != Some(sdf::SpecType::Attribute) {
        set_attr(
            data,
            prim,
            "primvars:skel:geomBindTransform",
            "matrix4d",
            Value::Matrix4d(identity),
        )?;
    }
    Ok(())
}

fn unbind_api(data: &mut dyn sdf::AbstractData, prim: &str) {
    let mut op = api_schemas(data, prim);
    let api = Token::new("SkelBindingAPI");
    op.prepended_items.retain(|t| *t != api);
    op.appended_items.retain(|t| *t != api);
    op.explicit_items.retain(|t| *t != api);
    op.added_items.retain(|t| *t != api);
    if !op.explicit && !op.deleted_items.contains(&api) {
        // A weaker layer may apply it; delete it there too.
        op.deleted_items.push(api);
    }
    set_api_schemas(data, prim, op);
}
