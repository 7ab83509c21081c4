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
//! It also carries `pose` (`deformed`, or `skinning`: skinning alone, meshes only), `skeletons`
//! (joint world positions) and `error` (why the evaluator could not run, in which case meshes
//! are at rest).

use curvenet_eval::{BindCache, Deformed, EvalError, Evaluator};
use curvenet_model::{AnimMap, DeformerMethod, Param, ParamValue, Scene};
use curvenet_profile::deformer::{Reach, ReachField};
use curvenet_usd::{settings, tokens, StageReader, UsdError};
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

/// What the view reads the stage through.
enum Source {
    /// The evaluator bound the pending state: its reader and scene serve the view too, so an
    /// edit composes the stage once.
    Bound(Box<Evaluator>),
    /// It did not: the stage read on its own, shown at rest.
    Read(Box<(StageReader, Scene)>),
}

/// Which deformation a frame's meshes show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pose {
    /// Skinning, then the curvenet deformers: what `curvenet bake` writes.
    Deformed,
    /// Skinning alone (after blend shapes), before any curvenet: to compare with what they add.
    Skinning,
}

pub struct View {
    source: Source,
    /// Why frames show the meshes at rest (the evaluator's one-line error), if they do.
    problem: Option<EvalProblem>,
    warnings: Vec<String>,
    /// Encoded frames by time code bits and pose. A view is never changed, only replaced, so
    /// they stay true for its life.
    frames: HashMap<(u64, Pose), Rc<Vec<u8>>>,
    /// The frame last asked for: [`View::prefetch`] evaluates the ones after it.
    last_asked: Option<(f64, Pose)>,
}

/// How many frames after the one last asked for [`View::prefetch`] evaluates. One: the server
/// cannot stop an evaluation for a request, so a request that came while it evaluated a frame
/// further ahead would wait for it; one ahead, played frames are all ready (a 50k-point frame
/// with a profile curvenet takes 26 ms, a 24 fps frame lasts 42).
const PREFETCH_AHEAD: u32 = 1;

fn mat(m: DMat4) -> Vec<f64> {
    m.to_cols_array().to_vec()
}

fn flat(points: &[Vec3]) -> Vec<f32> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

/// The deformed points of one evaluation: by mesh index, and by curvenet index.
type Evaluated = (HashMap<usize, Vec<Vec3>>, Vec<(usize, Vec<Vec3>)>);

fn evaluate(e: &mut Evaluator, time: f64, pose: Pose) -> Result<Evaluated, EvalError> {
    let mut meshes = HashMap::new();
    let mut nets = Vec::new();
    match pose {
        Pose::Deformed => {
            for (d, p, _) in e.evaluate(time)?.prims {
                match d {
                    Deformed::Mesh(m) => {
                        meshes.insert(m, p);
                    }
                    Deformed::Curvenet(c) => nets.push((c, p)),
                    // The viewport shows meshes and curvenets only.
                    Deformed::PointBased(_) => {}
                }
            }
        }
        Pose::Skinning => meshes.extend(e.evaluate_skinning(time)?),
    }
    Ok((meshes, nets))
}

impl View {
    /// The stage with `pending` layers (path, usda text) read in place of their files; each
    /// curvenet's deformer comes from `binds` when what its bind reads is unchanged.
    pub fn open(
        stage: &Path,
        pending: &[(PathBuf, String)],
        binds: &mut BindCache,
    ) -> Result<View, UsdError> {
        let (source, problem, warnings) = match Evaluator::open_cached(stage, pending, binds) {
            Ok(e) => {
                let warnings = e.warnings().to_vec();
                (Source::Bound(Box::new(e)), None, warnings)
            }
            // A rig that cannot bind is still shown (at rest), with the evaluator's one-line
            // error; a stage that does not even read is an error here.
            Err(e) => {
                let mut reader = StageReader::open_with_overrides(stage, pending)?;
                let scene = reader.read_scene()?;
                let problem = Some(EvalProblem::from(&e));
                (Source::Read(Box::new((reader, scene))), problem, Vec::new())
            }
        };
        Ok(View {
            source,
            problem,
            warnings,
            frames: HashMap::new(),
            last_asked: None,
        })
    }

    /// Marks the view as not showing the current state, for `message`: frames then show the
    /// meshes at rest with it.
    pub fn fail(&mut self, message: String) {
        self.problem = Some(EvalProblem {
            prim: None,
            message,
        });
        self.frames.clear();
    }

    pub fn eval_error(&self) -> Option<&EvalProblem> {
        self.problem.as_ref()
    }

    /// The evaluator of the pending state, when it bound every deformer (and nothing since
    /// marked the view as failed).
    pub fn evaluator(&mut self) -> Option<&mut Evaluator> {
        match (&mut self.source, &self.problem) {
            (Source::Bound(e), None) => Some(e),
            _ => None,
        }
    }

    /// The frame an adjustment of `knot` of `curvenet` acts in at `time`, on the pending state
    /// (what the animator's gizmo converts a drag with); the one-line reason when there is none.
    pub fn knot_frame(
        &mut self,
        curvenet: &str,
        knot: u32,
        time: f64,
    ) -> Result<curvenet_eval::KnotFrame, String> {
        match (&mut self.source, &self.problem) {
            (Source::Bound(e), None) => e
                .knot_frame(curvenet, knot, time)
                .map_err(|e| e.to_string()),
            (_, problem) => Err(format!(
                "adjust: the stage does not evaluate, so the knot's frame is unknown: {}",
                problem.as_ref().map_or("", |p| p.message.as_str())
            )),
        }
    }

    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    fn scene(&self) -> &Scene {
        match &self.source {
            Source::Bound(e) => e.scene(),
            Source::Read(read) => &read.1,
        }
    }

    fn reader(&mut self) -> &mut StageReader {
        match &mut self.source {
            Source::Bound(e) => e.reader(),
            Source::Read(read) => &mut read.0,
        }
    }

    /// Local-to-world transforms of `paths` at `time`.
    fn world_xforms(&mut self, paths: &[String], time: f64) -> Result<Vec<DMat4>, UsdError> {
        paths
            .iter()
            .map(|p| self.reader().local_to_world(p, time))
            .collect()
    }

    fn skeletons(&mut self, time: f64) -> Result<Vec<Value>, UsdError> {
        let mut out = Vec::new();
        for s in 0..self.scene().skeletons.len() {
            let (path, anim) = {
                let scene = self.scene();
                let sk = &scene.skeletons[s];
                let anim = sk.animation.map(|a| scene.animations[a].path.clone());
                (sk.path.clone(), anim)
            };
            let pose = match &anim {
                Some(a) => Some(self.reader().joint_pose(a, time)?),
                None => None,
            };
            let to_world = self.reader().local_to_world(&path, time)?;
            let scene = self.scene();
            let sk = &scene.skeletons[s];
            let skel = &sk.skeleton;
            let local = sk.animation.zip(pose).and_then(|(a, pose)| {
                AnimMap::new(skel, &scene.animations[a].joints)
                    .and_then(|m| m.local_transforms(skel, &pose))
                    .ok()
            });
            let world = match local {
                Some(l) => skel.world_from_local(&l),
                None if skel.rest_local.len() == skel.len() => {
                    skel.world_from_local(&skel.rest_local)
                }
                None => skel.bind_world.clone(),
            };
            let positions: Vec<[f64; 3]> = world
                .iter()
                .map(|w| {
                    (to_world * *w)
                        .transform_point3(glam::DVec3::ZERO)
                        .to_array()
                })
                .collect();
            out.push(json!({
                "path": path,
                "joints": skel.joints,
                "parents": skel.parents,
                "positions": positions,
            }));
        }
        Ok(out)
    }

    /// The scene at the stage's start: meshes at rest (unless `meshes` is false: they do not
    /// change with an edit), skeletons, and the curvenets as they compose with the pending edit
    /// (`edited`: whether this session changed one).
    pub fn scene_json(
        &mut self,
        meshes: bool,
        edited: &dyn Fn(&str) -> bool,
    ) -> Result<Value, UsdError> {
        let start = self.scene().time.start;
        let mesh_paths: Vec<String> = match meshes {
            true => self.scene().meshes.iter().map(|m| m.path.clone()).collect(),
            false => Vec::new(),
        };
        let net_paths: Vec<String> = self
            .scene()
            .curvenets
            .iter()
            .map(|c| c.path.clone())
            .collect();
        let mesh_xf = self.world_xforms(&mesh_paths, start)?;
        let net_xf = self.world_xforms(&net_paths, start)?;
        let authored = net_paths
            .iter()
            .map(|p| self.reader().authored_settings(p))
            .collect::<Result<Vec<_>, _>>()?;
        let skeletons = self.skeletons(start)?;
        let scene = self.scene();
        let mut mesh_json = Vec::new();
        for (m, xform) in scene.meshes.iter().zip(mesh_xf) {
            mesh_json.push(json!({
                "path": m.path,
                "points": flat(&m.mesh.points),
                "faceVertexCounts": m.mesh.face_counts,
                "faceVertexIndices": m.mesh.face_indices,
                "xform": mat(xform),
                "skeleton": m.binding.as_ref().map(|b| &scene.skeletons[b.skeleton].path),
                "curvenets": scene.curvenets_on(&m.path).iter().map(|&c| &scene.curvenets[c].path).collect::<Vec<_>>(),
            }));
        }
        let mut curvenets = Vec::new();
        for ((c, xform), authored) in scene.curvenets.iter().zip(net_xf).zip(authored) {
            let skeleton = c
                .binding
                .as_ref()
                .map(|b| scene.skeletons[b.skeleton].path.clone());
            let bound: Vec<bool> = match &c.binding {
                Some(b) => (0..c.curvenet.points.len())
                    .map(|i| b.influences.of_point(i).1.iter().any(|&w| w != 0.0))
                    .collect(),
                None => vec![false; c.curvenet.points.len()],
            };
            let mut j = net_json(
                &c.path,
                c.surface.as_deref(),
                skeleton.as_deref(),
                &c.curvenet,
                &bound,
                xform,
                edited(&c.path),
            );
            j["authored"] = json!(authored
                .iter()
                .map(|&p| tokens::param_property(p))
                .collect::<Vec<_>>());
            // A bind error shows next to the curvenet it blames.
            j["error"] = json!(self
                .problem
                .as_ref()
                .filter(|e| e.prim.as_deref() == Some(&c.path))
                .map(|e| &e.message));
            curvenets.push(j);
        }
        curvenets.sort_by(|a, b| a["path"].as_str().cmp(&b["path"].as_str()));
        let t = &scene.time;
        let mut out = json!({
            "time": {"start": t.start, "end": t.end, "timeCodesPerSecond": t.time_codes_per_second, "framesPerSecond": t.frames_per_second},
            "upAxis": scene.up_axis,
            "curvenets": curvenets,
            "skeletons": skeletons,
            // How the schema declares each setting (type, fallback, allowed tokens, doc).
            "settings": Param::settings().map(settings::declaration).collect::<Vec<_>>(),
        });
        if meshes {
            out["meshes"] = json!(mesh_json);
        }
        Ok(out)
    }

    /// Frame `time` in `pose`, encoded as the module doc says; cached. A skinning frame carries
    /// the meshes only.
    pub fn frame(&mut self, time: f64, pose: Pose) -> Result<Rc<Vec<u8>>, UsdError> {
        self.last_asked = Some((time, pose));
        self.frame_at(time, pose)
    }

    /// Evaluates and caches one of the frames playback would ask for next — the frames after
    /// the one last asked for, wrapping from the end to the start as the page's playback does —
    /// and says whether there was one left to do. A server calls it when no request waits, so
    /// that a heavy frame (the profile deformer on a large mesh takes tens of milliseconds) is
    /// ready before it is asked for.
    pub fn prefetch(&mut self) -> bool {
        let Some((from, pose)) = self.last_asked else {
            return false;
        };
        let (start, end) = (self.scene().time.start, self.scene().time.end);
        let mut t = from;
        for _ in 0..PREFETCH_AHEAD {
            t = if t + 1.0 > end { start } else { t + 1.0 };
            if t == from {
                break;
            }
            if !self.frames.contains_key(&(t.to_bits(), pose)) {
                // An error is cached in the frame, as when the page asks for it.
                let _ = self.frame_at(t, pose);
                return true;
            }
        }
        false
    }

    fn frame_at(&mut self, time: f64, pose: Pose) -> Result<Rc<Vec<u8>>, UsdError> {
        let key = (time.to_bits(), pose);
        if let Some(f) = self.frames.get(&key) {
            return Ok(f.clone());
        }
        let mut error = self.problem.as_ref().map(|e| e.message.clone());
        let (meshes, nets) = match (&mut self.source, &self.problem) {
            (Source::Bound(e), None) => evaluate(e, time, pose).unwrap_or_else(|err| {
                error = Some(err.to_string());
                Default::default()
            }),
            _ => Default::default(),
        };
        let mesh_paths: Vec<String> = self.scene().meshes.iter().map(|m| m.path.clone()).collect();
        let net_paths: Vec<String> = nets
            .iter()
            .map(|(c, _)| self.scene().curvenets[*c].path.clone())
            .collect();
        let mesh_xf = self.world_xforms(&mesh_paths, time)?;
        let net_xf = self.world_xforms(&net_paths, time)?;
        let mut data: Vec<f32> = Vec::new();
        let mut segments = Vec::new();
        for (m, (path, xform)) in mesh_paths.iter().zip(mesh_xf).enumerate() {
            let points = meshes
                .get(&m)
                .map_or(self.scene().meshes[m].mesh.points.as_slice(), Vec::as_slice);
            segments.push(json!({
                "kind": "mesh", "path": path, "offset": data.len(), "count": points.len(),
                "xform": mat(xform),
            }));
            data.extend(points.iter().flat_map(|p| p.to_array()));
        }
        for ((_, points), (path, xform)) in nets.iter().zip(net_paths.iter().zip(net_xf)) {
            segments.push(json!({
                "kind": "curvenet", "path": path, "offset": data.len(), "count": points.len(),
                "xform": mat(xform),
            }));
            data.extend(points.iter().flat_map(|p| p.to_array()));
        }
        let header = json!({
            "time": time,
            "pose": match pose { Pose::Deformed => "deformed", Pose::Skinning => "skinning" },
            "segments": segments,
            "skeletons": self.skeletons(time)?,
            "error": error,
        });
        let encoded = Rc::new(encode(&header, &data));
        self.frames.insert(key, encoded.clone());
        Ok(encoded)
    }
}

impl View {
    /// The profile deformer's frames of curvenet `path` at `time` (world space, per segment
    /// between samples: `at`, `along` = tangent × length, and per side `normal` and `across` =
    /// binormal × width), for the viewport's overlay; `None` when it has no bound profile
    /// deformer.
    pub fn profile_frames(&mut self, path: &str, time: f64) -> Result<Option<Value>, EvalError> {
        let Source::Bound(e) = &mut self.source else {
            return Ok(None);
        };
        if self.problem.is_some() {
            return Ok(None);
        }
        let Some(c) = e.scene().curvenets.iter().position(|c| c.path == path) else {
            return Ok(None);
        };
        let v3 = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let side =
            |s: &curvenet_eval::SideAxes| json!({"normal": v3(s.normal), "across": v3(s.across)});
        Ok(e.profile_frames(c, time)?.map(|segments| {
            json!({
                "curvenet": path,
                "time": time,
                "segments": segments.iter().map(|s| json!({
                    "at": v3(s.midpoint), "along": v3(s.along),
                    "left": side(&s.left), "right": side(&s.right),
                })).collect::<Vec<_>>(),
            })
        }))
    }
}

impl View {
    /// The region inside the reach of profile curvenet `path` (`GET /api/reach`): the vertices
    /// of its mesh (at rest, as the deformer binds them) within the reach of its curves, for a
    /// `curvenet:profile:dropoffDistance` of `distance` as the settings panel's text spells it
    /// (`0` derives the reach, `inf` lifts it) or, when `None`, the curvenet's own. Computed as
    /// the deformer does ([`ReachField`], the curvenet's drawn points carried into the mesh's
    /// space at the stage's start), so what is outside is exactly what a bind pins. The inner
    /// `Err` is the one-line reason there is no region to show (no such profile curvenet, no
    /// mesh, a value a reader would refuse).
    pub fn reach(
        &mut self,
        path: &str,
        distance: Option<&str>,
    ) -> Result<Result<Value, String>, UsdError> {
        let property = tokens::PROFILE_DROPOFF_DISTANCE;
        let scene = self.scene();
        let Some(c) = scene.curvenets.iter().position(|c| c.path == path) else {
            return Ok(Err(format!("{path}: not a curvenet of the stage")));
        };
        let net = &scene.curvenets[c];
        if net.curvenet.deformer != DeformerMethod::Profile {
            return Ok(Err(format!(
                "{path}: its deformer is not the profile deformer, whose reach {property} is"
            )));
        }
        let Some(m) =
            (net.surface.as_ref()).and_then(|s| scene.meshes.iter().position(|m| &m.path == s))
        else {
            return Ok(Err(format!("{path}: names no mesh the stage defines")));
        };
        // The value as `set` would store it (an f32), and refused as a reader refuses it.
        let mut in_mesh = net.curvenet.clone();
        if let Some(text) = distance {
            match settings::parse_text(Param::ProfileDropoffDistance, text) {
                Ok(ParamValue::Float(d)) => in_mesh.profile.dropoff_distance = d,
                Ok(_) => return Ok(Err(format!("{property}: {text}: expected a distance"))),
                Err(e) => return Ok(Err(format!("{property}: {e}"))),
            }
        }
        if let Err(e) = in_mesh.validate_as(DeformerMethod::Profile) {
            return Ok(Err(format!("{property} {}", e.message)));
        }
        let dropoff = f64::from(in_mesh.profile.dropoff_distance);
        let mesh_path = scene.meshes[m].path.clone();
        let t = scene.time.start;
        let to_mesh = self.reader().local_to_world(&mesh_path, t)?.inverse()
            * self.reader().local_to_world(path, t)?;
        for p in &mut in_mesh.points {
            *p = to_mesh.transform_point3(p.as_dvec3()).as_vec3();
        }
        let mesh = &self.scene().meshes[m].mesh;
        let n = mesh.points.len() as u32;
        let reach = Reach::from_dropoff(dropoff);
        let edge = f64::from(mesh.mean_edge_length());
        let (inside, radius) = match ReachField::new(&in_mesh, reach, edge, 1.0) {
            Some(field) => (
                complement_runs(&field.beyond(&mesh.points), n),
                Some(field.max_radius()),
            ),
            // No limit: all of it (the parts the curves touch follow them; the rest keeps its
            // place whatever the reach).
            None if reach == Reach::Unlimited => (vec![0, n], None),
            // No spline to reach from: nothing.
            None => (Vec::new(), None),
        };
        let count: u32 = inside.chunks(2).map(|r| r[1]).sum();
        Ok(Ok(json!({
            "curvenet": path,
            "mesh": mesh_path,
            "distance": settings::to_json(&ParamValue::Float(in_mesh.profile.dropoff_distance)),
            "reach": match reach {
                Reach::Auto => "derived",
                Reach::Distance(_) => "distance",
                Reach::Unlimited => "unlimited",
            },
            "radius": radius,
            "points": n,
            "count": count,
            "inside": inside,
        })))
    }
}

/// The vertices of `0..n` not in `beyond` (ascending), as runs: `[start, length, start,
/// length, ...]`.
fn complement_runs(beyond: &[u32], n: u32) -> Vec<u32> {
    let mut runs = Vec::new();
    let mut at = 0;
    for &v in beyond.iter().chain(std::iter::once(&n)) {
        if v > at {
            runs.extend([at, v - at]);
        }
        at = at.max(v.saturating_add(1));
    }
    runs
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
        // Every setting's value by property name, the schema's fallback where unauthored.
        "values": Param::settings()
            .filter_map(|p| Some((tokens::param_property(p).to_string(), settings::to_json(&net.setting(p)?))))
            .collect::<serde_json::Map<String, Value>>(),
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
    out.extend(data.iter().flat_map(|f| f.to_le_bytes()));
    out
}

#[cfg(test)]
mod tests {
    use super::complement_runs;

    #[test]
    fn the_vertices_not_beyond_the_reach_are_runs() {
        assert_eq!(complement_runs(&[], 5), vec![0, 5]);
        assert_eq!(complement_runs(&[0, 1, 2, 3, 4], 5), Vec::<u32>::new());
        assert_eq!(complement_runs(&[0, 3, 4, 7], 9), vec![1, 2, 5, 2, 8, 1]);
        assert_eq!(complement_runs(&[8], 9), vec![0, 8]);
        assert_eq!(complement_runs(&[], 0), Vec::<u32>::new());
    }
}
