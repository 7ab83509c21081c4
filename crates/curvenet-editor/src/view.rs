//! What the viewport draws: the scene description (`GET /api/scene`) and evaluated frames
//! (`GET /api/frame`).
//!
//! Both read the stage as saving would leave it: the session's pending layers stand in for
//! their files (`StageReader::open_with_overrides`), and the editor re-opens the view after
//! every edit, so frames show the new deformation with nothing written.
//!
//! Frame layout (little-endian): `u32` length N of a JSON header, N bytes of header, zero
//! padding to a multiple of 4, then `f32` data. The header lists `segments`, each
//! `{"kind": "mesh"|"curvenet", "path", "offset", "count", "xform"}`: `count` points (xyz) start
//! at float `offset` of the data, in the prim's local space; `xform` is its local-to-world
//! matrix at that time, 16 numbers in glam's column-major order (three.js `Matrix4.fromArray`).
//! It also carries `skeletons` (joint world positions) and `error` (why the evaluator could
//! not run, in which case meshes are at rest).

use curvenet_eval::{EvalError, Evaluator};
use curvenet_model::{AnimMap, Scene};
use curvenet_usd::{StageReader, UsdError};
use glam::{DMat4, Vec3};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Why the evaluator could not bind the stage: the one line the CLI prints, and the prim it
/// blames (a curvenet, for a deformer's refusal).
#[derive(Clone, Debug, PartialEq)]
pub struct EvalProblem {
    pub prim: Option<String>,
    pub message: String,
}

impl From<&EvalError> for EvalProblem {
    fn from(e: &EvalError) -> Self {
        EvalProblem {
            prim: e.prim().map(str::to_string),
            message: e.to_string(),
        }
    }
}

pub struct View {
    reader: StageReader,
    scene: Scene,
    evaluator: Result<Evaluator, EvalProblem>,
    /// Encoded frames by time code bits. A view is never changed, only replaced, so they stay
    /// true for its life.
    frames: HashMap<u64, Rc<Vec<u8>>>,
}

fn mat(m: DMat4) -> Vec<f64> {
    m.to_cols_array().to_vec()
}

fn flat(points: &[Vec3]) -> Vec<f32> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

impl View {
    /// The stage with `pending` layers (path, usda text) read in place of their files.
    pub fn open(stage: &Path, pending: &[(PathBuf, String)]) -> Result<View, UsdError> {
        let mut reader = StageReader::open_with_overrides(stage, pending)?;
        let scene = reader.read_scene()?;
        // A rig that cannot bind is still shown (at rest), with the evaluator's one-line error.
        let evaluator =
            Evaluator::open_with_overrides(stage, pending).map_err(|e| EvalProblem::from(&e));
        Ok(View {
            reader,
            scene,
            evaluator,
            frames: HashMap::new(),
        })
    }

    /// Marks the view as not showing the current state, for `message`: frames then show the
    /// meshes at rest with it.
    pub fn fail(&mut self, message: String) {
        self.evaluator = Err(EvalProblem {
            prim: None,
            message,
        });
        self.frames.clear();
    }

    pub fn eval_error(&self) -> Option<&EvalProblem> {
        self.evaluator.as_ref().err()
    }

    pub fn warnings(&self) -> Vec<String> {
        self.evaluator
            .as_ref()
            .map(|e| e.warnings().to_vec())
            .unwrap_or_default()
    }

    fn skeletons(&mut self, time: f64) -> Result<Vec<Value>, UsdError> {
        let mut out = Vec::new();
        for s in &self.scene.skeletons {
            let skel = &s.skeleton;
            let local = match s.animation {
                Some(a) => {
                    let anim = &self.scene.animations[a];
                    let pose = self.reader.joint_pose(&anim.path, time)?;
                    AnimMap::new(skel, &anim.joints)
                        .and_then(|m| m.local_transforms(skel, &pose))
                        .ok()
                }
                None => None,
            };
            let world = match local {
                Some(l) => skel.world_from_local(&l),
                None if skel.rest_local.len() == skel.len() => {
                    skel.world_from_local(&skel.rest_local)
                }
                None => skel.bind_world.clone(),
            };
            let to_world = self.reader.local_to_world(&s.path, time)?;
            let positions: Vec<[f64; 3]> = world
                .iter()
                .map(|w| {
                    (to_world * *w)
                        .transform_point3(glam::DVec3::ZERO)
                        .to_array()
                })
                .collect();
            out.push(json!({
                "path": s.path,
                "joints": skel.joints,
                "parents": skel.parents,
                "positions": positions,
            }));
        }
        Ok(out)
    }

    /// The scene at the stage's start: meshes at rest, skeletons, and the curvenets as they
    /// compose with the pending edit (`edited`: whether this session changed one).
    pub fn scene_json(&mut self, edited: &dyn Fn(&str) -> bool) -> Result<Value, UsdError> {
        let start = self.scene.time.start;
        let mut meshes = Vec::new();
        for m in &self.scene.meshes {
            meshes.push(json!({
                "path": m.path,
                "points": flat(&m.mesh.points),
                "faceVertexCounts": m.mesh.face_counts,
                "faceVertexIndices": m.mesh.face_indices,
                "xform": mat(self.reader.local_to_world(&m.path, start)?),
                "skeleton": m.binding.as_ref().map(|b| &self.scene.skeletons[b.skeleton].path),
                "curvenets": self.scene.curvenets_on(&m.path).iter().map(|&c| &self.scene.curvenets[c].path).collect::<Vec<_>>(),
            }));
        }
        let mut curvenets = Vec::new();
        for c in &self.scene.curvenets {
            let skeleton = c
                .binding
                .as_ref()
                .map(|b| self.scene.skeletons[b.skeleton].path.clone());
            let bound: Vec<bool> = match &c.binding {
                Some(b) => (0..c.curvenet.points.len())
                    .map(|i| b.influences.of_point(i).1.iter().any(|&w| w != 0.0))
                    .collect(),
                None => vec![false; c.curvenet.points.len()],
            };
            let xform = self.reader.local_to_world(&c.path, start)?;
            let mut j = net_json(
                &c.path,
                c.surface.as_deref(),
                skeleton.as_deref(),
                &c.curvenet,
                &bound,
                xform,
                edited(&c.path),
            );
            // A bind error shows next to the curvenet it blames.
            j["error"] = json!(self
                .eval_error()
                .filter(|e| e.prim.as_deref() == Some(&c.path))
                .map(|e| &e.message));
            curvenets.push(j);
        }
        curvenets.sort_by(|a, b| a["path"].as_str().cmp(&b["path"].as_str()));
        let t = &self.scene.time;
        Ok(json!({
            "time": {"start": t.start, "end": t.end, "timeCodesPerSecond": t.time_codes_per_second, "framesPerSecond": t.frames_per_second},
            "upAxis": self.scene.up_axis,
            "meshes": meshes,
            "curvenets": curvenets,
            "skeletons": self.skeletons(start)?,
        }))
    }

    /// Frame `time`, encoded as the module doc says; cached.
    pub fn frame(&mut self, time: f64) -> Result<Rc<Vec<u8>>, UsdError> {
        if let Some(f) = self.frames.get(&time.to_bits()) {
            return Ok(f.clone());
        }
        let mut data: Vec<f32> = Vec::new();
        let mut segments = Vec::new();
        let mut error = self.eval_error().map(|e| e.message.clone());
        let evaluated = match &mut self.evaluator {
            Ok(e) => match e.evaluate(time) {
                Ok(f) => Some(f),
                Err(err) => {
                    error = Some(err.to_string());
                    None
                }
            },
            Err(_) => None,
        };
        for (m, mesh) in self.scene.meshes.iter().enumerate() {
            let deformed = evaluated.as_ref().and_then(|f| {
                f.prims.iter().find_map(|(d, p, _)| {
                    (*d == curvenet_eval::Deformed::Mesh(m)).then_some(p.as_slice())
                })
            });
            let points = deformed.unwrap_or(&mesh.mesh.points);
            segments.push(json!({
                "kind": "mesh", "path": mesh.path, "offset": data.len(), "count": points.len(),
                "xform": mat(self.reader.local_to_world(&mesh.path, time)?),
            }));
            data.extend(flat(points));
        }
        if let Some(f) = &evaluated {
            for (d, p, _) in &f.prims {
                if let curvenet_eval::Deformed::Curvenet(c) = d {
                    let path = &self.scene.curvenets[*c].path;
                    segments.push(json!({
                        "kind": "curvenet", "path": path, "offset": data.len(), "count": p.len(),
                        "xform": mat(self.reader.local_to_world(path, time)?),
                    }));
                    data.extend(flat(p));
                }
            }
        }
        let header = json!({
            "time": time,
            "segments": segments,
            "skeletons": self.skeletons(time)?,
            "error": error,
        });
        let encoded = Rc::new(encode(&header, &data));
        self.frames.insert(time.to_bits(), encoded.clone());
        Ok(encoded)
    }
}

fn net_json(
    path: &str,
    mesh: Option<&str>,
    skeleton: Option<&str>,
    net: &curvenet_model::Curvenet,
    bound: &[bool],
    xform: DMat4,
    edited: bool,
) -> Value {
    json!({
        "path": path,
        "mesh": mesh,
        "skeleton": skeleton,
        "edited": edited,
        "xform": mat(xform),
        "points": flat(&net.points),
        "splines": net.splines,
        "knots": net.knots(),
        "bound": bound,
        "settings": net,
    })
}

/// `u32` header length, the JSON header, padding to 4 bytes, then the floats.
pub fn encode(header: &Value, data: &[f32]) -> Vec<u8> {
    let text = header.to_string();
    let mut out = Vec::with_capacity(8 + text.len() + data.len() * 4);
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(text.as_bytes());
    while out.len() % 4 != 0 {
        out.push(0);
    }
    for f in data {
        out.extend(f.to_le_bytes());
    }
    out
}
