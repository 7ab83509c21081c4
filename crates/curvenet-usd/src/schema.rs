//! The curvenet schema as openusd sees it.
//!
//! Pixar's USD loads our codeless plugin from `usd_plugin/curvenet/resources` (plugInfo.json +
//! generatedSchema.usda). openusd does not read plugInfo.json; it takes a schema family as the
//! same generated schema layer plus a small manifest naming each type's kind and bases. Both are
//! compiled in, so the binary needs no plugin path at run time, and a test checks the manifest
//! against plugInfo.json so the two descriptions cannot drift apart.

use openusd::sdf::{self, AbstractData, Value};
use openusd::usd::{FamilySource, SchemaRegistry};
use std::sync::{Arc, OnceLock};

const GENERATED_SCHEMA: &str =
    include_str!("../../../usd_plugin/curvenet/resources/generatedSchema.usda");

/// plugInfo.json's type table in openusd's manifest form: one prim per schema identifier.
const MANIFEST: &str = r#"#usda 1.0
def "Curvenet"
{
    uniform token schemaKind = "concreteTyped"
    uniform token[] bases = ["Points"]
}
def "CurvenetAdjustment"
{
    uniform token schemaKind = "concreteTyped"
    uniform token[] bases = ["Xformable"]
}
"#;

pub const CURVENET: &str = "Curvenet";
pub const ADJUSTMENT: &str = "CurvenetAdjustment";

/// The registry every stage is opened with: UsdGeom and UsdSkel (for transforms and their
/// fallbacks) plus the curvenet family.
pub fn registry() -> Result<Arc<SchemaRegistry>, String> {
    static REGISTRY: OnceLock<Result<Arc<SchemaRegistry>, String>> = OnceLock::new();
    REGISTRY
        .get_or_init(|| {
            let layer = |tag: &str, text: &str| {
                sdf::Layer::from_bytes(tag, text.as_bytes().to_vec())
                    .map_err(|e| format!("curvenet schema {tag}: {e}"))
            };
            let schematics = layer("curvenet/generatedSchema.usda", GENERATED_SCHEMA)?;
            let manifest = layer("curvenet/manifest.usda", MANIFEST)?;
            let mut builder = SchemaRegistry::builder();
            for family in openusd_schemas::ALL {
                builder = builder.register(family);
            }
            builder
                .family(FamilySource {
                    name: "curvenet",
                    manifest: &manifest,
                    schematics: &schematics,
                })
                .build()
                .map_err(|e| format!("cannot register the curvenet schema: {e}"))
        })
        .clone()
}

fn schema_data() -> Option<&'static sdf::Data> {
    static DATA: OnceLock<Option<sdf::Data>> = OnceLock::new();
    DATA.get_or_init(|| openusd::usda::parse(GENERATED_SCHEMA).ok())
        .as_ref()
}

pub(crate) fn field(type_name: &str, property: &str, field: &str) -> Option<Value> {
    let path = sdf::Path::new(&format!("/{type_name}.{property}")).ok()?;
    schema_data()?
        .try_field(&path, field)
        .ok()
        .flatten()
        .map(|v| v.into_owned())
}

/// The fallback of `property` on the typed schema `type_name`, if it declares one.
pub fn fallback(type_name: &str, property: &str) -> Option<Value> {
    field(type_name, property, "default")
}

/// The tokens a token-valued property allows (empty: any).
pub fn allowed_tokens(type_name: &str, property: &str) -> Vec<String> {
    match field(type_name, property, "allowedTokens") {
        Some(Value::TokenVec(v)) => v.iter().map(|t| t.as_str().to_string()).collect(),
        Some(Value::StringVec(v)) => v,
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvenet_model::Param;

    const PLUG_INFO: &str = include_str!("../../../usd_plugin/curvenet/resources/plugInfo.json");

    #[test]
    fn generated_schema_parses_and_has_the_fallbacks() {
        assert!(schema_data().is_some(), "generatedSchema.usda must parse");
        assert_eq!(
            fallback(CURVENET, "curvenet:samplesPerSpline"),
            Some(Value::Int(5))
        );
        assert_eq!(
            fallback(CURVENET, "curvenet:envelope"),
            Some(Value::Float(1.0))
        );
        assert!(
            matches!(fallback(CURVENET, "curvenet:basis"), Some(Value::Token(t)) if t.as_str() == "bezier")
        );
        assert_eq!(fallback(CURVENET, "curvenet:splineIndices"), None);
        assert_eq!(
            allowed_tokens(CURVENET, "curvenet:deformer"),
            vec!["profile", "wire"]
        );
        assert!(matches!(
            fallback(ADJUSTMENT, "curvenet:adjust:knot"),
            Some(Value::Int(-1))
        ));
    }

    /// `p`'s value on `c`, as the schema would hold it.
    fn model_value(c: &curvenet_model::Curvenet, p: Param) -> Value {
        use crate::tokens::UsdToken;
        match p {
            Param::Points | Param::SplineIndices => Value::IntVec(Vec::new()),
            Param::Basis => Value::token(c.basis.token()),
            Param::Deformer => Value::token(c.deformer.token()),
            Param::RestPose => Value::token(c.rest_pose.token()),
            Param::SamplesPerSpline => Value::Int(c.samples_per_spline),
            Param::Order => Value::Int(c.order),
            Param::Envelope => Value::Float(c.envelope),
            Param::SurfaceTolerance => Value::Float(c.surface_tolerance),
            Param::ProfileDropoffDistance => Value::Float(c.profile.dropoff_distance),
            Param::WireDropoffDistance => Value::Float(c.wire.dropoff_distance),
            Param::WireSplineDropoffDistances => {
                Value::FloatVec(c.wire.spline_dropoff_distances.clone())
            }
            Param::WireScale => Value::Float(c.wire.scale),
            Param::WireSplineScales => Value::FloatVec(c.wire.spline_scales.clone()),
            Param::WireRotation => Value::Float(c.wire.rotation),
            Param::WireTension => Value::Float(c.wire.tension),
            Param::WireCrossingEffect => Value::Float(c.wire.crossing_effect),
            Param::WireLocalInfluence => Value::Float(c.wire.local_influence),
        }
    }

    /// Every parameter names a property the schema declares, and where the schema has a
    /// fallback, `Curvenet::new` holds it; arrays have none and start empty.
    #[test]
    fn a_new_curvenet_holds_the_schema_fallbacks() {
        let c = curvenet_model::Curvenet::new(curvenet_model::Basis::Bezier);
        for p in Param::ALL {
            let name = crate::tokens::param_property(p);
            assert!(
                field(CURVENET, name, "typeName").is_some(),
                "{p:?}: {name} is not declared on Curvenet"
            );
            match (fallback(CURVENET, name), model_value(&c, p)) {
                (Some(f), v) => assert_eq!(f, v, "{p:?}: {name}"),
                (None, Value::IntVec(v)) => assert!(v.is_empty(), "{p:?}"),
                (None, Value::FloatVec(v)) => assert!(v.is_empty(), "{p:?}"),
                (None, v) => panic!("{p:?}: {name} has no fallback, the model has {v:?}"),
            }
        }
    }

    #[test]
    fn registry_builds() {
        registry().unwrap();
    }

    #[test]
    fn manifest_agrees_with_plug_info() {
        // plugInfo.json may start with '#' comment lines, which Pixar's reader allows.
        let json: String = PLUG_INFO
            .lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        let info: serde_json::Value = serde_json::from_str(&json).unwrap();
        let types = info["Plugins"][0]["Info"]["Types"].as_object().unwrap();
        let manifest = openusd::usda::parse(MANIFEST).unwrap();
        assert_eq!(types.len(), 2);
        for t in types.values() {
            let id = t["schemaIdentifier"].as_str().unwrap();
            let kind = manifest
                .try_field(
                    &sdf::Path::new(&format!("/{id}.schemaKind")).unwrap(),
                    "default",
                )
                .unwrap()
                .unwrap()
                .into_owned();
            assert_eq!(
                kind,
                Value::token(t["schemaKind"].as_str().unwrap()),
                "{id}"
            );
            let bases = manifest
                .try_field(&sdf::Path::new(&format!("/{id}.bases")).unwrap(), "default")
                .unwrap()
                .unwrap()
                .into_owned();
            let Value::TokenVec(bases) = bases else {
                panic!("bases of {id}")
            };
            let tf_bases: Vec<&str> = t["bases"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| b.as_str().unwrap())
                .collect();
            assert_eq!(bases.len(), tf_bases.len(), "{id}");
            for (b, tf) in bases.iter().zip(tf_bases) {
                assert!(
                    tf.ends_with(b.as_str()),
                    "{id}: manifest base {b} vs plugInfo base {tf}"
                );
            }
        }
    }
}
