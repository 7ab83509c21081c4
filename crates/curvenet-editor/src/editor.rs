//! The editing state behind the server: the operation log with its undo cursor and the state
//! of the edit after each step, the session, and the view of the pending state (re-opened after
//! every change, so frames show the edit; each curvenet's deformer re-binds only when what its
//! bind reads changed, from the session's [`BindCache`]). Nothing is written to disk before
//! [`Editor::save`].

use crate::ops::{self, Op, Refused, Request};
use crate::view::{Pose, View};
use curvenet_eval::BindCache;
use curvenet_session::{Session, Snapshot};
use serde_json::{json, Value};
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::SystemTime;

/// How many joints the bind panel's search lists at most ([`Editor::joints`]).
pub const MAX_JOINT_MATCHES: usize = 50;

/// What a file was when the session read it, to notice another writer before saving over it.
#[derive(Clone, Debug, PartialEq)]
struct Fingerprint {
    len: u64,
    modified: Option<SystemTime>,
    hash: u64,
}

fn fingerprint(path: &Path) -> Option<Fingerprint> {
    let bytes = std::fs::read(path).ok()?;
    let meta = std::fs::metadata(path).ok()?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    Some(Fingerprint {
        len: meta.len(),
        modified: meta.modified().ok(),
        hash: h.finish(),
    })
}

pub struct Editor {
    stage: PathBuf,
    session: Session,
    view: View,
    /// Every curvenet's bound deformers of this session, by what their bind reads: the view
    /// takes them from here, so an edit re-binds only what it changed and undo re-binds
    /// nothing (within [`curvenet_eval::BINDS_PER_CURVENET`] states of a curvenet).
    binds: BindCache,
    /// Every operation applied since open (saves included); `ops[..cursor]` are in effect.
    ops: Vec<Op>,
    cursor: usize,
    /// The edit after `k` operations, for `k` in `0..=ops.len()`: undo and redo restore them.
    states: Vec<Snapshot>,
    /// The files a save writes, as they were when read.
    watched: Vec<(PathBuf, Option<Fingerprint>)>,
    /// The edited layers as they are on disk (as opened, then as last saved).
    saved: Snapshot,
}

/// An API failure: an HTTP status and a one-line message.
#[derive(Debug)]
pub struct ApiError {
    pub status: u16,
    pub message: String,
}

impl ApiError {
    pub fn new(status: u16, message: impl std::fmt::Display) -> ApiError {
        ApiError {
            status,
            message: message.to_string(),
        }
    }
}

impl From<Refused> for ApiError {
    fn from(e: Refused) -> Self {
        ApiError::new(422, e.0)
    }
}

impl From<curvenet_usd::UsdError> for ApiError {
    fn from(e: curvenet_usd::UsdError) -> Self {
        ApiError::new(500, e)
    }
}

impl From<curvenet_session::EditError> for ApiError {
    fn from(e: curvenet_session::EditError) -> Self {
        ApiError::new(500, e)
    }
}

impl Editor {
    pub fn open(
        stage: &Path,
        layer: Option<&Path>,
        anim_layer: Option<&Path>,
    ) -> Result<Editor, ApiError> {
        let session = open_session(stage, layer, anim_layer)?;
        let mut binds = BindCache::new();
        let view = View::open(session.edit_stage(), &session.pending_layers()?, &mut binds)?;
        let state = session.snapshot()?;
        let mut editor = Editor {
            stage: stage.to_path_buf(),
            session,
            view,
            binds,
            ops: Vec::new(),
            cursor: 0,
            saved: state.clone(),
            states: vec![state],
            watched: Vec::new(),
        };
        editor.watch();
        Ok(editor)
    }

    /// Fingerprints the edit layer, the animation layer, the stage's root layer and the stage
    /// file a save may write instead of it (absent until then, and it must stay so).
    fn watch(&mut self) {
        let layer = self.session.layer_path().to_path_buf();
        let anim = self.session.anim_layer_path().map(Path::to_path_buf);
        let edit_stage = self.session.edit_stage();
        let stage_file = (edit_stage != self.stage).then(|| edit_stage.to_path_buf());
        self.watched = [layer, self.stage.clone()]
            .into_iter()
            .chain(anim)
            .chain(stage_file)
            .map(|p| {
                let f = fingerprint(&p);
                (p, f)
            })
            .collect();
    }

    pub fn layer_path(&self) -> &Path {
        self.session.layer_path()
    }

    pub fn layer_text(&self) -> Result<String, ApiError> {
        Ok(self.session.layer_text()?)
    }

    /// The stage the pending edit composes on and its unsaved layers (path, usda text): what a
    /// reader opens to see what saving would leave ([`curvenet_session::Session::edit_stage`]).
    pub fn pending(&self) -> Result<(PathBuf, Vec<(PathBuf, String)>), ApiError> {
        let stage = self.session.edit_stage().to_path_buf();
        Ok((stage, self.session.pending_layers()?))
    }

    fn dirty(&self) -> bool {
        !self.states[self.cursor].same_layers(&self.saved)
    }

    /// Where the editing stands, sent with every answer so the page never guesses.
    pub fn status(&self) -> Value {
        json!({
            "stage": self.stage.display().to_string(),
            "layer": self.layer_path().display().to_string(),
            // As the user would type it: relative to where the editor runs, when under it.
            "layerShown": shown(self.layer_path()),
            "animLayer": self.session.anim_layer_path().map(|p| p.display().to_string()),
            // The stage that shows the edits: the stage opened, or the stage file a save writes
            // beside the layer when the stage's root is an asset that is never rewritten.
            "editStage": self.session.edit_stage().display().to_string(),
            "editStageShown": shown(self.session.edit_stage()),
            "dirty": self.dirty(),
            "canUndo": self.cursor > 0,
            "canRedo": self.cursor < self.ops.len(),
            "history": self.ops[..self.cursor].iter().map(|o| json!(o)).collect::<Vec<_>>(),
            // The evaluator's one-line error on the pending state (a bind error), and the prim
            // it blames; the edit that caused it stays, for the rigger to fix.
            "evalError": self.view.eval_error().map(|e| &e.message),
            "evalErrorPrim": self.view.eval_error().and_then(|e| e.prim.as_deref()),
            // Per curvenet, the binds this session made (`binds`) and how long the last took
            // (`lastBindMs`): what an edit cost; a bind found in the cache is not counted.
            "binds": self.binds.stats(),
        })
    }

    /// Re-opens the view on the pending state: cached frames go, and the deformers whose bind
    /// inputs changed re-bind. A pending state that does not even read keeps the old view, with
    /// the reason as its error.
    fn refresh(&mut self) -> Result<(), ApiError> {
        let pending = self.session.pending_layers()?;
        match View::open(self.session.edit_stage(), &pending, &mut self.binds) {
            Ok(v) => self.view = v,
            Err(e) => self.view.fail(e.to_string()),
        }
        Ok(())
    }

    /// The scene; without the meshes' topology and rest points unless `meshes` (no edit
    /// changes them, and at 50k points they are most of the answer).
    pub fn scene(&mut self, meshes: bool) -> Result<Value, ApiError> {
        let session = &self.session;
        let mut scene = self
            .view
            .scene_json(meshes, &|p| session.edited().contains_key(p))?;
        scene["status"] = self.status();
        scene["warnings"] = json!(self.view.warnings());
        Ok(scene)
    }

    /// Per knot of `curvenet`, the distance within which a drawn end merges into it
    /// (`Session::merge_radii`): `{"knots": [k, ...], "radii": [r, ...]}`, radii in the
    /// curvenet's local space (its scene entry's `xform` takes them to world space).
    pub fn merge_radii(&mut self, curvenet: &str) -> Result<Value, ApiError> {
        // A curvenet the session cannot load is the request's fault, as a refused op is.
        let radii = self
            .session
            .merge_radii(curvenet)
            .map_err(|e| ApiError::new(422, e))?;
        let (knots, radii): (Vec<u32>, Vec<f32>) = radii.into_iter().unzip();
        Ok(json!({ "knots": knots, "radii": radii }))
    }

    /// Where a new curvenet on `mesh` goes and its rest pose, as the create panel proposes them
    /// (`Session::new_curvenet`): a free name under the mesh's SkelRoot, `preceding` on a
    /// skinned mesh.
    pub fn new_curvenet(&self, mesh: &str) -> Result<Value, ApiError> {
        let proposal = self
            .session
            .new_curvenet(mesh)
            .map_err(|e| ApiError::new(422, e))?;
        Ok(proposal.to_json())
    }

    /// The bind panel's joint search over `curvenet`'s joints: `matches`, the full paths a
    /// search for `query` finds, best first (`Session::search_joints`; the first
    /// [`MAX_JOINT_MATCHES`], of `count`), and what binding `query` would bind — `resolved`, the
    /// full path, or `error`, the reason it would be refused (an ambiguous suffix lists its
    /// candidates) — as `curvenet_author::resolve_joint` reads it for every face.
    pub fn joints(&self, curvenet: &str, query: &str) -> Result<Value, ApiError> {
        let found = self
            .session
            .search_joints(curvenet, query)
            .map_err(|e| ApiError::new(422, e))?;
        // An empty query is no name yet: nothing to resolve.
        let resolved = (!query.trim().is_empty()).then_some(found.resolved);
        Ok(json!({
            "curvenet": curvenet,
            "query": query,
            "matches": found.matches.iter().take(MAX_JOINT_MATCHES).collect::<Vec<_>>(),
            "count": found.matches.len(),
            "resolved": resolved.as_ref().and_then(|r| r.as_ref().ok()),
            "error": resolved.and_then(Result::err).map(|e| e.to_string()),
        }))
    }

    /// The profile deformer's frames of `curvenet` at `time` ([`View::profile_frames`]).
    pub fn profile_frames(&mut self, curvenet: &str, time: f64) -> Result<Value, ApiError> {
        if !time.is_finite() {
            return Err(ApiError::new(400, "t: expected a finite time code"));
        }
        let frames = self
            .view
            .profile_frames(curvenet, time)
            .map_err(|e| ApiError::new(422, e))?;
        frames.ok_or_else(|| {
            let why = match self.view.eval_error() {
                Some(e) => e.message.clone(),
                None => "not a curvenet with a bound profile deformer".to_string(),
            };
            ApiError::new(404, format!("{curvenet}: {why}"))
        })
    }

    /// The region inside `curvenet`'s profile reach on its mesh, for a reach of `distance` (the
    /// settings panel's text; `None`: the curvenet's own) on the pending state
    /// ([`View::reach`]); 422 with the reason when there is none to show.
    pub fn reach(&mut self, curvenet: &str, distance: Option<&str>) -> Result<Value, ApiError> {
        self.view
            .reach(curvenet, distance)?
            .map_err(|e| ApiError::new(422, e))
    }

    pub fn frame(&mut self, time: f64, pose: Pose) -> Result<Rc<Vec<u8>>, ApiError> {
        if !time.is_finite() {
            return Err(ApiError::new(400, "t: expected a finite time code"));
        }
        Ok(self.view.frame(time, pose)?)
    }

    /// Evaluates one frame playback is about to ask for ([`View::prefetch`]); false when none
    /// is left.
    pub fn prefetch(&mut self) -> bool {
        self.view.prefetch()
    }

    pub fn apply(&mut self, op: Request) -> Result<Value, ApiError> {
        // A gizmo drag is recorded as the key it makes, so undo and redo replay it exactly.
        let view = &mut self.view;
        let op = op.drag_to_adjust(|c, k, t| view.knot_frame(c, k, t))?;
        let result = ops::apply(&mut self.session, &op)?;
        self.ops.truncate(self.cursor);
        self.states.truncate(self.cursor + 1);
        self.ops.push(op);
        self.states.push(self.session.snapshot()?);
        self.cursor += 1;
        self.refresh()?;
        Ok(result)
    }

    /// Returns to the state before the last operation in effect: the session restores it (the
    /// layer texts byte for byte) and the view takes the binds that go with it from the cache.
    pub fn undo(&mut self) -> Result<(), ApiError> {
        if self.cursor == 0 {
            return Err(ApiError::new(409, "nothing to undo"));
        }
        self.step_to(self.cursor - 1)
    }

    pub fn redo(&mut self) -> Result<(), ApiError> {
        if self.cursor == self.ops.len() {
            return Err(ApiError::new(409, "nothing to redo"));
        }
        self.step_to(self.cursor + 1)
    }

    fn step_to(&mut self, k: usize) -> Result<(), ApiError> {
        self.session.restore(&self.states[k])?;
        self.cursor = k;
        self.refresh()
    }

    /// The pending edit as `curvenet diff` reports it: the layer on disk against the layer now,
    /// both read from their text (nothing written).
    pub fn diff(&self) -> Result<Value, ApiError> {
        // A layer new to this session starts empty: diff against an empty layer.
        let opened = match self.saved.rig_text() {
            t if t.trim().is_empty() => "#usda 1.0\n",
            t => t,
        };
        let now = self.states[self.cursor].rig_text();
        let changes = curvenet_diff::diff_texts(self.layer_path(), opened, now)?;
        let text = self.session.pending_diff()?;
        Ok(json!({"changes": changes, "text": text}))
    }

    /// `curvenet check` on the stage as saving would leave it: on the view's evaluator, with
    /// the deformers it bound, when it bound them all; else (a bind failed) read and bound again
    /// to find every problem, as the CLI does.
    pub fn check(&mut self) -> Result<Value, ApiError> {
        let stage = self.session.edit_stage().to_path_buf();
        let report = match self.view.evaluator() {
            Some(e) => curvenet_check::check_evaluated(&stage, e)?,
            None => {
                let pending = self.session.pending_layers()?;
                curvenet_check::check_with_overrides(&stage, &pending)?
            }
        };
        Ok(json!({"report": report, "lines": report.lines(), "pendingEdits": self.dirty()}))
    }

    /// Saves the edit layer atomically unless a file it writes changed on disk since it was read.
    /// What was saved is the new baseline for `dirty` and the diff; the history stays, so undo
    /// can still go back past the save (and a second save writes the earlier state).
    pub fn save(&mut self) -> Result<Value, ApiError> {
        for (path, was) in &self.watched {
            if fingerprint(path) != *was {
                return Err(ApiError::new(
                    409,
                    format!(
                        "{}: changed on disk since the editor read it; not overwriting (save elsewhere or reopen)",
                        path.display()
                    ),
                ));
            }
        }
        let written = self.session.save()?;
        self.saved = self.states[self.cursor].clone();
        self.session
            .rebase(self.saved.rig_text(), self.saved.anim_text());
        self.watch();
        let names: Vec<String> = written.iter().map(|p| shown(p)).collect();
        let mut message = format!("saved {}", names.join(", "));
        let edit_stage = self.session.edit_stage();
        if edit_stage != self.stage && written.iter().any(|p| p == edit_stage) {
            message += &format!(
                "; open {} to see {} with the edits (it is not rewritten)",
                shown(edit_stage),
                shown(&self.stage)
            );
        }
        Ok(json!({
            "written": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "message": message,
        }))
    }
}

/// `path` relative to the working directory when it lies under it, else as it is.
fn shown(path: &Path) -> String {
    let cwd = std::env::current_dir()
        .ok()
        .and_then(|d| std::fs::canonicalize(d).ok());
    cwd.and_then(|d| path.strip_prefix(d).ok().map(Path::to_path_buf))
        .unwrap_or_else(|| path.to_path_buf())
        .display()
        .to_string()
}

fn open_session(
    stage: &Path,
    layer: Option<&Path>,
    anim_layer: Option<&Path>,
) -> Result<Session, Refused> {
    let session = Session::open(stage, layer)?;
    Ok(match anim_layer {
        Some(a) => session.with_anim_layer(a)?,
        None => session,
    })
}
