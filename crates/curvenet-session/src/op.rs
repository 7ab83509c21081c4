//! One authoring operation as plain data ([`Op`]), applied by [`Session::apply`]: the CLI's
//! verbs, the editor's requests and Python all build an `Op` from their own input and call
//! `apply`, so the same operation writes the same bytes whichever face asked for it.

use crate::session::{EditError, Loaded, Session, SkinSource};
use curvenet_author::{AuthorError, End, Options, Plane, SkinSampler, SplitAt};
use curvenet_model::{Basis, Param, ParamValue};
use curvenet_usd::anim::{AdjustOp, AdjustValues};
use curvenet_usd::settings;
use curvenet_usd::tokens::param_property;
use glam::{DVec3, Vec3};
use serde_json::{json, Value};

/// Where [`Op::Split`] cuts a spline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SplitPoint {
    /// At a curve parameter in `0..1`.
    Parameter(f32),
    /// At the curve point nearest a world-space position.
    Near(Vec3),
}

/// An authoring operation on one curvenet. Positions, offsets and planes are in world space.
///
/// Its JSON form (serde) is the editor page's: `{"op": "slide", "curvenet": "/Arm/Net", "knot":
/// 3, "by": [0, 0, 0.05]}`, the variant's name in kebab case under `op`; reading it checks the
/// arguments as the CLI's flags are checked ([`crate::parse`]).
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(try_from = "crate::op_json::OpJson", into = "crate::op_json::OpJson")]
pub enum Op {
    /// Starts a new curvenet on `mesh`; `deformer` (`profile` | `wire`) and `rest_pose`
    /// (`projection` | `preceding`) are authored when given. Without a rest pose, one on a
    /// skinned mesh gets `preceding` ([`Session::new_curvenet`]), authored.
    Create {
        curvenet: String,
        mesh: String,
        basis: Basis,
        deformer: Option<String>,
        rest_pose: Option<String>,
    },
    /// Removes the curvenet's spec from the edit layer.
    Delete {
        curvenet: String,
    },
    /// Draws one spline per stroke between points snapped to the surface.
    Draw {
        curvenet: String,
        strokes: Vec<(Vec3, Vec3)>,
        options: Options,
    },
    Split {
        curvenet: String,
        spline: usize,
        at: SplitPoint,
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
    /// Slides a knot over the surface by a world-space offset.
    Slide {
        curvenet: String,
        knot: u32,
        by: Vec3,
    },
    /// Mirrors `splines` (all with `None`) across `plane` (world normal, world point; `None`:
    /// the character's left/right plane).
    Mirror {
        curvenet: String,
        splines: Option<Vec<usize>>,
        plane: Option<(Vec3, Vec3)>,
    },
    /// Binds knots to weighted joints (name, weight): a joint's path, its own name or a unique
    /// suffix of its path ([`curvenet_author::resolve_joint`]); [`OpDetail::Bound`] names the
    /// full paths.
    Bind {
        curvenet: String,
        knots: Vec<u32>,
        joints: Vec<(String, f32)>,
    },
    /// Binds knots (every knot when empty) by the skin under them: the mesh's joint influences
    /// at each knot's surface point ([`curvenet_author::SkinSampler`]).
    BindSkin {
        curvenet: String,
        knots: Vec<u32>,
    },
    /// Removes `joints` (all when empty) from knots' bindings.
    Unbind {
        curvenet: String,
        knots: Vec<u32>,
        joints: Vec<String>,
    },
    /// Authors settings (`curvenet:envelope`, `curvenet:wire:scale`, ...), each checked as a
    /// stage's reader checks it; later values of one setting win.
    Set {
        curvenet: String,
        values: Vec<(Param, ParamValue)>,
    },
    /// Keys the animator's adjustment of `knot` at stage time `time` in the animation layer
    /// ([`Session::with_anim_layer`]): the given ops get a sample there, in the knot's frame as
    /// the evaluator applies them (`curvenet_eval::KnotFrame` converts a world drag). The
    /// knot's `CurvenetAdjustment` is made on first use.
    Adjust {
        curvenet: String,
        knot: u32,
        time: f64,
        translate: Option<DVec3>,
        /// Euler degrees about X, then Y, then Z (`xformOp:rotateXYZ`).
        rotate: Option<DVec3>,
        scale: Option<DVec3>,
    },
}

impl Op {
    /// The curvenet the operation edits.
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
            | Op::Adjust { curvenet, .. } => curvenet,
        }
    }
}

/// What an operation did, per kind.
#[derive(Clone, Debug, PartialEq)]
pub enum OpDetail {
    Created {
        mesh: String,
    },
    Deleted,
    Drawn {
        splines: Vec<usize>,
        /// The new knots bound by the skin (drawing on a skinned mesh binds them so).
        skin_bound: Vec<u32>,
    },
    Split(curvenet_author::Split),
    DeletedSplines {
        splines: Vec<usize>,
    },
    Merged {
        knot: u32,
    },
    Separated {
        knots: Vec<u32>,
    },
    Slid {
        knot: u32,
        position: Vec3,
    },
    Mirrored {
        pairs: Vec<(usize, usize)>,
    },
    Bound {
        knots: Vec<u32>,
        joints: Vec<(String, f32)>,
    },
    Unbound {
        knots: Vec<u32>,
    },
    /// Knots bound by the skin, each with the joints it took.
    SkinBound {
        knots: Vec<(u32, Vec<(String, f32)>)>,
    },
    /// The settings authored, in the order they are written.
    Set {
        values: Vec<(Param, ParamValue)>,
    },
    /// `prim` (new when `created`) has samples of `values` at `time`.
    Adjusted {
        prim: String,
        knot: u32,
        time: f64,
        created: bool,
        values: AdjustValues,
    },
}

/// The size of a curvenet after an operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetCounts {
    pub splines: usize,
    pub knots: usize,
    pub control_points: usize,
}

/// The answer to [`Session::apply`].
#[derive(Clone, Debug, PartialEq)]
pub struct OpOutcome {
    pub curvenet: String,
    pub detail: OpDetail,
    /// The curvenet's size afterwards (`None` after a delete).
    pub counts: Option<NetCounts>,
}

impl OpOutcome {
    /// The report as the CLI's `--json` prints it (without the file fields the CLI adds).
    pub fn to_json(&self) -> Value {
        let mut v = match &self.detail {
            OpDetail::Created { mesh } => json!({"created": self.curvenet, "mesh": mesh}),
            OpDetail::Deleted => json!({"deleted": self.curvenet}),
            OpDetail::Drawn {
                splines,
                skin_bound,
            } => json!({"drawn": splines, "boundFromSkin": skin_bound}),
            OpDetail::Split(s) => {
                json!({"knot": s.knot, "first": s.first, "second": s.second, "t": s.t})
            }
            OpDetail::DeletedSplines { splines } => json!({"deletedSplines": splines}),
            OpDetail::Merged { knot } => json!({"knot": knot}),
            OpDetail::Separated { knots } => json!({"knots": knots}),
            OpDetail::Slid { knot, position } => {
                json!({"knot": knot, "position": position.to_array()})
            }
            OpDetail::Mirrored { pairs } => json!({"pairs": pairs}),
            OpDetail::Bound { knots, joints } => json!({"bound": knots, "joints": joints}),
            OpDetail::Unbound { knots } => json!({"unbound": knots}),
            OpDetail::SkinBound { knots } => {
                let joints: serde_json::Map<String, Value> = knots
                    .iter()
                    .map(|(k, j)| (k.to_string(), json!(j)))
                    .collect();
                let bound: Vec<u32> = knots.iter().map(|(k, _)| *k).collect();
                json!({"boundFromSkin": bound, "joints": joints})
            }
            OpDetail::Set { values } => {
                let set: serde_json::Map<String, Value> = values
                    .iter()
                    .map(|(p, v)| (param_property(*p).to_string(), settings::to_json(v)))
                    .collect();
                json!({ "set": set })
            }
            OpDetail::Adjusted {
                prim,
                knot,
                time,
                created,
                values,
            } => {
                let v = |op| values.get(op).map(|v: DVec3| v.to_array());
                json!({"adjusted": prim, "knot": knot, "time": time, "created": created,
                    "translate": v(AdjustOp::Translate), "rotate": v(AdjustOp::Rotate),
                    "scale": v(AdjustOp::Scale)})
            }
        };
        if let (Some(c), Some(obj)) = (self.counts, v.as_object_mut()) {
            obj.insert("splines".into(), json!(c.splines));
            obj.insert("controlPoints".into(), json!(c.control_points));
            obj.insert("knots".into(), json!(c.knots));
        }
        v
    }
}

fn check_token(what: &str, value: &Option<String>, allowed: &[&str]) -> Result<(), String> {
    match value {
        Some(v) if !allowed.contains(&v.as_str()) => Err(format!(
            "{what} {v}: expected one of {}",
            allowed.join(", ")
        )),
        _ => Ok(()),
    }
}

impl Session {
    /// Applies `op` and authors the result into the edit layer (in memory; [`Session::save`]
    /// writes it). On error nothing has changed, in the layer or in the session.
    pub fn apply(&mut self, op: &Op) -> Result<OpOutcome, EditError> {
        if let Op::Adjust {
            curvenet,
            knot,
            time,
            translate,
            rotate,
            scale,
        } = op
        {
            let values = AdjustValues {
                translate: *translate,
                rotate: *rotate,
                scale: *scale,
            };
            let detail = self.adjust(curvenet, *knot, *time, &values)?;
            return Ok(OpOutcome {
                curvenet: curvenet.clone(),
                detail,
                counts: None,
            });
        }
        let outcome = self.apply_rig(op)?;
        self.rig_edited = true;
        Ok(outcome)
    }

    /// [`Session::apply`] for the operations that edit the rig layer.
    fn apply_rig(&mut self, op: &Op) -> Result<OpOutcome, EditError> {
        if self.edits_would_rewrite_the_asset() {
            return Err(self.err(crate::session::NO_LAYER_FOR_BINARY));
        }
        let curvenet = op.curvenet().to_string();
        match op {
            Op::Delete { .. } => {
                if !self.delete(&curvenet)? {
                    return Err(self.err(format!(
                        "{curvenet}: the edit layer {} has no spec for it",
                        self.layer_path().display()
                    )));
                }
                Ok(OpOutcome {
                    curvenet,
                    detail: OpDetail::Deleted,
                    counts: None,
                })
            }
            Op::Create {
                mesh,
                basis,
                deformer,
                rest_pose,
                ..
            } => {
                check_token("deformer", deformer, &["profile", "wire"])
                    .and_then(|()| check_token("restPose", rest_pose, &["projection", "preceding"]))
                    .map_err(|m| self.err(m))?;
                let mut loaded = self.create(&curvenet, mesh, *basis)?;
                loaded.deformer = deformer.clone();
                // Unasked, a curvenet on a skinned mesh layers on the skin (authored, so the
                // layer says so): what the editor's create panel proposes too.
                loaded.rest_pose = match rest_pose {
                    Some(r) => Some(r.clone()),
                    None => Some(self.new_curvenet(mesh)?.rest_pose)
                        .filter(|r| *r == "preceding")
                        .map(str::to_string),
                };
                let counts = counts(&loaded);
                self.store_owned(loaded)?;
                Ok(OpOutcome {
                    curvenet,
                    detail: OpDetail::Created { mesh: mesh.clone() },
                    counts: Some(counts),
                })
            }
            _ => {
                let (mut loaded, was_edited) = self.take_edited(&curvenet)?;
                let before = (loaded.net.clone(), loaded.settings.clone());
                let skin = match op {
                    Op::Draw { .. } | Op::BindSkin { .. } => self.skin_source(&loaded),
                    _ => Ok(None),
                };
                let result = skin
                    .and_then(|skin| needs_skin(op, skin, &loaded, self.stage_path()))
                    .and_then(|skin| edit(&mut loaded, op, self.stage_path(), skin.as_ref()));
                let result = match result {
                    Ok(detail) => {
                        let counts = counts(&loaded);
                        // `store` authors nothing when it fails, so the session is unchanged.
                        match self.store(&loaded) {
                            Ok(()) => Ok(OpOutcome {
                                curvenet,
                                detail,
                                counts: Some(counts),
                            }),
                            Err(e) => Err(e),
                        }
                    }
                    Err(e) => Err(e),
                };
                if result.is_err() && was_edited {
                    (loaded.net, loaded.settings) = before;
                    self.put_back(loaded);
                }
                result
            }
        }
    }
}

fn counts(l: &Loaded) -> NetCounts {
    NetCounts {
        splines: l.net.num_splines(),
        knots: l.net.knots().len(),
        control_points: l.net.num_points(),
    }
}

/// The skin an operation binds knots by, when it does: [`Op::BindSkin`] refuses a mesh without
/// one, [`Op::Draw`] then binds nothing.
fn needs_skin(
    op: &Op,
    source: Option<SkinSource>,
    loaded: &Loaded,
    stage: &std::path::Path,
) -> Result<Option<SkinSource>, EditError> {
    match (source, op) {
        (None, Op::BindSkin { curvenet, .. }) => Err(EditError::Other {
            file: stage.to_path_buf(),
            message: format!(
                "{curvenet}: its mesh {} has no skin on the curvenet's skeleton to bind by",
                loaded.mesh
            ),
        }),
        (source, _) => Ok(source),
    }
}

/// The sampler over `skin`: its cage, else the curvenet's own `surface` (the mesh's polygons).
fn sampler<'a>(skin: &'a SkinSource, surface: &'a curvenet_geom::Surface) -> SkinSampler<'a> {
    SkinSampler::new(skin.cage.as_ref().unwrap_or(surface), &skin.influences)
}

/// The curvenet operations, on a loaded curvenet.
fn edit(
    loaded: &mut Loaded,
    op: &Op,
    stage: &std::path::Path,
    skin: Option<&SkinSource>,
) -> Result<OpDetail, EditError> {
    let fail = |l: &Loaded, e: AuthorError| l.author_error(stage, e);
    let surface = loaded.surface.clone();
    Ok(match op {
        Op::Draw {
            strokes, options, ..
        } => {
            let local: Vec<(Vec3, Vec3)> = strokes
                .iter()
                .map(|&(a, b)| (loaded.to_local(a), loaded.to_local(b)))
                .collect();
            let splines = loaded
                .net
                .draw(&surface, &local, options)
                .map_err(|e| fail(loaded, e))?;
            // New knots on a skinned mesh follow the skin at once, so a half-drawn curvenet
            // never stays at rest while the body moves; knots already bound keep their binding.
            let mut skin_bound: Vec<u32> = Vec::new();
            if let Some(skin) = skin {
                for &s in &splines {
                    for end in [End::Start, End::End] {
                        let k = loaded.net.knot_of(s, end).map_err(|e| fail(loaded, e))?;
                        if loaded.net.influences().of_point(k).is_empty()
                            && !skin_bound.contains(&k)
                        {
                            skin_bound.push(k);
                        }
                    }
                }
                skin_bound.sort_unstable();
                loaded
                    .net
                    .bind_knots_from_skin(&skin_bound, &sampler(skin, &surface))
                    .map_err(|e| fail(loaded, e))?;
            }
            OpDetail::Drawn {
                splines,
                skin_bound,
            }
        }
        Op::Split { spline, at, .. } => {
            let how = match *at {
                SplitPoint::Parameter(t) => SplitAt::Parameter(t),
                SplitPoint::Near(p) => SplitAt::NearestTo(loaded.to_local(p)),
            };
            let s = loaded
                .net
                .split(Some(&surface), *spline, how)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Split(s)
        }
        Op::DeleteSpline { splines, .. } => {
            loaded
                .net
                .delete_splines(splines)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::DeletedSplines {
                splines: splines.clone(),
            }
        }
        Op::Merge { knots, .. } => {
            let m = loaded
                .net
                .merge_knots(&surface, knots)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Merged { knot: m.knot }
        }
        Op::Separate { knot, .. } => {
            let knots = loaded
                .net
                .separate_knot(*knot)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Separated { knots }
        }
        Op::Slide { knot, by, .. } => {
            let offset = loaded.vector_to_local(*by);
            let at = loaded
                .net
                .slide_knot(&surface, *knot, offset)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Slid {
                knot: *knot,
                position: at.position,
            }
        }
        Op::Mirror { splines, plane, .. } => {
            let plane = match plane {
                Some((n, p)) => Plane::new(loaded.vector_to_local(*n), loaded.to_local(*p))
                    .map_err(|e| fail(loaded, e))?,
                None => Plane::character(&surface),
            };
            let m = loaded
                .net
                .mirror_splines(&surface, &plane, splines.as_deref(), &Options::default())
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Mirrored { pairs: m.pairs }
        }
        Op::Bind { knots, joints, .. } => {
            // Joints as typed (a joint's own name, a suffix of its path) are bound, and
            // reported, as the full paths they name.
            let joints: Vec<(String, f32)> = joints
                .iter()
                .map(|(n, w)| Ok((loaded.net.influences().joint_path(n)?.to_string(), *w)))
                .collect::<Result<_, AuthorError>>()
                .map_err(|e| fail(loaded, e))?;
            let refs: Vec<(&str, f32)> = joints.iter().map(|(n, w)| (n.as_str(), *w)).collect();
            loaded
                .net
                .bind_knots(knots, &refs)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Bound {
                knots: knots.clone(),
                joints,
            }
        }
        Op::BindSkin { knots, .. } => {
            let knots = match knots.is_empty() {
                true => loaded.net.knots(),
                false => knots.clone(),
            };
            // `needs_skin` refused a mesh without skin, so one is here.
            let Some(skin) = skin else {
                return Err(EditError::Other {
                    file: stage.to_path_buf(),
                    message: format!("{}: no skin to bind by", loaded.path),
                });
            };
            loaded
                .net
                .bind_knots_from_skin(&knots, &sampler(skin, &surface))
                .map_err(|e| fail(loaded, e))?;
            let inf = loaded.net.influences();
            let knots = knots
                .iter()
                .map(|&k| {
                    let joints = inf
                        .of_point(k)
                        .iter()
                        .map(|&(j, w)| (inf.joints[j as usize].clone(), w))
                        .collect();
                    (k, joints)
                })
                .collect();
            OpDetail::SkinBound { knots }
        }
        Op::Unbind { knots, joints, .. } => {
            let names: Vec<&str> = joints.iter().map(String::as_str).collect();
            let which = (!names.is_empty()).then_some(names.as_slice());
            loaded
                .net
                .unbind_knots(knots, which)
                .map_err(|e| fail(loaded, e))?;
            OpDetail::Unbound {
                knots: knots.clone(),
            }
        }
        Op::Set { values, .. } => set(loaded, values, stage)?,
        Op::Create { .. } | Op::Delete { .. } | Op::Adjust { .. } => {
            return Err(EditError::Other {
                file: stage.to_path_buf(),
                message: "internal: create, delete and adjust are not curvenet edits".into(),
            })
        }
    })
}

/// [`Op::Set`]: the settings applied to the curvenet and checked together, as a stage's reader
/// checks them, so the layer written always reads; remembered for every later store.
fn set(
    loaded: &mut Loaded,
    values: &[(Param, ParamValue)],
    stage: &std::path::Path,
) -> Result<OpDetail, EditError> {
    let refused = |p: Param, message: String| EditError::Other {
        file: stage.to_path_buf(),
        message: format!("{}.{}: {message}", loaded.path, param_property(p)),
    };
    if values.is_empty() {
        return Err(EditError::Other {
            file: stage.to_path_buf(),
            message: format!("{}: set needs at least one NAME=VALUE", loaded.path),
        });
    }
    let (mut net, influences, widths) = loaded.net.clone().into_parts();
    for (p, v) in values {
        net.set_setting(*p, v.clone())
            .map_err(|e| refused(*p, e.message))?;
    }
    net.validate().map_err(|e| refused(e.param, e.message))?;
    loaded.net = curvenet_author::BoundCurvenet::from_parts(net, influences, widths)
        .map_err(|e| loaded.author_error(stage, e))?;
    for (p, v) in values {
        loaded.settings.insert(*p, v.clone());
    }
    let mut written: Vec<(Param, ParamValue)> = loaded
        .settings
        .iter()
        .map(|(p, v)| (*p, v.clone()))
        .collect();
    written.retain(|(p, _)| values.iter().any(|(q, _)| q == p));
    Ok(OpDetail::Set { values: written })
}
