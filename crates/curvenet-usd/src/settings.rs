//! A curvenet's settings as tools name and set them one by one (`curvenet set`, the editor's
//! settings panel): the property each [`Param`] is, what a typed value means, how the schema
//! declares it (type, variability, fallback, allowed tokens, documentation), and which of them
//! a stage authors. Writing them is [`crate::rig::CurvenetSpec::settings`].

use crate::schema::{self, CURVENET};
use crate::tokens::{self, UsdToken};
use crate::{StageReader, UsdError};
use curvenet_model::{Basis, Curvenet, Param, ParamValue};
use openusd::sdf::Value;
use serde_json::{json, Value as Json};

/// The setting a property name (`curvenet:envelope`) names; `None` for anything else,
/// including the control points and the spline indices.
pub fn param_named(property: &str) -> Option<Param> {
    Param::settings().find(|&p| tokens::param_property(p) == property)
}

fn token<T: UsdToken>(v: &Json) -> Result<T, String> {
    let allowed = || {
        let t: Vec<&str> = T::TOKENS.iter().map(|(_, t)| *t).collect();
        t.join(", ")
    };
    v.as_str()
        .and_then(T::from_token)
        .ok_or_else(|| format!("{v}: expected one of {}", allowed()))
}

fn number(v: &Json) -> Option<f32> {
    v.as_f64().map(|x| x as f32).filter(|x| x.is_finite())
}

/// `v` (a number, a token string or a list of numbers, as JSON) as setting `p` takes it. The
/// error says what was expected without naming the setting; ranges are left to
/// [`Curvenet::validate`].
pub fn parse(p: Param, v: &Json) -> Result<ParamValue, String> {
    let kind = Curvenet::new(Basis::Bezier)
        .setting(p)
        .ok_or_else(|| "is geometry, not a setting".to_string())?;
    Ok(match kind {
        ParamValue::Basis(_) => ParamValue::Basis(token(v)?),
        ParamValue::Deformer(_) => ParamValue::Deformer(token(v)?),
        ParamValue::RestPose(_) => ParamValue::RestPose(token(v)?),
        ParamValue::Int(_) => v
            .as_i64()
            .and_then(|n| i32::try_from(n).ok())
            .map(ParamValue::Int)
            .ok_or_else(|| format!("{v}: expected an integer"))?,
        // A reach may be lifted: JSON has no infinity, so it is spelled `inf`.
        ParamValue::Float(_) if p == Param::ProfileDropoffDistance && is_inf(v) => {
            ParamValue::Float(f32::INFINITY)
        }
        ParamValue::Float(_) => number(v).map(ParamValue::Float).ok_or_else(|| match p {
            Param::ProfileDropoffDistance => format!("{v}: expected a distance, or inf"),
            _ => format!("{v}: expected a finite number"),
        })?,
        ParamValue::Floats(_) => v
            .as_array()
            .and_then(|a| a.iter().map(number).collect::<Option<Vec<f32>>>())
            .map(ParamValue::Floats)
            .ok_or_else(|| format!("{v}: expected a list of finite numbers, e.g. [1, 0.5]"))?,
    })
}

fn is_inf(v: &Json) -> bool {
    v.as_str()
        .is_some_and(|s| matches!(s.to_ascii_lowercase().as_str(), "inf" | "infinity"))
}

/// What a user types after `NAME=` (`0.5`, `wire`, `[1, 0.5]`), read as [`parse`] reads JSON; a
/// bare word is a token.
pub fn parse_text(p: Param, text: &str) -> Result<ParamValue, String> {
    let v = serde_json::from_str(text.trim()).unwrap_or_else(|_| Json::from(text.trim()));
    parse(p, &v)
}

/// An `f32` as the shortest decimal that reads back as it (0.3, not 0.30000001192092896).
fn short(v: f32) -> Json {
    if v.is_infinite() {
        return json!(if v > 0.0 { "inf" } else { "-inf" });
    }
    v.to_string()
        .parse::<f64>()
        .map_or(Json::Null, |x| json!(x))
}

/// `v` as JSON, in the form [`parse`] reads.
pub fn to_json(v: &ParamValue) -> Json {
    match v {
        ParamValue::Basis(b) => json!(b.token()),
        ParamValue::Deformer(d) => json!(d.token()),
        ParamValue::RestPose(r) => json!(r.token()),
        ParamValue::Int(n) => json!(n),
        ParamValue::Float(x) => short(*x),
        ParamValue::Floats(xs) => Json::Array(xs.iter().map(|x| short(*x)).collect()),
    }
}

/// `v` as the property holds it.
pub(crate) fn to_usd(v: &ParamValue) -> Value {
    match v {
        ParamValue::Basis(b) => Value::token(b.token()),
        ParamValue::Deformer(d) => Value::token(d.token()),
        ParamValue::RestPose(r) => Value::token(r.token()),
        ParamValue::Int(n) => Value::Int(*n),
        ParamValue::Float(x) => Value::Float(*x),
        ParamValue::Floats(xs) => Value::FloatVec(xs.clone()),
    }
}

/// The schema's type name of setting `p` (`token`, `int`, `float`, `float[]`) and whether it is
/// uniform.
pub(crate) fn declared_type(p: Param) -> (String, bool) {
    let name = tokens::param_property(p);
    let type_name = match schema::field(CURVENET, name, "typeName") {
        Some(Value::Token(t)) => t.as_str().to_string(),
        Some(Value::String(s)) => s,
        _ => String::new(),
    };
    let uniform = matches!(
        schema::field(CURVENET, name, "variability"),
        Some(Value::Variability(openusd::sdf::Variability::Uniform))
    );
    (type_name, uniform)
}

/// How the schema declares setting `p`, as JSON for a settings panel: `property`, `type`,
/// `uniform`, `fallback` (an empty list for the per-spline arrays, which have none), `allowed`
/// tokens and `doc` (the schema's brief).
pub fn declaration(p: Param) -> Json {
    let name = tokens::param_property(p);
    let (type_name, uniform) = declared_type(p);
    let fallback = Curvenet::new(Basis::Bezier)
        .setting(p)
        .map_or(Json::Null, |v| to_json(&v));
    let doc = match schema::field(CURVENET, name, "customData") {
        Some(Value::Dictionary(d)) => match d.get("userDocBrief") {
            Some(Value::String(s)) => s.split_whitespace().collect::<Vec<_>>().join(" "),
            _ => String::new(),
        },
        _ => String::new(),
    };
    json!({
        "property": name,
        "type": type_name,
        "uniform": uniform,
        "fallback": fallback,
        "allowed": schema::allowed_tokens(CURVENET, name),
        "doc": doc,
    })
}

impl StageReader {
    /// The settings that have an opinion on `prim` in this stage (the others take the schema's
    /// fallback).
    pub fn authored_settings(&self, prim: &str) -> Result<Vec<Param>, UsdError> {
        let mut out = Vec::new();
        for p in Param::settings() {
            let name = tokens::param_property(p);
            let fail = |e: &dyn std::fmt::Display| UsdError::property(self.file(), prim, name, e);
            let attr = self.stage().attribute(format!("{prim}.{name}").as_str());
            let attr = attr.map_err(|e| fail(&e))?;
            if attr.has_authored_value().map_err(|e| fail(&e))? {
                out.push(p);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_is_declared_and_its_fallback_reads_back() {
        for p in Param::settings() {
            let d = declaration(p);
            let name = d["property"].as_str().unwrap();
            assert_eq!(param_named(name), Some(p));
            assert!(!d["type"].as_str().unwrap().is_empty(), "{name}");
            assert!(!d["doc"].as_str().unwrap().is_empty(), "{name}");
            assert_eq!(
                parse(p, &d["fallback"]).map(|v| to_json(&v)),
                Ok(d["fallback"].clone())
            );
        }
        assert_eq!(param_named(tokens::POINTS), None);
        assert_eq!(param_named("curvenet:nope"), None);
        let d = declaration(Param::Deformer);
        assert_eq!(d["allowed"], json!(["profile", "wire"]));
        assert_eq!(
            (d["type"].as_str(), d["uniform"].as_bool()),
            (Some("token"), Some(true))
        );
        let d = declaration(Param::Envelope);
        assert_eq!(
            (d["type"].as_str(), d["uniform"].as_bool()),
            (Some("float"), Some(false))
        );
        assert_eq!(d["fallback"], json!(1.0));
    }

    #[test]
    fn typed_text_means_what_the_schema_declares() {
        use curvenet_model::DeformerMethod;
        assert_eq!(
            parse_text(Param::Deformer, "wire"),
            Ok(ParamValue::Deformer(DeformerMethod::Wire))
        );
        assert_eq!(
            parse_text(Param::Envelope, " 0.3"),
            Ok(ParamValue::Float(0.3))
        );
        assert_eq!(to_json(&ParamValue::Float(0.3)), json!(0.3));
        assert_eq!(parse_text(Param::Order, "2"), Ok(ParamValue::Int(2)));
        assert_eq!(
            parse_text(Param::WireSplineScales, "[1, 0.5]"),
            Ok(ParamValue::Floats(vec![1.0, 0.5]))
        );
        assert_eq!(
            parse_text(Param::Deformer, "bend"),
            Err("\"bend\": expected one of profile, wire".into())
        );
        assert_eq!(
            parse_text(Param::Order, "1.5"),
            Err("1.5: expected an integer".into())
        );
        assert!(parse_text(Param::Envelope, "wire").is_err());
        assert!(parse_text(Param::WireSplineScales, "[1, \"a\"]").is_err());
        // A profile reach may be lifted; no other number may be infinite.
        let inf = ParamValue::Float(f32::INFINITY);
        assert_eq!(
            parse_text(Param::ProfileDropoffDistance, "inf"),
            Ok(inf.clone())
        );
        assert_eq!(
            parse(Param::ProfileDropoffDistance, &json!("inf")),
            Ok(inf.clone())
        );
        assert_eq!(to_json(&inf), json!("inf"));
        assert!(parse_text(Param::Envelope, "inf").is_err());
        assert!(parse_text(Param::WireDropoffDistance, "inf").is_err());
    }
}
