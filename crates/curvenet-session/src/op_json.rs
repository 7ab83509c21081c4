//! [`Op`] as JSON — `{"op": "draw", "curvenet": "/Arm/Net", ...}`, the editor page's
//! `POST /api/op` body and what Python sends — read through [`crate::parse`], so the JSON form
//! accepts and refuses what the CLI's flags do. Positions are world space, as the flags' are.

use crate::op::{Op, SplitPoint};
use crate::parse;
use curvenet_author::{HandleSizing, Options, SnapTolerance};
use curvenet_model::Basis;
use curvenet_usd::settings;
use curvenet_usd::tokens::{param_property, UsdToken};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The JSON form of [`Op`]; `Op` is (de)serialised through it.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "op", rename_all = "kebab-case", deny_unknown_fields)]
pub(crate) enum OpJson {
    #[serde(rename_all = "camelCase")]
    Create {
        curvenet: String,
        mesh: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        basis: Option<String>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        deformer: Option<String>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rest_pose: Option<String>,
    },
    Delete {
        curvenet: String,
    },
    Draw {
        curvenet: String,
        /// `[[[x,y,z],[x,y,z]], ...]`, world space: what `--strokes` reads.
        strokes: Vec<[[f32; 3]; 2]>,
        #[serde(default)]
        options: DrawOptions,
    },
    Split {
        curvenet: String,
        spline: usize,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<f32>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        near: Option<[f32; 3]>,
    },
    DeleteSpline {
        curvenet: String,
        splines: Vec<usize>,
    },
    Merge {
        curvenet: String,
        knots: Vec<u32>,
    },
    Separate {
        curvenet: String,
        knot: u32,
    },
    Slide {
        curvenet: String,
        knot: u32,
        by: [f32; 3],
    },
    Mirror {
        curvenet: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        splines: Option<Vec<usize>>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        normal: Option<[f32; 3]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        point: Option<[f32; 3]>,
    },
    Bind {
        curvenet: String,
        knots: Vec<u32>,
        joints: Vec<JointWeight>,
    },
    /// Every knot when `knots` is empty or absent.
    BindSkin {
        curvenet: String,
        #[serde(default)]
        knots: Vec<u32>,
    },
    Unbind {
        curvenet: String,
        knots: Vec<u32>,
        #[serde(default)]
        joints: Vec<String>,
    },
    /// `{"curvenet:envelope": 0.5, "curvenet:deformer": "wire"}`: `curvenet set`'s NAME=VALUE
    /// with JSON values.
    Set {
        curvenet: String,
        values: serde_json::Map<String, Value>,
    },
    /// Values in the knot's frame, `rotate` in XYZ Euler degrees.
    Adjust {
        curvenet: String,
        knot: u32,
        time: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        translate: Option<[f64; 3]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rotate: Option<[f64; 3]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        scale: Option<[f64; 3]>,
    },
}

/// The CLI's `--merge`, `--sizing` and `--tolerance`, with the same defaults.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct DrawOptions {
    merge: bool,
    /// `local`, `thesis` or a length, as a string or a number.
    sizing: Value,
    #[serde(skip_serializing_if = "Option::is_none")]
    tolerance: Option<f32>,
}

impl Default for DrawOptions {
    fn default() -> Self {
        DrawOptions {
            merge: true,
            sizing: Value::from("local"),
            tolerance: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct JointWeight {
    joint: String,
    #[serde(default = "one")]
    weight: f32,
}

fn one() -> f32 {
    1.0
}

/// Why [`Op::from_json`] refused a JSON operation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OpJsonError {
    /// Not an operation's shape: an unknown `op` or field, a missing or mistyped one.
    #[error("{0}")]
    Malformed(String),
    /// An operation whose arguments are refused (a bad token, a non-finite position, an
    /// unknown setting or a value its reader would refuse): the one-line message the CLI gives.
    #[error("{0}")]
    Refused(String),
}

impl Op {
    /// Reads an operation's JSON form, telling a malformed request from refused arguments
    /// (the editor answers 400 for one, 422 for the other). `serde_json::from_value::<Op>`
    /// reads the same, with either as its error.
    pub fn from_json(v: Value) -> Result<Op, OpJsonError> {
        let j = OpJson::deserialize(v).map_err(|e| OpJsonError::Malformed(e.to_string()))?;
        Op::try_from(j).map_err(OpJsonError::Refused)
    }
}

fn options(o: &DrawOptions) -> Result<Options, String> {
    let sizing = match &o.sizing {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        other => {
            return Err(format!(
                "sizing {other}: expected local, thesis or a length"
            ))
        }
    };
    parse::draw_options(o.merge, &sizing, o.tolerance)
}

impl TryFrom<OpJson> for Op {
    type Error = String;

    fn try_from(j: OpJson) -> Result<Op, String> {
        let v3 = parse::vec3;
        Ok(match j {
            OpJson::Create {
                curvenet,
                mesh,
                basis,
                deformer,
                rest_pose,
            } => Op::Create {
                curvenet,
                mesh,
                basis: basis.as_deref().map_or(Ok(Basis::Bezier), parse::basis)?,
                deformer,
                rest_pose,
            },
            OpJson::Delete { curvenet } => Op::Delete { curvenet },
            OpJson::Draw {
                curvenet,
                strokes,
                options: o,
            } => Op::Draw {
                curvenet,
                strokes: strokes
                    .iter()
                    .map(|&[a, b]| Ok((v3(a, "strokes")?, v3(b, "strokes")?)))
                    .collect::<Result<_, String>>()?,
                options: options(&o)?,
            },
            OpJson::Split {
                curvenet,
                spline,
                at,
                near,
            } => Op::Split {
                curvenet,
                spline,
                at: parse::split_point(at, near.map(|p| v3(p, "near")).transpose()?)?,
            },
            OpJson::DeleteSpline { curvenet, splines } => Op::DeleteSpline { curvenet, splines },
            OpJson::Merge { curvenet, knots } => Op::Merge { curvenet, knots },
            OpJson::Separate { curvenet, knot } => Op::Separate { curvenet, knot },
            OpJson::Slide { curvenet, knot, by } => Op::Slide {
                curvenet,
                knot,
                by: v3(by, "by")?,
            },
            OpJson::Mirror {
                curvenet,
                splines,
                normal,
                point,
            } => Op::Mirror {
                curvenet,
                splines,
                plane: parse::mirror_plane(
                    normal.map(|n| v3(n, "normal")).transpose()?,
                    point.map(|p| v3(p, "point")).transpose()?,
                )?,
            },
            OpJson::Bind {
                curvenet,
                knots,
                joints,
            } => Op::Bind {
                curvenet,
                knots,
                joints: joints.into_iter().map(|j| (j.joint, j.weight)).collect(),
            },
            OpJson::BindSkin { curvenet, knots } => Op::BindSkin { curvenet, knots },
            OpJson::Unbind {
                curvenet,
                knots,
                joints,
            } => Op::Unbind {
                curvenet,
                knots,
                joints,
            },
            OpJson::Set { curvenet, values } => Op::Set {
                curvenet,
                values: values
                    .iter()
                    .map(|(name, v)| parse::setting(name, v))
                    .collect::<Result<_, String>>()?,
            },
            OpJson::Adjust {
                curvenet,
                knot,
                time,
                translate,
                rotate,
                scale,
            } => Op::Adjust {
                curvenet,
                knot,
                time,
                translate: translate.map(DVec3::from),
                rotate: rotate.map(DVec3::from),
                scale: scale.map(DVec3::from),
            },
        })
    }
}

impl From<Op> for OpJson {
    /// The JSON form an operation is read back from as itself (a handle sizing or snap
    /// tolerance by local edges other than the default is written as the default: no face
    /// makes one).
    fn from(op: Op) -> OpJson {
        match op {
            Op::Create {
                curvenet,
                mesh,
                basis,
                deformer,
                rest_pose,
            } => OpJson::Create {
                curvenet,
                mesh,
                basis: Some(basis.token().to_string()),
                deformer,
                rest_pose,
            },
            Op::Delete { curvenet } => OpJson::Delete { curvenet },
            Op::Draw {
                curvenet,
                strokes,
                options,
            } => OpJson::Draw {
                curvenet,
                strokes: strokes
                    .iter()
                    .map(|(a, b)| [a.to_array(), b.to_array()])
                    .collect(),
                options: DrawOptions {
                    merge: options.merge,
                    sizing: match options.sizing {
                        HandleSizing::LocalEdges(_) => Value::from("local"),
                        HandleSizing::Thesis => Value::from("thesis"),
                        HandleSizing::Absolute(r) => Value::from(r),
                    },
                    tolerance: match options.snap {
                        SnapTolerance::LocalEdges(_) => None,
                        SnapTolerance::Absolute(d) => Some(d),
                    },
                },
            },
            Op::Split {
                curvenet,
                spline,
                at,
            } => {
                let (at, near) = match at {
                    SplitPoint::Parameter(t) => (Some(t), None),
                    SplitPoint::Near(p) => (None, Some(p.to_array())),
                };
                OpJson::Split {
                    curvenet,
                    spline,
                    at,
                    near,
                }
            }
            Op::DeleteSpline { curvenet, splines } => OpJson::DeleteSpline { curvenet, splines },
            Op::Merge { curvenet, knots } => OpJson::Merge { curvenet, knots },
            Op::Separate { curvenet, knot } => OpJson::Separate { curvenet, knot },
            Op::Slide { curvenet, knot, by } => OpJson::Slide {
                curvenet,
                knot,
                by: by.to_array(),
            },
            Op::Mirror {
                curvenet,
                splines,
                plane,
            } => OpJson::Mirror {
                curvenet,
                splines,
                normal: plane.map(|(n, _)| n.to_array()),
                point: plane.map(|(_, p)| p.to_array()),
            },
            Op::Bind {
                curvenet,
                knots,
                joints,
            } => OpJson::Bind {
                curvenet,
                knots,
                joints: joints
                    .into_iter()
                    .map(|(joint, weight)| JointWeight { joint, weight })
                    .collect(),
            },
            Op::BindSkin { curvenet, knots } => OpJson::BindSkin { curvenet, knots },
            Op::Unbind {
                curvenet,
                knots,
                joints,
            } => OpJson::Unbind {
                curvenet,
                knots,
                joints,
            },
            Op::Set { curvenet, values } => OpJson::Set {
                curvenet,
                values: values
                    .iter()
                    .map(|(p, v)| (param_property(*p).to_string(), settings::to_json(v)))
                    .collect(),
            },
            Op::Adjust {
                curvenet,
                knot,
                time,
                translate,
                rotate,
                scale,
            } => OpJson::Adjust {
                curvenet,
                knot,
                time,
                translate: translate.map(|v| v.to_array()),
                rotate: rotate.map(|v| v.to_array()),
                scale: scale.map(|v| v.to_array()),
            },
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a failed test
mod tests {
    use super::*;
    use serde_json::json;

    fn read(v: Value) -> Result<Op, String> {
        serde_json::from_value(v).map_err(|e| e.to_string())
    }

    #[test]
    fn every_operation_reads_back_as_itself_from_the_json_it_writes() {
        let net = "/Arm/ElbowNet";
        for v in [
            json!({"op": "create", "curvenet": net, "mesh": "/Arm/Mesh", "restPose": "preceding"}),
            json!({"op": "delete", "curvenet": net}),
            json!({"op": "draw", "curvenet": net, "strokes": [[[0, 0.25, 0], [1, 0.25, 0]]],
                "options": {"merge": false, "sizing": 0.1, "tolerance": 0.5}}),
            json!({"op": "draw", "curvenet": net, "strokes": [], "options": {"sizing": "thesis"}}),
            json!({"op": "split", "curvenet": net, "spline": 2, "at": 0.5}),
            json!({"op": "split", "curvenet": net, "spline": 2, "near": [1, 2, 3]}),
            json!({"op": "delete-spline", "curvenet": net, "splines": [3, 4]}),
            json!({"op": "merge", "curvenet": net, "knots": [3, 7]}),
            json!({"op": "separate", "curvenet": net, "knot": 3}),
            json!({"op": "slide", "curvenet": net, "knot": 3, "by": [0, 0, 0.05]}),
            json!({"op": "mirror", "curvenet": net, "normal": [1, 0, 0], "point": [0, 0, 0]}),
            json!({"op": "bind", "curvenet": net, "knots": [0], "joints": [{"joint": "a", "weight": 0.5}]}),
            json!({"op": "bind-skin", "curvenet": net}),
            json!({"op": "unbind", "curvenet": net, "knots": [0, 1], "joints": ["a"]}),
            json!({"op": "set", "curvenet": net, "values": {"curvenet:envelope": 0.5, "curvenet:deformer": "wire"}}),
            json!({"op": "adjust", "curvenet": net, "knot": 13, "time": 24, "translate": [0, 0.1, 0]}),
        ] {
            let op = read(v.clone()).unwrap_or_else(|e| panic!("{v}: {e}"));
            let back = serde_json::to_value(&op).unwrap();
            assert_eq!(read(back.clone()), Ok(op), "{v} → {back}");
        }
    }

    #[test]
    fn a_malformed_operation_is_told_from_refused_arguments() {
        let net = "/Arm/ElbowNet";
        assert!(matches!(
            Op::from_json(json!({"op": "slide", "curvenet": net, "knot": 3})),
            Err(OpJsonError::Malformed(m)) if m.contains("missing field `by`")
        ));
        assert_eq!(
            Op::from_json(json!({"op": "create", "curvenet": net, "mesh": "/M", "basis": "x"})),
            Err(OpJsonError::Refused(
                "basis x: expected bezier or catmullRom".into()
            ))
        );
    }

    #[test]
    fn malformed_operations_are_refused_naming_what_is_wrong() {
        let net = "/Arm/ElbowNet";
        for (v, says) in [
            (
                json!({"op": "slide", "curvenet": net, "knot": 3, "by": [0, 0]}),
                "expected an array of length 3",
            ),
            (
                json!({"op": "bend", "curvenet": net}),
                "unknown variant `bend`",
            ),
            (
                json!({"op": "slide", "curvenet": net, "knot": 3, "by": [0, 0, 0], "far": 1}),
                "unknown field `far`",
            ),
            (
                json!({"op": "create", "curvenet": net, "mesh": "/M", "basis": "linear"}),
                "basis linear: expected bezier or catmullRom",
            ),
            (
                json!({"op": "draw", "curvenet": net, "strokes": [], "options": {"sizing": "big"}}),
                "sizing big: expected local, thesis or a length",
            ),
            (
                json!({"op": "draw", "curvenet": net, "strokes": [], "options": {"tolerance": -1}}),
                "tolerance -1: expected a length of 0 or more",
            ),
            (
                json!({"op": "split", "curvenet": net, "spline": 0}),
                "split needs at",
            ),
            (
                json!({"op": "mirror", "curvenet": net, "normal": [1, 0, 0]}),
                "mirror needs both normal and point",
            ),
            (
                json!({"op": "set", "curvenet": net, "values": {"points": [1]}}),
                "points: not a curvenet setting",
            ),
            (
                json!({"op": "set", "curvenet": net, "values": {"curvenet:envelope": "high"}}),
                "curvenet:envelope: ",
            ),
        ] {
            let e = read(v.clone()).expect_err(&v.to_string());
            assert!(e.contains(says) && !e.contains('\n'), "{v}: {e}");
        }
    }
}
