//! The editing operations the page sends (`POST /api/op`): JSON read into the session's
//! [`curvenet_session::Op`] and applied with [`Session::apply`], the call the CLI's authoring
//! verbs make, so a layer saved here is byte for byte the one the CLI writes. Positions are
//! world space, as the CLI's flags are.

use curvenet_author::{HandleSizing, Options, SnapTolerance};
use curvenet_eval::KnotFrame;
use curvenet_model::Basis;
use curvenet_session::{self as session, EditError, Session, SplitPoint};
use curvenet_usd::settings;
use glam::{DQuat, DVec3, Vec3};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One operation, as JSON: `{"op": "draw", "curvenet": "/Arm/Net", ...}`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "op", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Op {
    #[serde(rename_all = "camelCase")]
    Create {
        curvenet: String,
        mesh: String,
        #[serde(default)]
        basis: Option<String>,
        #[serde(default)]
        deformer: Option<String>,
        #[serde(default)]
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
        #[serde(default)]
        at: Option<f32>,
        #[serde(default)]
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
        #[serde(default)]
        splines: Option<Vec<usize>>,
        #[serde(default)]
        normal: Option<[f32; 3]>,
        #[serde(default)]
        point: Option<[f32; 3]>,
    },
    Bind {
        curvenet: String,
        knots: Vec<u32>,
        joints: Vec<JointWeight>,
    },
    /// Binds knots by the skin under them (`curvenet bind --from-skin`); every knot when
    /// `knots` is empty or absent.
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
    /// `{"curvenet:envelope": 0.5, "curvenet:deformer": "wire"}`: what `curvenet set` takes as
    /// NAME=VALUE, with JSON values.
    Set {
        curvenet: String,
        values: serde_json::Map<String, Value>,
    },
    /// Keys the knot's adjustment at `time` (`curvenet adjust`): values in the knot's frame,
    /// `rotate` in XYZ Euler degrees.
    Adjust {
        curvenet: String,
        knot: u32,
        time: f64,
        #[serde(default)]
        translate: Option<[f64; 3]>,
        #[serde(default)]
        rotate: Option<[f64; 3]>,
        #[serde(default)]
        scale: Option<[f64; 3]>,
    },
    /// The animator's gizmo: the knot dragged at `time` in world space, `by` an offset and
    /// `turn` a rotation about the knot (quaternion `[x, y, z, w]`, three.js's order). The editor
    /// turns it into the `adjust` that keys it ([`Op::drag_to_adjust`]) and records that.
    AdjustDrag {
        curvenet: String,
        knot: u32,
        time: f64,
        #[serde(default)]
        by: Option<[f64; 3]>,
        #[serde(default)]
        turn: Option<[f64; 4]>,
    },
}

/// The CLI's `--merge`, `--sizing` and `--tolerance`, with the same defaults.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct DrawOptions {
    pub merge: bool,
    /// `local`, `thesis` or a length, as a string or a number.
    pub sizing: Value,
    pub tolerance: Option<f32>,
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

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointWeight {
    pub joint: String,
    #[serde(default = "one")]
    pub weight: f32,
}

fn one() -> f32 {
    1.0
}

impl Op {
    pub fn curvenet(&self) -> &str {
        match self {
            Op::Create { curvenet, .. }
            | Op::Delete { curvenet }
            | Op::Draw { curvenet, .. }
            | Op::Split { curvenet, .. }
            | Op::DeleteSpline { curvenet, .. }
            | Op::Merge { curvenet, .. }
            | Op::Separate { curvenet, .. }
            | Op::Slide { curvenet, .. }
            | Op::Mirror { curvenet, .. }
            | Op::Bind { curvenet, .. }
            | Op::BindSkin { curvenet, .. }
            | Op::Unbind { curvenet, .. }
            | Op::Set { curvenet, .. }
            | Op::Adjust { curvenet, .. }
            | Op::AdjustDrag { curvenet, .. } => curvenet,
        }
    }
}

impl Op {
    /// An `adjust-drag` as the `adjust` that keys it, converted with the knot's `frame` at the
    /// drag's time: the knot then moves by `by` and turns by `turn` from where it was shown.
    /// Other operations come back as they are.
    pub fn drag_to_adjust(
        &self,
        frame: impl FnOnce(&str, u32, f64) -> Result<KnotFrame, String>,
    ) -> Result<Op, Refused> {
        let Op::AdjustDrag {
            curvenet,
            knot,
            time,
            by,
            turn,
        } = self
        else {
            return Ok(self.clone());
        };
        let by = match by {
            Some(v) if v.iter().all(|c| c.is_finite()) => Some(DVec3::from(*v)),
            Some(_) => return Err(Refused("by: expected three finite numbers".into())),
            None => None,
        };
        let turn = match turn {
            Some(q) => {
                let q = DQuat::from_array(*q);
                if !q.is_finite() || (q.length() - 1.0).abs() > 1e-3 {
                    return Err(Refused(
                        "turn: expected a unit quaternion [x, y, z, w]".into(),
                    ));
                }
                Some(q.normalize())
            }
            None => None,
        };
        let key = frame(curvenet, *knot, *time)
            .map_err(Refused)?
            .drag_key(by, turn);
        Ok(Op::Adjust {
            curvenet: curvenet.clone(),
            knot: *knot,
            time: *time,
            translate: key.translate.map(|v| v.to_array()),
            rotate: key.rotate.map(|v| v.to_array()),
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
    let op = op.to_session()?;
    Ok(session.apply(&op)?.to_json())
}

impl Op {
    /// The operation as the session takes it; refuses malformed arguments as the CLI's
    /// argument parsing does.
    pub fn to_session(&self) -> Result<session::Op, Refused> {
        let curvenet = self.curvenet().to_string();
        Ok(match self {
            Op::Create {
                mesh,
                basis,
                deformer,
                rest_pose,
                ..
            } => session::Op::Create {
                curvenet,
                mesh: mesh.clone(),
                basis: match basis.as_deref() {
                    None | Some("bezier") => Basis::Bezier,
                    Some("catmullRom") => Basis::CatmullRom,
                    Some(b) => {
                        return Err(Refused(format!("basis {b}: expected bezier or catmullRom")))
                    }
                },
                deformer: deformer.clone(),
                rest_pose: rest_pose.clone(),
            },
            Op::Delete { .. } => session::Op::Delete { curvenet },
            Op::Draw {
                strokes, options, ..
            } => session::Op::Draw {
                curvenet,
                strokes: strokes
                    .iter()
                    .map(|&[a, b]| Ok((vec3(a, "strokes")?, vec3(b, "strokes")?)))
                    .collect::<Result<_, Refused>>()?,
                options: draw_options(options)?,
            },
            Op::Split {
                spline, at, near, ..
            } => session::Op::Split {
                curvenet,
                spline: *spline,
                at: match (at, near) {
                    (Some(t), None) => SplitPoint::Parameter(*t),
                    (None, Some(p)) => SplitPoint::Near(vec3(*p, "near")?),
                    _ => {
                        return Err(Refused(
                            "split needs at (a parameter) or near (a position)".into(),
                        ))
                    }
                },
            },
            Op::DeleteSpline { splines, .. } => session::Op::DeleteSpline {
                curvenet,
                splines: splines.clone(),
            },
            Op::Merge { knots, .. } => session::Op::Merge {
                curvenet,
                knots: knots.clone(),
            },
            Op::Separate { knot, .. } => session::Op::Separate {
                curvenet,
                knot: *knot,
            },
            Op::Slide { knot, by, .. } => session::Op::Slide {
                curvenet,
                knot: *knot,
                by: vec3(*by, "by")?,
            },
            Op::Mirror {
                splines,
                normal,
                point,
                ..
            } => session::Op::Mirror {
                curvenet,
                splines: splines.clone(),
                plane: match (normal, point) {
                    (Some(n), Some(p)) => Some((vec3(*n, "normal")?, vec3(*p, "point")?)),
                    (None, None) => None,
                    _ => {
                        return Err(Refused(
                            "mirror needs both normal and point, or neither".into(),
                        ))
                    }
                },
            },
            Op::Bind { knots, joints, .. } => session::Op::Bind {
                curvenet,
                knots: knots.clone(),
                joints: joints.iter().map(|j| (j.joint.clone(), j.weight)).collect(),
            },
            Op::BindSkin { knots, .. } => session::Op::BindSkin {
                curvenet,
                knots: knots.clone(),
            },
            Op::Unbind { knots, joints, .. } => session::Op::Unbind {
                curvenet,
                knots: knots.clone(),
                joints: joints.clone(),
            },
            Op::Set { values, .. } => session::Op::Set {
                curvenet,
                values: values
                    .iter()
                    .map(|(name, v)| {
                        let p = settings::param_named(name)
                            .ok_or_else(|| Refused(format!("{name}: not a curvenet setting")))?;
                        let v =
                            settings::parse(p, v).map_err(|e| Refused(format!("{name}: {e}")))?;
                        Ok((p, v))
                    })
                    .collect::<Result<_, Refused>>()?,
            },
            Op::Adjust {
                knot,
                time,
                translate,
                rotate,
                scale,
                ..
            } => session::Op::Adjust {
                curvenet,
                knot: *knot,
                time: *time,
                translate: translate.map(DVec3::from),
                rotate: rotate.map(DVec3::from),
                scale: scale.map(DVec3::from),
            },
            Op::AdjustDrag { .. } => {
                return Err(Refused(
                    "adjust-drag: a world-space drag is converted by the editor; send adjust with values in the knot's frame".into(),
                ))
            }
        })
    }
}

fn vec3(v: [f32; 3], what: &str) -> Result<Vec3, Refused> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(Vec3::from(v))
    } else {
        Err(Refused(format!("{what}: expected three finite numbers")))
    }
}

/// The CLI's `draw_options`, over JSON values.
fn draw_options(o: &DrawOptions) -> Result<Options, Refused> {
    let sizing = match &o.sizing {
        Value::String(s) if s == "local" => HandleSizing::default(),
        Value::String(s) if s == "thesis" => HandleSizing::Thesis,
        other => match other.as_f64().or_else(|| other.as_str()?.parse().ok()) {
            Some(r) if r.is_finite() && r >= 0.0 => HandleSizing::Absolute(r as f32),
            _ => {
                return Err(Refused(format!(
                    "sizing {other}: expected local, thesis or a length"
                )))
            }
        },
    };
    let snap = match o.tolerance {
        None => SnapTolerance::default(),
        Some(d) if d.is_finite() && d >= 0.0 => SnapTolerance::Absolute(d),
        Some(d) => {
            return Err(Refused(format!(
                "tolerance {d}: expected a length of 0 or more"
            )))
        }
    };
    Ok(Options {
        snap,
        merge: o.merge,
        sizing,
    })
}
