//! The state of an edit, to return to it: an editor's undo and redo restore one rather than
//! replay the history from a new session.
//!
//! What an operation changes is the edit layer, the animation layer and what the session keeps
//! beside them (the curvenets it stored, the ones it deleted, the adjustment prims it made). What
//! a save changed — the baseline diffs are made against, the sublayers it added to the root — is
//! what is on disk now and stays: restoring a state from before a save shows it as unsaved.

use crate::session::{EditError, Loaded, Session};
use std::collections::{BTreeMap, BTreeSet};

/// One state of a session's edit ([`Session::snapshot`]).
#[derive(Clone)]
pub struct Snapshot {
    rig: String,
    anim: Option<AnimState>,
    edited: BTreeMap<String, Loaded>,
    deleted: BTreeSet<String>,
    rig_edited: bool,
}

#[derive(Clone)]
struct AnimState {
    text: String,
    edited: bool,
    made: BTreeMap<(String, u32), String>,
}

impl Snapshot {
    /// The edit layer's text in this state.
    pub fn rig_text(&self) -> &str {
        &self.rig
    }

    /// The animation layer's text in this state, when the session has one.
    pub fn anim_text(&self) -> Option<&str> {
        self.anim.as_ref().map(|a| a.text.as_str())
    }

    /// Whether the two states write the same layers, byte for byte.
    pub fn same_layers(&self, other: &Snapshot) -> bool {
        self.rig_text() == other.rig_text() && self.anim_text() == other.anim_text()
    }
}

impl Session {
    /// The edit as it stands: restoring it later ([`Session::restore`]) gives back these layer
    /// texts byte for byte, and later operations continue from it as from this state.
    pub fn snapshot(&self) -> Result<Snapshot, EditError> {
        let anim = match &self.anim {
            Some(a) => Some(AnimState {
                text: a.layer.to_text()?,
                edited: a.edited,
                made: a.made.clone(),
            }),
            None => None,
        };
        Ok(Snapshot {
            rig: self.layer.to_text()?,
            anim,
            // Cheap: the surfaces inside are shared.
            edited: self.edited.clone(),
            deleted: self.deleted.clone(),
            rig_edited: self.rig_edited,
        })
    }

    /// Returns to `snapshot`, taken of this session. Nothing is written.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), EditError> {
        let anim_matches = self.anim.is_some() == snapshot.anim.is_some();
        if !anim_matches {
            return Err(self.err(
                "internal: a snapshot of a session with another animation layer".to_string(),
            ));
        }
        self.layer.restore(&snapshot.rig)?;
        if let (Some(a), Some(state)) = (self.anim.as_mut(), &snapshot.anim) {
            a.layer.restore(&state.text)?;
            a.edited = state.edited;
            a.made = state.made.clone();
        }
        self.edited = snapshot.edited.clone();
        self.deleted = snapshot.deleted.clone();
        self.rig_edited = snapshot.rig_edited;
        Ok(())
    }
}
