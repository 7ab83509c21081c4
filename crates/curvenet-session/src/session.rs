use crate::stage_file;
use curvenet_author::{AuthorError, BoundCurvenet, PointInfluences};
use curvenet_geom::{Scheme, SubdivMesh, Surface};
use curvenet_model::{Basis, Influences, Param, ParamValue, Scene};
use curvenet_usd::rig::{BindingSpec, CurvenetSpec, RigLayer};
use curvenet_usd::tokens::{self, UsdToken};
use curvenet_usd::{StageReader, UsdError};
use glam::{DMat4, Vec3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An edit that could not be made. Nothing has been written when one is returned.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    #[error("{0}")]
    Usd(#[from] UsdError),
    // The author error is part of this message, not a separate cause, so reports print it once.
    #[error("{file}: {curvenet}: {error}")]
    Author {
        file: PathBuf,
        curvenet: String,
        error: AuthorError,
    },
    #[error("{file}: {message}")]
    Other { file: PathBuf, message: String },
}

/// A curvenet ready for editing, with the surface it is drawn on.
#[derive(Clone)]
pub struct Loaded {
    pub path: String,
    pub net: BoundCurvenet,
    /// The mesh, in the curvenet prim's local space. Shared: no edit changes it, and a copy of
    /// a 50k-point surface (its BVH included) per edit and per undo snapshot would cost more
    /// than the edit.
    pub surface: Arc<Surface>,
    pub mesh: String,
    /// The skeleton the knots bind to: the curvenet's own, else its mesh's.
    pub skeleton: Option<String>,
    /// World space to the curvenet prim's local space.
    pub world_to_local: DMat4,
    /// Whether the curvenet already exists on the stage.
    pub exists: bool,
    /// A deformer method to author (`profile` | `wire`); `None` leaves it as it is.
    pub deformer: Option<String>,
    /// A rest pose to author (`projection` | `preceding`); `None` leaves it as it is.
    pub rest_pose: Option<String>,
    /// Settings to author ([`crate::Op::Set`]), by parameter.
    pub settings: BTreeMap<Param, ParamValue>,
    was_bound: bool,
}

impl Loaded {
    /// A world-space position in the curvenet's local space.
    pub fn to_local(&self, p: Vec3) -> Vec3 {
        self.world_to_local.transform_point3(p.as_dvec3()).as_vec3()
    }

    /// A world-space direction (an offset, a plane normal) in the curvenet's local space.
    pub fn vector_to_local(&self, v: Vec3) -> Vec3 {
        self.world_to_local
            .transform_vector3(v.as_dvec3())
            .as_vec3()
    }

    pub fn author_error(&self, file: &Path, source: AuthorError) -> EditError {
        EditError::Author {
            file: file.to_path_buf(),
            curvenet: self.path.clone(),
            error: source,
        }
    }
}

/// The skin of a curvenet's mesh, for binding its knots by it.
pub struct SkinSource {
    /// The mesh's polygons in the curvenet's local space, when the curvenet's own surface is a
    /// limit surface rather than those polygons.
    pub cage: Option<Surface>,
    /// The mesh's joint influences, in the skeleton's joint order.
    pub influences: Influences,
}

pub struct Session {
    stage: PathBuf,
    pub(crate) reader: StageReader,
    scene: Scene,
    pub(crate) layer: RigLayer,
    /// The root layer saving sublayers new layers into, and the stage readers of the pending
    /// edit open ([`Session::edit_stage`]): the stage as opened, or the stage file beside the
    /// edit layer when the stage's root is not ours to rewrite ([`crate::stage_file`]).
    root: PathBuf,
    /// The stage file's header (the asset sublayered, its stage metadata) while it is still to
    /// be written; `None` once it exists, or when the root is the stage's own.
    new_stage: Option<curvenet_usd::layer::LayerHeader>,
    /// The edit layer is not in the root's layer stack yet: sublayer it into the root on save
    /// (the asset path relative to the root).
    sublayer_into_root: Option<String>,
    /// The edit layer's text when the session opened, for dry-run diffs.
    original_text: String,
    /// Things the user should hear about (`FILE: PRIM: message`), for the caller to print.
    warnings: Vec<String>,
    /// The curvenets stored in this session, as stored: the stage as opened does not show them,
    /// and a later [`Session::load`] must continue from the edit.
    pub(crate) edited: BTreeMap<String, Loaded>,
    /// Curvenets deleted in this session, which the stage as opened still shows.
    pub(crate) deleted: BTreeSet<String>,
    /// The root layer's text with the edit layer sublayered, made once: no edit changes it,
    /// and a root holding a character's meshes is megabytes of text.
    pub(crate) pending_root: std::cell::OnceCell<String>,
    /// The animation layer adjustments are keyed in, if the session was given one.
    pub(crate) anim: Option<crate::anim::AnimEdit>,
    /// Whether a rig operation was applied: with an animation layer, saving writes the rig
    /// layer only then.
    pub(crate) rig_edited: bool,
    /// Layers read from this text instead of their files ([`Session::open_with_overrides`]).
    overrides: Vec<(PathBuf, String)>,
}

impl Session {
    /// Opens `stage` and the layer edits go to: `layer`, or the stage's root layer.
    pub fn open(stage: &Path, layer: Option<&Path>) -> Result<Session, EditError> {
        Session::open_with_overrides(stage, layer, &[])
    }

    /// [`Session::open`] with the layers in `overrides` (file path, usda text) read from that
    /// text instead of their files, the edit layer and the animation layer included: an editor
    /// that saved can rebuild the session it started from (its undo replays from there).
    pub fn open_with_overrides(
        stage: &Path,
        layer: Option<&Path>,
        overrides: &[(PathBuf, String)],
    ) -> Result<Session, EditError> {
        let target = layer
            .map(Path::to_path_buf)
            .unwrap_or_else(|| stage.to_path_buf());
        if layer.is_none() && crate::stage_file::is_package(stage) {
            return Err(EditError::Other {
                file: stage.to_path_buf(),
                message: NO_LAYER_FOR_PACKAGE.to_string(),
            });
        }
        let mut reader = StageReader::open_with_overrides(stage, overrides)?;
        let mut root = stage.to_path_buf();
        let mut new_stage = None;
        if !layer_in_stack(&reader, &target) && !rewritable(stage, overrides) {
            let file = crate::stage_file::stage_file_for(&target);
            match crate::stage_file::existing(&file, stage, overrides)? {
                // An earlier session's stage file: continue through it.
                true => reader = StageReader::open_with_overrides(&file, overrides)?,
                false => new_stage = Some(crate::stage_file::header(&reader, stage, &file)?),
            }
            root = file;
        }
        let scene = reader.read_scene()?;
        let sublayer_into_root = sublayer_entry(&reader, &root, &target);
        let mut layer = RigLayer::open_or_create(&target)?;
        let original_text = match overridden(overrides, &target) {
            Some(text) => {
                layer.restore(text)?;
                text.to_string()
            }
            None if layer.was_created() => String::new(),
            None => layer.to_text()?,
        };
        Ok(Session {
            original_text,
            stage: stage.to_path_buf(),
            reader,
            scene,
            layer,
            root,
            new_stage,
            sublayer_into_root,
            warnings: Vec::new(),
            edited: BTreeMap::new(),
            deleted: BTreeSet::new(),
            pending_root: std::cell::OnceCell::new(),
            anim: None,
            rig_edited: false,
            overrides: overrides.to_vec(),
        })
    }

    /// The text `path` is read from instead of its file, if the session was opened so.
    pub(crate) fn overridden(&self, path: &Path) -> Option<&str> {
        overridden(&self.overrides, path)
    }

    /// Takes `rig` (and `anim`) as the edit layer's (and the animation layer's) text on disk,
    /// for [`Session::pending_diff`]: after an editor saved, a session rebuilt from the files as
    /// they were before shows what a new save would change.
    pub fn rebase(&mut self, rig: &str, anim: Option<&str>) {
        self.original_text = rig.to_string();
        if let (Some(a), Some(text)) = (self.anim.as_mut(), anim) {
            a.original_text = text.to_string();
        }
    }

    /// How the stage's root layer would name `target` as a sublayer, when it is not in the
    /// layer stack yet.
    pub(crate) fn sublayer_entry(&self, target: &Path) -> Option<String> {
        sublayer_entry(&self.reader, &self.root, target)
    }

    /// The stage the edit composes on: the stage as opened, or — when its root layer is a
    /// package or a binary crate file, which saving never rewrites — the stage file beside the
    /// edit layer that saving writes to sublayer the new layers over it
    /// ([`crate::stage_file`]). Readers of the pending edit open this one with
    /// [`Session::pending_layers`]; after saving it is the file to open.
    pub fn edit_stage(&self) -> &Path {
        &self.root
    }

    /// Whether saving writes the stage file [`Session::edit_stage`] new (it does not exist yet).
    pub fn writes_new_stage(&self) -> bool {
        self.new_stage.is_some()
    }

    /// Gives `layer` (new to the stage, as an animation layer may be) a root to be sublayered
    /// into when the session's root is a package or binary crate file that saving must not
    /// rewrite: the stage file beside `layer` — an earlier session's, continued through, or a
    /// new one.
    pub(crate) fn plan_root_for(&mut self, layer: &Path) -> Result<(), EditError> {
        if self.new_stage.is_some()
            || layer_in_stack(&self.reader, layer)
            || rewritable(&self.root, &self.overrides)
        {
            return Ok(());
        }
        let file = stage_file::stage_file_for(layer);
        if stage_file::existing(&file, &self.stage, &self.overrides)? {
            self.reader = StageReader::open_with_overrides(&file, &self.overrides)?;
            self.scene = self.reader.read_scene()?;
            self.sublayer_into_root = sublayer_entry(&self.reader, &file, self.layer.path());
        } else {
            self.new_stage = Some(stage_file::header(&self.reader, &self.stage, &file)?);
        }
        self.root = file;
        self.pending_root = std::cell::OnceCell::new();
        Ok(())
    }

    /// The warnings gathered so far (each once), leaving none.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    pub fn stage_path(&self) -> &Path {
        &self.stage
    }

    /// Whether rig edits would go into the stage's own root when that root is an asset as it
    /// was handed over (a binary crate file), which is never rewritten.
    pub(crate) fn edits_would_rewrite_the_asset(&self) -> bool {
        same_file(self.layer.path(), &self.stage) && !rewritable(&self.stage, &self.overrides)
    }

    pub fn layer_path(&self) -> &Path {
        self.layer.path()
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub(crate) fn err(&self, message: impl std::fmt::Display) -> EditError {
        EditError::Other {
            file: self.stage.clone(),
            message: message.to_string(),
        }
    }

    fn author_err(&self, curvenet: &str, error: AuthorError) -> EditError {
        EditError::Author {
            file: self.stage.clone(),
            curvenet: curvenet.to_string(),
            error,
        }
    }

    fn world_to_local(&mut self, prim: &str) -> Result<DMat4, EditError> {
        // A curvenet not yet defined (or deleted in this session) sits under its parent's
        // transform.
        let exists =
            !self.deleted.contains(prim) && self.scene.curvenets.iter().any(|c| c.path == prim);
        let owner = if exists {
            prim.to_string()
        } else {
            match prim.rsplit_once('/') {
                Some(("", _)) | None => return Ok(DMat4::IDENTITY),
                Some((parent, _)) => parent.to_string(),
            }
        };
        let start = self.scene.time.start;
        Ok(self.reader.local_to_world(&owner, start)?.inverse())
    }

    /// Refuses a curvenet whose knots are (or, on a skinned mesh, will be) bound to joints in a
    /// place where UsdSkel would not skin it: renderers running UsdSkel would leave it at rest.
    fn check_placement(&self, curvenet: &str, mesh: &str) -> Result<(), EditError> {
        let Some(reason) = self.reader.unskinnable_place(curvenet) else {
            return Ok(());
        };
        let root = self
            .scene
            .meshes
            .iter()
            .find(|m| m.path == mesh)
            .and_then(|_| {
                let mut at = mesh;
                while let Some((parent, _)) = at.rsplit_once('/') {
                    if self.reader.unskinnable_place(parent).is_some() {
                        break;
                    }
                    at = parent;
                }
                (at != mesh).then(|| at.to_string())
            });
        let hint = match root {
            Some(root) => format!("; create it under {root}, as {mesh} is"),
            None => String::new(),
        };
        Err(self.err(format!(
            "{curvenet}: UsdSkel would not skin a curvenet here: {reason}{hint}"
        )))
    }

    /// The skeleton (index into the scene's) that skins `mesh`, if any.
    fn mesh_skeleton(&self, mesh: &str) -> Option<usize> {
        self.scene
            .meshes
            .iter()
            .find(|m| m.path == mesh)
            .and_then(|m| m.binding.as_ref())
            .map(|b| b.skeleton)
    }

    /// The surface of `mesh` expressed in the local space of prim `curvenet`: its limit surface
    /// when its `subdivisionScheme` subdivides (what renderers show), else its polygons. A build
    /// without OpenSubdiv uses the polygons and says so once in [`Session::take_warnings`].
    fn surface(&mut self, mesh: &str, curvenet: &str) -> Result<(Surface, DMat4), EditError> {
        let (sub, world_to_local) = self.mesh_in(mesh, curvenet)?;
        let (surface, warning) = curvenet_subdiv::authoring_surface(&sub)
            .map_err(|e| self.err(format!("{mesh}: {e}")))?;
        if let Some(w) = warning {
            let w = format!("{}: {mesh}: {w}", self.stage.display());
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
        Ok((surface, world_to_local))
    }

    /// `mesh` at the stage's start, carried into the local space of prim `curvenet`, and the
    /// world-to-local transform that did it.
    fn mesh_in(&mut self, mesh: &str, curvenet: &str) -> Result<(SubdivMesh, DMat4), EditError> {
        let prim = self
            .scene
            .meshes
            .iter()
            .find(|m| m.path == mesh)
            .ok_or_else(|| self.err(format!("{mesh}: no such mesh on the stage")))?;
        let mut sub = prim.subdiv_mesh();
        let start = self.scene.time.start;
        let to_world = self.reader.local_to_world(mesh, start)?;
        let world_to_local = self.world_to_local(curvenet)?;
        let xf = world_to_local * to_world;
        for p in &mut sub.mesh.points {
            *p = xf.transform_point3(p.as_dvec3()).as_vec3();
        }
        Ok((sub, world_to_local))
    }

    /// The skin of `loaded`'s mesh, when UsdSkel skins that mesh with the skeleton the
    /// curvenet's knots bind to: what binding by the skin reads.
    pub(crate) fn skin_source(&mut self, loaded: &Loaded) -> Result<Option<SkinSource>, EditError> {
        let Some(mesh) = self.scene.meshes.iter().find(|m| m.path == loaded.mesh) else {
            return Ok(None);
        };
        let Some(binding) = &mesh.binding else {
            return Ok(None);
        };
        let skeleton = &self.scene.skeletons[binding.skeleton].path;
        if loaded.skeleton.as_deref() != Some(skeleton.as_str()) {
            return Ok(None);
        }
        let influences = binding.influences.clone();
        // The influences live on the polygons' vertices; a subdividing mesh's authoring surface
        // is its limit surface, with other vertices, so the polygons are built apart.
        let cage = match mesh.subdivision {
            Scheme::None => None,
            _ => {
                let (sub, _) = self.mesh_in(&loaded.mesh, &loaded.path)?;
                Some(
                    Surface::new(&sub.mesh)
                        .map_err(|e| self.err(format!("{}: {e}", loaded.mesh)))?,
                )
            }
        };
        Ok(Some(SkinSource { cage, influences }))
    }

    /// Loads an existing curvenet for editing: as this session last stored it, else as the
    /// stage composes it.
    pub fn load(&mut self, curvenet: &str) -> Result<Loaded, EditError> {
        if let Some(l) = self.edited.get(curvenet) {
            return Ok(l.clone());
        }
        self.load_from_stage(curvenet)
    }

    /// [`BoundCurvenet::merge_radii`] of `curvenet` as this session has it, with the options the
    /// CLI's `draw` uses; radii in the curvenet prim's local space.
    pub fn merge_radii(&mut self, curvenet: &str) -> Result<Vec<(u32, f32)>, EditError> {
        let (loaded, was_edited) = self.take_edited(curvenet)?;
        let radii = loaded
            .net
            .merge_radii(&loaded.surface, &curvenet_author::Options::default())
            .map_err(|e| loaded.author_error(self.stage_path(), e));
        if was_edited {
            self.put_back(loaded);
        }
        radii
    }

    /// The curvenets stored in this session, by path, as stored.
    pub fn edited(&self) -> &BTreeMap<String, Loaded> {
        &self.edited
    }

    /// Whether `curvenet` was deleted in this session (the stage as opened still has it).
    pub fn is_deleted(&self, curvenet: &str) -> bool {
        self.deleted.contains(curvenet)
    }

    /// The curvenet to edit, and whether it came from this session's edits; [`Session::apply`]
    /// moves it out rather than copying its surface.
    pub(crate) fn take_edited(&mut self, curvenet: &str) -> Result<(Loaded, bool), EditError> {
        match self.edited.remove(curvenet) {
            Some(l) => Ok((l, true)),
            None => Ok((self.load_from_stage(curvenet)?, false)),
        }
    }

    /// Returns a curvenet [`Session::take_edited`] took, unchanged.
    pub(crate) fn put_back(&mut self, loaded: Loaded) {
        self.edited.insert(loaded.path.clone(), loaded);
    }

    fn load_from_stage(&mut self, curvenet: &str) -> Result<Loaded, EditError> {
        if self.deleted.contains(curvenet) {
            return Err(self.err(format!(
                "{curvenet}: deleted in this session (save and reopen to edit it again)"
            )));
        }
        let c = self
            .scene
            .curvenets
            .iter()
            .find(|c| c.path == curvenet)
            .cloned()
            .ok_or_else(|| self.err(format!("{curvenet}: no such curvenet on the stage")))?;
        let mesh = c
            .surface
            .clone()
            .ok_or_else(|| self.err(format!("{curvenet}.{}: names no mesh", tokens::SURFACE)))?;
        let (surface, world_to_local) = self.surface(&mesh, curvenet)?;
        let skel_index = c
            .binding
            .as_ref()
            .map(|b| b.skeleton)
            .or_else(|| self.mesh_skeleton(&mesh));
        let joints = skel_index
            .map(|s| self.scene.skeletons[s].skeleton.joints.clone())
            .unwrap_or_default();
        let n = c.curvenet.points.len();
        let bindings = match &c.binding {
            Some(b) => {
                let (idx, w) = b.influences.arrays();
                let idx: Vec<i32> = idx.iter().map(|&i| i as i32).collect();
                PointInfluences::from_primvars(
                    joints,
                    &idx,
                    w,
                    b.influences.per_point(),
                    b.influences.is_rigid(),
                    n,
                )
                .map_err(|e| self.author_err(curvenet, e))?
            }
            None => PointInfluences::unbound(joints, n),
        };
        let widths = self.widths(curvenet, n)?;
        let net = BoundCurvenet::from_parts(c.curvenet.clone(), bindings, widths)
            .map_err(|e| self.author_err(curvenet, e))?;
        Ok(Loaded {
            path: curvenet.to_string(),
            net,
            surface: Arc::new(surface),
            mesh,
            skeleton: skel_index.map(|s| self.scene.skeletons[s].path.clone()),
            world_to_local,
            exists: true,
            deformer: None,
            rest_pose: None,
            settings: BTreeMap::new(),
            was_bound: c.binding.is_some(),
        })
    }

    fn widths(&self, curvenet: &str, n: usize) -> Result<Vec<f32>, EditError> {
        let w = self
            .reader
            .float_array(curvenet, tokens::WIDTHS)?
            .unwrap_or_default();
        // Missing or stale display sizes are recomputed by the operations that need them.
        Ok(if w.len() == n { w } else { vec![0.0; n] })
    }

    /// Starts a new, empty curvenet on `mesh` (not yet written: [`Session::store`] does that).
    pub fn create(
        &mut self,
        curvenet: &str,
        mesh: &str,
        basis: Basis,
    ) -> Result<Loaded, EditError> {
        // One deleted in this session may be made anew, unless another layer still defines it:
        // the stage as saving would leave it answers for that one.
        let deleted = self.deleted.contains(curvenet);
        let stored = self.edited.contains_key(curvenet);
        if stored || (!deleted && self.scene.curvenets.iter().any(|c| c.path == curvenet)) {
            return Err(self.err(format!("{curvenet}: a curvenet already exists there")));
        }
        let defined = match deleted {
            true => StageReader::open_with_overrides(&self.root, &self.pending_layers()?)?
                .is_defined(curvenet),
            false => self.reader.is_defined(curvenet),
        };
        if defined {
            return Err(self.err(format!("{curvenet}: a prim already exists there")));
        }
        let (surface, world_to_local) = self.surface(mesh, curvenet)?;
        let skel = self.mesh_skeleton(mesh);
        if skel.is_some() {
            self.check_placement(curvenet, mesh)?;
        }
        let joints = skel
            .map(|s| self.scene.skeletons[s].skeleton.joints.clone())
            .unwrap_or_default();
        let net = BoundCurvenet::new(basis, joints).map_err(|e| self.author_err(curvenet, e))?;
        Ok(Loaded {
            path: curvenet.to_string(),
            net,
            surface: Arc::new(surface),
            mesh: mesh.to_string(),
            skeleton: skel.map(|s| self.scene.skeletons[s].path.clone()),
            world_to_local,
            exists: false,
            deformer: None,
            rest_pose: None,
            settings: BTreeMap::new(),
            was_bound: false,
        })
    }

    /// Authors `loaded` into the edit layer (in memory; [`Session::save`] writes it); later
    /// loads in this session return it.
    pub fn store(&mut self, loaded: &Loaded) -> Result<(), EditError> {
        self.author(loaded)?;
        self.remember(loaded.clone());
        Ok(())
    }

    /// [`Session::store`] without the copy.
    pub(crate) fn store_owned(&mut self, loaded: Loaded) -> Result<(), EditError> {
        self.author(&loaded)?;
        self.remember(loaded);
        Ok(())
    }

    fn remember(&mut self, mut loaded: Loaded) {
        // What is authored now is what the next store starts from, as a reload would see it.
        loaded.was_bound |= loaded
            .net
            .influences()
            .per_point
            .iter()
            .any(|i| !i.is_empty());
        self.deleted.remove(&loaded.path);
        self.edited.insert(loaded.path.clone(), loaded);
    }

    fn author(&mut self, loaded: &Loaded) -> Result<(), EditError> {
        let net = &loaded.net;
        let c = net.curvenet();
        let bindings = net.influences();
        let bound = bindings.per_point.iter().any(|i| !i.is_empty());
        let binding = if bound {
            let skeleton = loaded.skeleton.clone().ok_or_else(|| {
                self.err(format!(
                    "{}: knots are bound but no skeleton is known",
                    loaded.path
                ))
            })?;
            self.check_placement(&loaded.path, &loaded.mesh)?;
            let start = self.scene.time.start;
            let skel_to_world = self.reader.local_to_world(&skeleton, start)?;
            let packed = bindings.to_packed();
            let (indices, weights) = packed.arrays();
            Some(Some(BindingSpec {
                geom_bind: skel_to_world.inverse() * loaded.world_to_local.inverse(),
                skeleton,
                joints: bindings.joints.clone(),
                element_size: packed.per_point(),
                indices: indices.iter().map(|&j| j as i32).collect(),
                weights: weights.to_vec(),
            }))
        } else if loaded.was_bound {
            Some(None)
        } else {
            None
        };
        let spec = CurvenetSpec {
            points: Some(c.points.clone()),
            spline_indices: Some(
                c.splines
                    .iter()
                    .flat_map(|s| s.iter().map(|&i| i as i32))
                    .collect(),
            ),
            widths: Some(net.widths().to_vec()),
            basis: (!loaded.exists).then(|| c.basis.token().to_string()),
            surface: (!loaded.exists).then(|| loaded.mesh.clone()),
            deformer: loaded.deformer.clone(),
            rest_pose: loaded.rest_pose.clone(),
            binding,
            settings: loaded
                .settings
                .iter()
                .map(|(p, v)| (*p, v.clone()))
                .collect(),
        };
        self.layer
            .write_curvenet(&loaded.path, &spec, !loaded.exists)?;
        Ok(())
    }

    /// Removes a curvenet's spec from the edit layer. Errors if the curvenet is defined in
    /// another layer (deleting it there is that layer's business).
    pub fn delete(&mut self, curvenet: &str) -> Result<bool, EditError> {
        let removed = self.layer.remove_prim(curvenet)?;
        if removed {
            self.edited.remove(curvenet);
            self.deleted.insert(curvenet.to_string());
        }
        Ok(removed)
    }

    /// The layers as saving would write them, for reading the pending edit without writing it
    /// (`StageReader::open_with_overrides` on [`Session::edit_stage`]): the edit layer, and the
    /// root layer when the edit layer is new to it (the stage's own root, or the stage file
    /// saving writes beside the edit layer). Each as (file path, usda text).
    pub fn pending_layers(&self) -> Result<Vec<(PathBuf, String)>, EditError> {
        let mut layers = vec![(self.layer.path().to_path_buf(), self.layer.to_text()?)];
        if let Some(a) = &self.anim {
            layers.push((a.layer.path().to_path_buf(), a.layer.to_text()?));
        }
        // Both new layers are read as sublayered, whether or not they were edited yet: an
        // unedited one adds nothing to the stage.
        let anim_sub = self
            .anim
            .as_ref()
            .and_then(|a| a.sublayer_into_root.as_ref());
        let subs: Vec<&String> = self.sublayer_into_root.iter().chain(anim_sub).collect();
        if !subs.is_empty() {
            let text = match self.pending_root.get() {
                Some(t) => t.clone(),
                None => {
                    let (root, _) =
                        stage_file::root_with(&self.root, self.new_stage.as_ref(), &subs)?;
                    let text = root.to_text()?;
                    let _ = self.pending_root.set(text.clone());
                    text
                }
            };
            layers.push((self.root.clone(), text));
        }
        Ok(layers)
    }

    /// The edit layer as text.
    pub fn layer_text(&self) -> Result<String, EditError> {
        Ok(self.layer.to_text()?)
    }

    /// What saving would change in the edit layer (and the animation layer), as a unified
    /// diff of their text.
    pub fn pending_diff(&self) -> Result<String, EditError> {
        let mut out = text_diff(
            &self.original_text,
            &self.layer.to_text()?,
            self.layer.path(),
        );
        // A new animation layer nothing was keyed in is not written, so it is no change.
        if let Some(a) = self.anim.as_ref().filter(|a| a.unsaved()) {
            out += &text_diff(&a.original_text, &a.layer.to_text()?, a.layer.path());
        }
        Ok(out)
    }

    /// Writes the edit layer (atomically) and, if it is new to the stage, sublayers it into the
    /// root layer — the stage's own when it is a text layer, else the stage file beside the edit
    /// layer, written new ([`Session::edit_stage`]); the same for the animation layer once
    /// something was keyed in it. With an animation layer, the rig layer is written only if a
    /// rig operation was applied. A package or binary crate root is never written.
    pub fn save(&mut self) -> Result<Vec<PathBuf>, EditError> {
        // With an animation layer, a session that only keyed leaves the rig layer's file alone
        // (unless it differs from the file, as after an editor's undo past a save).
        let rig_differs =
            !self.original_text.is_empty() && self.layer.to_text()? != self.original_text;
        let save_rig = self.rig_edited || self.anim.is_none() || rig_differs;
        let save_anim = self.anim.as_ref().is_some_and(|a| a.unsaved());
        let rig_sub = self.sublayer_into_root.as_ref().filter(|_| save_rig);
        let anim_sub = self
            .anim
            .as_ref()
            .and_then(|a| a.sublayer_into_root.as_ref())
            .filter(|_| save_anim);
        let subs: Vec<&String> = rig_sub.into_iter().chain(anim_sub).collect();
        // Before anything is written: a stage file to write new must still be new (another
        // writer's file of that name is not overwritten).
        if !subs.is_empty() && self.new_stage.is_some() && self.root.exists() {
            return Err(EditError::Other {
                file: self.root.clone(),
                message: format!(
                    "appeared since the session opened; not overwriting it (saving would write it to sublayer {} over {})",
                    self.layer.path().display(),
                    self.stage.display()
                ),
            });
        }
        let root = match subs.is_empty() {
            true => None,
            false => Some(stage_file::root_with(
                &self.root,
                self.new_stage.as_ref(),
                &subs,
            )?),
        };
        let mut written = Vec::new();
        if save_rig {
            self.layer.save()?;
            written.push(self.layer.path().to_path_buf());
        }
        if let Some(a) = self.anim.as_mut().filter(|_| save_anim) {
            a.layer.save()?;
            written.push(a.layer.path().to_path_buf());
        }
        if let Some((root, true)) = &root {
            root.save()?;
            written.push(self.root.clone());
            // The stage file exists now, a text layer later saves add to.
            self.new_stage = None;
        }
        if save_rig {
            self.sublayer_into_root = None;
        }
        if let Some(a) = self.anim.as_mut().filter(|_| save_anim) {
            a.sublayer_into_root = None;
        }
        Ok(written)
    }
}

fn text_diff(before: &str, after: &str, path: &Path) -> String {
    let name = path.display().to_string();
    similar::TextDiff::from_lines(before, after)
        .unified_diff()
        .context_radius(2)
        .header(&name, &name)
        .to_string()
}

/// The sublayer asset path by which the root layer `root` would name `target`, unless `target`
/// is in the layer stack `reader` composes already.
fn sublayer_entry(reader: &StageReader, root: &Path, target: &Path) -> Option<String> {
    if layer_in_stack(reader, target) {
        return None;
    }
    // The one relative-path policy of the USD edge, as bakes use for their sublayer.
    Some(stage_file::sublayer_path(target, root))
}

/// Whether saving may sublayer into the root layer at `root`: a text layer (one given as text
/// in `overrides` is), never a package or a binary crate file ([`crate::stage_file`]).
pub(crate) fn rewritable(root: &Path, overrides: &[(PathBuf, String)]) -> bool {
    overridden(overrides, root).is_some() || stage_file::rewritable_root(root)
}

/// The message for a package opened without a layer to edit: the package itself cannot be.
pub const NO_LAYER_FOR_PACKAGE: &str = "a .usdz package cannot be edited in place: name the layer edits go to (--layer rig.usda, or layer= in Python); saving writes it and a stage file beside it (rig.stage.usda) that sublayers it over the package";

/// The message for a binary crate file opened without a layer to edit.
pub const NO_LAYER_FOR_BINARY: &str = "a binary (crate) layer is an asset as it was handed over and is never rewritten: name the layer edits go to (--layer rig.usda, or layer= in Python); saving writes it and a stage file beside it (rig.stage.usda) that sublayers it over the asset";

/// Whether `a` and `b` name the same file (which need not exist yet).
fn overridden<'a>(overrides: &'a [(PathBuf, String)], path: &Path) -> Option<&'a str> {
    overrides
        .iter()
        .find(|(p, _)| same_file(p, path))
        .map(|(_, t)| t.as_str())
}

pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    let norm = |p: &Path| {
        std::fs::canonicalize(p).ok().or_else(|| {
            let parent = p.parent().filter(|d| !d.as_os_str().is_empty());
            let dir = std::fs::canonicalize(parent.unwrap_or(Path::new("."))).ok()?;
            Some(dir.join(p.file_name()?))
        })
    };
    norm(a).is_some_and(|x| norm(b).is_some_and(|y| x == y))
}

fn layer_in_stack(reader: &StageReader, target: &Path) -> bool {
    let Ok(target) = std::fs::canonicalize(target) else {
        return false;
    };
    reader
        .layer_stack()
        .iter()
        .any(|id| std::fs::canonicalize(id).is_ok_and(|p| p == target))
}
