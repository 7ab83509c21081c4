//! Names a rigger would otherwise type: where a new curvenet on a mesh goes and how it deforms
//! by default ([`Session::new_curvenet`]), and the joints a curvenet's knots bind to
//! ([`Session::joint_names`]) with a search over them as a search box shows it
//! ([`Session::search_joints`]: [`curvenet_author::search_joints`] and
//! [`curvenet_author::resolve_joint`], the rule binding names joints by). The editor's create and
//! bind panels ask these, and Python's `EditSession.new_curvenet` / `find_joints`.

use crate::session::{EditError, Session};
use curvenet_author::AuthorError;
use serde_json::{json, Value};

/// The name a new curvenet gets, numbered from 1: `Curvenet1`, `Curvenet2`, ...
pub const NEW_CURVENET_STEM: &str = "Curvenet";

/// What a new curvenet on a mesh defaults to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NewCurvenet {
    pub mesh: String,
    /// `<parent>/Curvenet<N>` for the first `N` no prim on the stage, and no curvenet this
    /// session made, uses.
    pub path: String,
    /// Where it goes: the mesh's nearest SkelRoot, else the mesh's parent. Under the SkelRoot,
    /// UsdSkel skins the curvenet's bound knots as it skins the mesh (elsewhere it would not).
    pub parent: String,
    /// The mesh's nearest SkelRoot, if it has one.
    pub skel_root: Option<String>,
    /// The skeleton that skins the mesh, if it is skinned.
    pub skeleton: Option<String>,
    /// `preceding` on a skinned mesh (the profile deformer then works from the skinned surface,
    /// layered on the skin rig), else `projection` (the schema's fallback: the pose it is drawn
    /// in).
    pub rest_pose: &'static str,
}

impl NewCurvenet {
    /// `{"mesh", "path", "parent", "skelRoot", "skeleton", "restPose"}`.
    pub fn to_json(&self) -> Value {
        json!({
            "mesh": self.mesh,
            "path": self.path,
            "parent": self.parent,
            "skelRoot": self.skel_root,
            "skeleton": self.skeleton,
            "restPose": self.rest_pose,
        })
    }
}

/// What a joint search finds ([`Session::search_joints`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointSearch {
    /// Full joint paths, best first ([`curvenet_author::search_joints`]).
    pub matches: Vec<String>,
    /// The full path binding the query takes, or why it would be refused (unknown, with the
    /// names it looks like, or ambiguous, with its candidates): [`curvenet_author::resolve_joint`].
    pub resolved: Result<String, AuthorError>,
}

impl Session {
    /// Where a new curvenet on `mesh` goes and its rest pose ([`NewCurvenet`]).
    pub fn new_curvenet(&self, mesh: &str) -> Result<NewCurvenet, EditError> {
        let scene = self.scene();
        let m = scene
            .meshes
            .iter()
            .find(|m| m.path == mesh)
            .ok_or_else(|| self.err(format!("{mesh}: no such mesh on the stage")))?;
        let skeleton = m
            .binding
            .as_ref()
            .map(|b| scene.skeletons[b.skeleton].path.clone());
        // In path order, so the nearest (the deepest) comes last.
        let skel_root = self.reader.skel_roots_above([mesh]).pop();
        let parent = match &skel_root {
            Some(root) => root.clone(),
            None => match mesh.rsplit_once('/') {
                Some(("", _)) | None => "/".to_string(),
                Some((parent, _)) => parent.to_string(),
            },
        };
        Ok(NewCurvenet {
            mesh: mesh.to_string(),
            path: self.free_prim_path(&parent, NEW_CURVENET_STEM),
            parent,
            rest_pose: if skeleton.is_some() {
                "preceding"
            } else {
                "projection"
            },
            skel_root,
            skeleton,
        })
    }

    /// `<parent>/<stem><N>` for the first `N` from 1 that no prim on the stage uses (a `def` or
    /// only `over`s) and no curvenet stored in this session does.
    pub fn free_prim_path(&self, parent: &str, stem: &str) -> String {
        let base = parent.trim_end_matches('/');
        (1u64..)
            .map(|n| format!("{base}/{stem}{n}"))
            .find(|p| !self.edited().contains_key(p) && !self.reader.has_prim(p))
            .unwrap_or_default()
    }

    /// A search for `query` among `curvenet`'s joints, as a search box shows it
    /// ([`JointSearch`]).
    pub fn search_joints(&self, curvenet: &str, query: &str) -> Result<JointSearch, EditError> {
        let joints = self.joint_names(curvenet)?;
        let matches = curvenet_author::search_joints(&joints, query)
            .into_iter()
            .map(|i| joints[i].clone())
            .collect();
        let resolved = curvenet_author::resolve_joint(&joints, query).map(|i| joints[i].clone());
        Ok(JointSearch { matches, resolved })
    }

    /// The joints `curvenet`'s knots bind to (UsdSkel joint paths, in the skeleton's order): its
    /// skeleton's, else its mesh's; as this session has the curvenet.
    pub fn joint_names(&self, curvenet: &str) -> Result<Vec<String>, EditError> {
        if let Some(l) = self.edited().get(curvenet) {
            return Ok(l.net.influences().joints.clone());
        }
        if self.is_deleted(curvenet) {
            return Err(self.err(format!("{curvenet}: deleted in this session")));
        }
        let scene = self.scene();
        let c = scene
            .curvenets
            .iter()
            .find(|c| c.path == curvenet)
            .ok_or_else(|| self.err(format!("{curvenet}: no such curvenet on the stage")))?;
        let mesh_skeleton = || {
            let mesh = c.surface.as_deref()?;
            let m = scene.meshes.iter().find(|m| m.path == mesh)?;
            m.binding.as_ref().map(|b| b.skeleton)
        };
        let skeleton = c
            .binding
            .as_ref()
            .map(|b| b.skeleton)
            .or_else(mesh_skeleton);
        Ok(skeleton
            .map(|s| scene.skeletons[s].skeleton.joints.clone())
            .unwrap_or_default())
    }
}
