//! The editing operations the page sends (`POST /api/op`): the session's own
//! [`curvenet_session::Op`] in its JSON form, applied with [`Session::apply`], the call the
//! CLI's authoring verbs make, so a layer saved here is byte for byte the one the CLI writes;
//! and the one request that is the editor's own, the animator's gizmo drag ([`AdjustDrag`]),
//! turned into the `adjust` it keys. Positions are world space, as the CLI's flags are.

use crate::editor::ApiError;
use curvenet_eval::KnotFrame;
pub use curvenet_session::Op;
use curvenet_session::{EditError, OpJsonError, Session};
use glam::{DQuat, DVec3};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;

/// What the page posts: an operation (`{"op": "draw", "curvenet": "/Arm/Net", ...}`), or an
/// `adjust-drag`.
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    Op(Op),
    AdjustDrag(AdjustDrag),
}

/// The animator's gizmo: the knot dragged at `time` in world space, `by` an offset and `turn` a
/// rotation about the knot (quaternion `[x, y, z, w]`, three.js's order). The editor turns it
/// into the `adjust` that keys it ([`Request::drag_to_adjust`]) and records that.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AdjustDrag {
    pub curvenet: String,
    pub knot: u32,
    pub time: f64,
    #[serde(default)]
    pub by: Option<[f64; 3]>,
    #[serde(default)]
    pub turn: Option<[f64; 4]>,
}

/// [`AdjustDrag`] under its tag, as the page sends it.
#[derive(Deserialize)]
#[serde(tag = "op", rename_all = "kebab-case")]
enum DragJson {
    AdjustDrag(AdjustDrag),
}

impl<'de> Deserialize<'de> for Request {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Request, D::Error> {
        let v = Value::deserialize(d)?;
        if v.get("op").and_then(Value::as_str) == Some("adjust-drag") {
            let DragJson::AdjustDrag(drag) = DragJson::deserialize(v).map_err(D::Error::custom)?;
            Ok(Request::AdjustDrag(drag))
        } else {
            Op::deserialize(v)
                .map(Request::Op)
                .map_err(D::Error::custom)
        }
    }
}

impl Request {
    /// Reads the page's JSON: [`ApiError`] 400 when it is no operation (an unknown `op` or field,
    /// a missing one), 422 with the CLI's one-line message when its arguments are refused.
    pub fn from_json(v: Value) -> Result<Request, ApiError> {
        if v.get("op").and_then(Value::as_str) == Some("adjust-drag") {
            return match DragJson::deserialize(v) {
                Ok(DragJson::AdjustDrag(drag)) => Ok(Request::AdjustDrag(drag)),
                Err(e) => Err(ApiError::new(400, format!("op: {e}"))),
            };
        }
        match Op::from_json(v) {
            Ok(op) => Ok(Request::Op(op)),
            Err(OpJsonError::Malformed(e)) => Err(ApiError::new(400, format!("op: {e}"))),
            Err(OpJsonError::Refused(e)) => Err(ApiError::new(422, e)),
        }
    }
}

impl From<Op> for Request {
    fn from(op: Op) -> Request {
        Request::Op(op)
    }
}

impl Request {
    /// An `adjust-drag` as the `adjust` that keys it, converted with the knot's `frame` at the
    /// drag's time: the knot then moves by `by` and turns by `turn` from where it was shown.
    /// Other operations come back as they are.
    pub fn drag_to_adjust(
        self,
        frame: impl FnOnce(&str, u32, f64) -> Result<KnotFrame, String>,
    ) -> Result<Op, Refused> {
        let AdjustDrag {
            curvenet,
            knot,
            time,
            by,
            turn,
        } = match self {
            Request::Op(op) => return Ok(op),
            Request::AdjustDrag(drag) => drag,
        };
        let by = match by {
            Some(v) if v.iter().all(|c| c.is_finite()) => Some(DVec3::from(v)),
            Some(_) => return Err(Refused("by: expected three finite numbers".into())),
            None => None,
        };
        let turn = match turn {
            Some(q) => {
                let q = DQuat::from_array(q);
                if !q.is_finite() || (q.length() - 1.0).abs() > 1e-3 {
                    return Err(Refused(
                        "turn: expected a unit quaternion [x, y, z, w]".into(),
                    ));
                }
                Some(q.normalize())
            }
            None => None,
        };
        let key = frame(&curvenet, knot, time)
            .map_err(Refused)?
            .drag_key(by, turn);
        Ok(Op::Adjust {
            curvenet,
            knot,
            time,
            translate: key.translate,
            rotate: key.rotate,
            scale: None,
        })
    }
}

/// A refused operation: one line, as the CLI prints it after `curvenet: error: `.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Refused(pub String);

impl From<EditError> for Refused {
    fn from(e: EditError) -> Self {
        Refused(e.to_string())
    }
}

/// Applies `op` to `session`: the session's one-line message when refused, and then nothing
/// has changed. The answer is the CLI's `--json` report of the operation.
pub fn apply(session: &mut Session, op: &Op) -> Result<Value, Refused> {
    Ok(session.apply(op)?.to_json())
}
