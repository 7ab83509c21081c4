//! The parsers and checks of an operation's arguments, shared by every face: the CLI reads its
//! flags' text with them, and [`Op`](crate::Op)'s JSON form (the editor's page, Python) is read
//! through them, so a value is accepted or refused — with the same one-line message, naming
//! the argument as the face calls it (`what`) — whichever face typed it.

use crate::op::SplitPoint;
use curvenet_author::{HandleSizing, Options, SnapTolerance};
use curvenet_model::{Basis, Param, ParamValue};
use curvenet_usd::settings;
use glam::{DVec3, Vec3};
use serde_json::Value;

/// `bezier` or `catmullRom`.
pub fn basis(name: &str) -> Result<Basis, String> {
    match name {
        "bezier" => Ok(Basis::Bezier),
        "catmullRom" => Ok(Basis::CatmullRom),
        b => Err(format!("basis {b}: expected bezier or catmullRom")),
    }
}

/// Three finite numbers as a position or an offset.
pub fn vec3(v: [f32; 3], what: &str) -> Result<Vec3, String> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(Vec3::from(v))
    } else {
        Err(format!("{what}: expected three finite numbers"))
    }
}

/// `X,Y,Z` as three finite numbers, parsed at the precision they are authored in.
fn components<T>(s: &str, what: &str) -> Result<[T; 3], String>
where
    T: std::str::FromStr + Copy + Into<f64>,
{
    let v: Vec<T> = s
        .split(',')
        .map(|x| x.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{what} {s}: expected X,Y,Z"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|&c| c.into().is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("{what} {s}: expected three finite numbers X,Y,Z")),
    }
}

/// `X,Y,Z` text as a single-precision vector (positions, offsets, planes).
pub fn vec3_text(s: &str, what: &str) -> Result<Vec3, String> {
    components::<f32>(s, what).map(Vec3::from)
}

/// `X,Y,Z` text in double precision (adjustment values are keyed as doubles where USD has them).
pub fn dvec3_text(s: &str, what: &str) -> Result<DVec3, String> {
    components::<f64>(s, what).map(DVec3::from)
}

/// A handle radius: `local` (half the local edge length), `thesis` or a length of 0 or more.
pub fn sizing(text: &str, what: &str) -> Result<HandleSizing, String> {
    match text {
        "local" => Ok(HandleSizing::default()),
        "thesis" => Ok(HandleSizing::Thesis),
        other => match other.parse::<f32>() {
            Ok(r) if r.is_finite() && r >= 0.0 => Ok(HandleSizing::Absolute(r)),
            _ => Err(format!(
                "{what} {other}: expected local, thesis or a length"
            )),
        },
    }
}

/// How far a stroke end may be from the surface: a length of 0 or more (default: one local
/// edge length).
pub fn tolerance(d: Option<f32>, what: &str) -> Result<SnapTolerance, String> {
    match d {
        None => Ok(SnapTolerance::default()),
        Some(d) if d.is_finite() && d >= 0.0 => Ok(SnapTolerance::Absolute(d)),
        Some(d) => Err(format!("{what} {d}: expected a length of 0 or more")),
    }
}

/// A draw's options from the faces' `merge`, `sizing` and `tolerance`.
pub fn draw_options(merge: bool, sizing_text: &str, tol: Option<f32>) -> Result<Options, String> {
    Ok(Options {
        snap: tolerance(tol, "tolerance")?,
        merge,
        sizing: sizing(sizing_text, "sizing")?,
    })
}

/// A setting by its schema name (`curvenet:envelope`) with a JSON value, checked as a stage's
/// reader reads it.
pub fn setting(name: &str, value: &Value) -> Result<(Param, ParamValue), String> {
    let p = settings::param_named(name.trim())
        .ok_or_else(|| format!("{name}: not a curvenet setting"))?;
    let v = settings::parse(p, value).map_err(|e| format!("{name}: {e}"))?;
    Ok((p, v))
}

/// `NAME=VALUE` (what `curvenet set` takes): VALUE a number, a token or a list of numbers,
/// as JSON or bare text.
pub fn setting_text(name_value: &str) -> Result<(Param, ParamValue), String> {
    let (name, value) = name_value
        .split_once('=')
        .ok_or_else(|| format!("{name_value}: expected NAME=VALUE"))?;
    let text = value.trim();
    let v = serde_json::from_str(text).unwrap_or_else(|_| Value::from(text));
    setting(name, &v)
}

/// `JOINT` or `JOINT=WEIGHT` (weight 1 when not given); the joint as typed, resolved against
/// the skeleton when the operation applies ([`curvenet_author::resolve_joint`]).
pub fn joint_weight_text(text: &str, what: &str) -> Result<(String, f32), String> {
    match text.rsplit_once('=') {
        Some((name, w)) => match w.trim().parse::<f32>() {
            Ok(w) if w.is_finite() => Ok((name.to_string(), w)),
            _ => Err(format!("{what} {text}: the weight is not a number")),
        },
        None => Ok((text.to_string(), 1.0)),
    }
}

/// A split's point: a parameter `at` or a world position `near`, exactly one of them.
pub fn split_point(at: Option<f32>, near: Option<Vec3>) -> Result<SplitPoint, String> {
    match (at, near) {
        (Some(t), None) if t.is_finite() => Ok(SplitPoint::Parameter(t)),
        (Some(t), None) => Err(format!("at {t}: expected a finite curve parameter")),
        (None, Some(p)) => Ok(SplitPoint::Near(p)),
        _ => Err("split needs at (a parameter) or near (a position), one of them".into()),
    }
}

/// A mirror plane: both `normal` and `point` (world space), or neither (the character's plane).
pub fn mirror_plane(
    normal: Option<Vec3>,
    point: Option<Vec3>,
) -> Result<Option<(Vec3, Vec3)>, String> {
    match (normal, point) {
        (Some(n), Some(p)) => Ok(Some((n, p))),
        (None, None) => Ok(None),
        _ => Err("mirror needs both normal and point, or neither".into()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a failed test
mod tests {
    use super::*;

    #[test]
    fn text_arguments_parse_or_name_what_is_wrong() {
        assert_eq!(vec3_text("1, 2,3", "--by"), Ok(Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(
            vec3_text("1,2", "--by"),
            Err("--by 1,2: expected three finite numbers X,Y,Z".into())
        );
        assert_eq!(
            vec3_text("1,x,2", "--by"),
            Err("--by 1,x,2: expected X,Y,Z".into())
        );
        assert!(vec3_text("1,inf,2", "--by").is_err());
        assert_eq!(sizing("0.2", "--sizing"), Ok(HandleSizing::Absolute(0.2)));
        assert_eq!(
            sizing("big", "--sizing"),
            Err("--sizing big: expected local, thesis or a length".into())
        );
        assert!(tolerance(Some(-1.0), "tolerance").is_err());
        assert_eq!(
            joint_weight_text("a/b=0.25", "--joint"),
            Ok(("a/b".into(), 0.25))
        );
        assert_eq!(joint_weight_text("a/b", "--joint"), Ok(("a/b".into(), 1.0)));
        assert!(joint_weight_text("a=x", "--joint")
            .unwrap_err()
            .contains("the weight is not a number"));
        assert!(joint_weight_text("a=NaN", "--joint").is_err());
        assert_eq!(
            setting_text("curvenet:envelope=0.5").map(|(p, _)| p),
            Ok(Param::Envelope)
        );
        assert!(setting_text("curvenet:envelope")
            .unwrap_err()
            .contains("expected NAME=VALUE"));
        assert!(setting_text("points=[1]")
            .unwrap_err()
            .contains("not a curvenet setting"));
        assert!(split_point(None, None).is_err());
        assert!(split_point(Some(f32::NAN), None).is_err());
        assert!(mirror_plane(Some(Vec3::X), None).is_err());
        assert_eq!(basis("catmullRom"), Ok(Basis::CatmullRom));
        assert!(basis("linear").is_err());
    }
}
