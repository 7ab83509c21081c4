//! The editing state behind the server: the operation log with its undo cursor, the session the
//! log was applied to, and the view of the pending state (re-opened after every change, so the
//! deformers re-bind and frames show the edit). Nothing is written to disk before
//! [`Editor::save`].

use crate::ops::{self, Op, Refused};
use crate::view::View;
use curvenet_session::Session;
use serde_json::{json, Value};
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::SystemTime;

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
    layer: Option<PathBuf>,
    session: Session,
    view: View,
    /// Every operation applied since open (or the last save); `ops[..cursor]` are in effect.
    ops: Vec<Op>,
    cursor: usize,
    /// The edit layer's text after `k` operations, for `k` in `0..=ops.len()`: what undo must
    /// return to, byte for byte.
    texts: Vec<String>,
    /// The files a save writes, as they were when read.
    watched: Vec<(PathBuf, Option<Fingerprint>)>,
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
    pub fn open(stage: &Path, layer: Option<&Path>) -> Result<Editor, ApiError> {
        let session = open_session(stage, layer)?;
        let view = View::open(stage, &session.pending_layers()?)?;
        let text = session.layer_text()?;
        let mut editor = Editor {
            stage: stage.to_path_buf(),
            layer: layer.map(Path::to_path_buf),
            session,
            view,
            ops: Vec::new(),
            cursor: 0,
            texts: vec![text],
            watched: Vec::new(),
        };
        editor.watch();
        Ok(editor)
    }

    /// Fingerprints the edit layer and the stage's root layer (which a save may sublayer into).
    fn watch(&mut self) {
        let layer = self.session.layer_path().to_path_buf();
        self.watched = [layer, self.stage.clone()]
            .into_iter()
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

    fn dirty(&self) -> bool {
        self.cursor > 0 && self.texts[self.cursor] != self.texts[0]
    }

    /// Where the editing stands, sent with every answer so the page never guesses.
    pub fn status(&self) -> Value {
        json!({
            "stage": self.stage.display().to_string(),
            "layer": self.layer_path().display().to_string(),
            "dirty": self.dirty(),
            "canUndo": self.cursor > 0,
            "canRedo": self.cursor < self.ops.len(),
            "history": self.ops[..self.cursor].iter().map(|o| json!(o)).collect::<Vec<_>>(),
            // The evaluator's one-line error on the pending state (a bind error), and the prim
            // it blames; the edit that caused it stays, for the rigger to fix.
            "evalError": self.view.eval_error().map(|e| &e.message),
            "evalErrorPrim": self.view.eval_error().and_then(|e| e.prim.as_deref()),
        })
    }

    /// Re-opens the view on the pending state: the deformers re-bind, cached frames go. A
    /// pending state that does not even read keeps the old view, with the reason as its error.
    fn refresh(&mut self) -> Result<(), ApiError> {
        let pending = self.session.pending_layers()?;
        match View::open(&self.stage, &pending) {
            Ok(v) => self.view = v,
            Err(e) => self.view.fail(e.to_string()),
        }
        Ok(())
    }

    pub fn scene(&mut self) -> Result<Value, ApiError> {
        let session = &self.session;
        let mut scene = self
            .view
            .scene_json(&|p| session.edited().contains_key(p))?;
        scene["status"] = self.status();
        scene["warnings"] = json!(self.view.warnings());
        Ok(scene)
    }

    pub fn frame(&mut self, time: f64) -> Result<Rc<Vec<u8>>, ApiError> {
        if !time.is_finite() {
            return Err(ApiError::new(400, "t: expected a finite time code"));
        }
        Ok(self.view.frame(time)?)
    }

    pub fn apply(&mut self, op: Op) -> Result<Value, ApiError> {
        let result = ops::apply(&mut self.session, &op)?;
        self.ops.truncate(self.cursor);
        self.texts.truncate(self.cursor + 1);
        self.ops.push(op);
        self.texts.push(self.session.layer_text()?);
        self.cursor += 1;
        self.refresh()?;
        Ok(result)
    }

    pub fn undo(&mut self) -> Result<(), ApiError> {
        if self.cursor == 0 {
            return Err(ApiError::new(409, "nothing to undo"));
        }
        let mut session = open_session(&self.stage, self.layer.as_deref())?;
        for op in &self.ops[..self.cursor - 1] {
            ops::apply(&mut session, op)?;
        }
        if session.layer_text()? != self.texts[self.cursor - 1] {
            // Replay is deterministic; a difference means the files changed under us.
            return Err(ApiError::new(
                409,
                format!(
                    "{}: changed on disk; undo cannot rebuild the earlier state",
                    self.stage.display()
                ),
            ));
        }
        self.session = session;
        self.cursor -= 1;
        self.refresh()
    }

    pub fn redo(&mut self) -> Result<(), ApiError> {
        let Some(op) = self.ops.get(self.cursor).cloned() else {
            return Err(ApiError::new(409, "nothing to redo"));
        };
        ops::apply(&mut self.session, &op)?;
        self.cursor += 1;
        if self.session.layer_text()? != self.texts[self.cursor] {
            return Err(ApiError::new(
                500,
                "redo did not reproduce the edit (a bug: please report)",
            ));
        }
        self.refresh()
    }

    /// The pending edit as `curvenet diff` reports it: the layer as opened against the layer now.
    pub fn diff(&self) -> Result<Value, ApiError> {
        let dir = tempfile::tempdir().map_err(|e| ApiError::new(500, e))?;
        let (old, new) = (
            dir.path().join("opened.usda"),
            dir.path().join("edited.usda"),
        );
        let write = |p: &Path, t: &str| std::fs::write(p, t).map_err(|e| ApiError::new(500, e));
        // A layer new to this session starts empty: diff against an empty layer.
        let opened = if self.texts[0].trim().is_empty() {
            "#usda 1.0\n"
        } else {
            &self.texts[0]
        };
        write(&old, opened)?;
        write(&new, &self.texts[self.cursor])?;
        let changes = curvenet_diff::diff(&old, &new)?;
        let text = self.session.pending_diff()?;
        Ok(json!({"changes": changes, "text": text}))
    }

    /// `curvenet check` on the stage as saving would leave it.
    pub fn check(&self) -> Result<Value, ApiError> {
        let pending = self.session.pending_layers()?;
        let report = curvenet_check::check_with_overrides(&self.stage, &pending)?;
        Ok(json!({"report": report, "lines": report.lines(), "pendingEdits": self.dirty()}))
    }

    /// Saves the edit layer atomically unless a file it writes changed on disk since it was read;
    /// then starts over from what was saved (a new baseline: the history is cleared).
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
        let session = open_session(&self.stage, self.layer.as_deref())?;
        self.view = View::open(&self.stage, &session.pending_layers()?)?;
        self.texts = vec![session.layer_text()?];
        self.session = session;
        self.ops.clear();
        self.cursor = 0;
        self.watch();
        Ok(json!({"written": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>()}))
    }
}

fn open_session(stage: &Path, layer: Option<&Path>) -> Result<Session, Refused> {
    Ok(Session::open(stage, layer)?)
}
