use crate::binds::{BindCache, BindKey};
use crate::deformers::Bound;
use crate::pose::{apply_adjustment, knot_rotation, SkelPose};
use crate::EvalError;
use curvenet_geom::Aabb;
use curvenet_model::{AnimMap, DeformerMethod, Scene, SkelBinding};
use curvenet_usd::{tokens, StageReader, UsdError};
use glam::{DMat4, Vec3};
use std::path::Path;
use std::sync::Arc;

// What tools that show a rig ask of it besides frames (skinning alone, the profile frames).
pub(crate) mod inspect;
// The frame an animator's adjustment acts in, and world drags converted into it.
pub(crate) mod knot_frame;
// Blend shapes, then linear or dual-quaternion skinning.
mod skinning;
// Other point-based prims, and the prims UsdSkel moves as a whole.
mod rigid;

/// Which prim a set of deformed points belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Deformed {
    /// Index into [`Scene::meshes`].
    Mesh(usize),
    /// Index into [`Scene::curvenets`]: the posed control points.
    Curvenet(usize),
    /// Index into [`Scene::point_based`].
    PointBased(usize),
}

/// A prim UsdSkel moves as a whole, by its transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Moved {
    /// Index into [`Scene::meshes`]: a mesh bound rigidly that nothing else deforms.
    Mesh(usize),
    /// Index into [`Scene::rigid`].
    Rigid(usize),
}

/// The deformed prims at one time code. Points are in each prim's local space, as USD stores
/// them, so they can be written straight back as `points`.
#[derive(Clone, Debug)]
pub struct Frame {
    pub time: f64,
    pub prims: Vec<(Deformed, Vec<Vec3>, Option<Vec<Vec3>>)>,
    /// The new local transform (replacing its xformOps) of each prim UsdSkel moves as a whole.
    pub transforms: Vec<(Moved, DMat4)>,
}

/// A curvenet at one time code, in its own prim's space.
struct PosedNet {
    /// Posed by the rig alone: the control points skinned by their joint binding.
    base: Vec<Vec3>,
    /// The base plus the animator's adjustments.
    deformed: Vec<Vec3>,
    to_world: DMat4,
}

pub struct Evaluator {
    reader: StageReader,
    scene: Scene,
    anims: Vec<Option<(String, AnimMap)>>,
    /// Per mesh, the animation driving its blend shapes ([`skinning::blend_drivers`]).
    blend_drivers: Vec<skinning::BlendDriver>,
    /// Per point-based prim, the same.
    point_blend_drivers: Vec<skinning::BlendDriver>,
    /// Per mesh with face-varying normals, the binding they are skinned with.
    normal_bindings: Vec<Option<SkelBinding>>,
    /// Per curvenet, its bound deformer (shared with the [`BindCache`] it came from).
    deformers: Vec<Option<Arc<Bound>>>,
    /// Per mesh, the curvenets in `deformers` that deform it, in `curvenet:order` then path
    /// order.
    mesh_deformers: Vec<Vec<usize>>,
    warnings: Vec<String>,
}

impl Evaluator {
    /// Opens `path` and binds its scene: skeleton mappings and every curvenet's deformer are
    /// built here, once. Errors name the file, prim and property.
    pub fn open(path: &Path) -> Result<Evaluator, EvalError> {
        Evaluator::open_with_overrides(path, &[])
    }

    /// [`Evaluator::open`] with some layers read from the given usda text instead of their files
    /// ([`StageReader::open_with_overrides`]): evaluates pending, unsaved edits.
    pub fn open_with_overrides(
        path: &Path,
        overrides: &[(std::path::PathBuf, String)],
    ) -> Result<Evaluator, EvalError> {
        Evaluator::open_cached(path, overrides, &mut BindCache::new())
    }

    /// [`Evaluator::open_with_overrides`] taking each curvenet's bound deformer from `binds`
    /// when what its bind reads is unchanged, and keeping the new ones there: an editing session
    /// re-opens its evaluator after an edit and re-binds only what the edit changed.
    pub fn open_cached(
        path: &Path,
        overrides: &[(std::path::PathBuf, String)],
        binds: &mut BindCache,
    ) -> Result<Evaluator, EvalError> {
        let mut reader = StageReader::open_with_overrides(path, overrides)?;
        let scene = reader.read_scene()?;
        let mut anims = Vec::with_capacity(scene.skeletons.len());
        for s in &scene.skeletons {
            anims.push(match s.animation {
                None => None,
                Some(a) => {
                    let anim = &scene.animations[a];
                    let map = AnimMap::new(&s.skeleton, &anim.joints).map_err(|e| {
                        UsdError::property(
                            path,
                            &anim.path,
                            tokens::JOINTS,
                            format!("{e} ({})", s.path),
                        )
                    })?;
                    Some((anim.path.clone(), map))
                }
            });
        }
        // What composition had to leave out (a missing or unreadable sublayer, a broken
        // reference): a shot without its animation layer would otherwise bake a rest pose silently.
        let composition: Vec<String> = reader
            .composition_warnings()
            .into_iter()
            .map(|w| format!("{}: {w}", path.display()))
            .collect();
        let mut warnings = composition;
        warnings.extend(scene.unskinned.iter().map(|u| {
            format!(
                "{}: {}: has joint influences but is not skinned: {}",
                path.display(),
                u.path,
                u.reason
            )
        }));
        let deformers = bind_deformers(&mut reader, &scene, path, &mut warnings, binds)?;
        let mesh_deformers = scene
            .meshes
            .iter()
            .map(|m| {
                scene
                    .curvenets_on(&m.path)
                    .into_iter()
                    .filter(|&c| deformers[c].is_some())
                    .collect()
            })
            .collect();
        Ok(Evaluator {
            blend_drivers: skinning::blend_drivers(
                &scene,
                scene.meshes.iter().map(|m| m.blend_shapes.as_ref()),
            ),
            point_blend_drivers: skinning::blend_drivers(
                &scene,
                scene.point_based.iter().map(|p| p.blend_shapes.as_ref()),
            ),
            normal_bindings: skinning::normal_bindings(&scene),
            reader,
            scene,
            anims,
            deformers,
            mesh_deformers,
            warnings,
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn reader(&mut self) -> &mut StageReader {
        &mut self.reader
    }

    pub fn reader_ref(&self) -> &StageReader {
        &self.reader
    }

    /// The reader and the scene it read, together: for tools that read more of the stage
    /// about the scene (`check`) without reading it again.
    pub fn reader_and_scene(&mut self) -> (&mut StageReader, &Scene) {
        (&mut self.reader, &self.scene)
    }

    /// Things a user should know that do not stop evaluation (one line each).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The curvenets bound as deformers of mesh `m`, in evaluation order (found once, at open).
    fn deformers_on(&self, m: usize) -> &[usize] {
        &self.mesh_deformers[m]
    }

    /// Prims whose points change over time, in a stable order (meshes, then curvenets).
    pub fn deformed(&self) -> Vec<Deformed> {
        let meshes = (0..self.scene.meshes.len())
            .filter(|&m| {
                self.scene.meshes[m].binding.is_some()
                    || self.blend_drivers[m].is_some()
                    || !self.deformers_on(m).is_empty()
            })
            .map(Deformed::Mesh);
        let nets = (0..self.scene.curvenets.len())
            .filter(|&c| {
                self.scene.curvenets[c].binding.is_some()
                    || self.scene.adjustments.iter().any(|a| a.curvenet == c)
            })
            .map(Deformed::Curvenet);
        let others = (0..self.scene.point_based.len()).map(Deformed::PointBased);
        meshes.chain(nets).chain(others).collect()
    }

    /// The frames to bake when none are given ([`default_frames`]).
    pub fn default_frames(&self) -> Result<Vec<f64>, UsdError> {
        default_frames(&self.reader, &self.scene)
    }

    /// Checks the stage's playback rate, which every baked layer repeats.
    pub fn check_rate(&self) -> Result<(), UsdError> {
        let t = &self.scene.time;
        for (field, v) in [
            ("timeCodesPerSecond", t.time_codes_per_second),
            ("framesPerSecond", t.frames_per_second),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(UsdError::metadata(
                    self.reader.file(),
                    field,
                    format!("is {v}; it must be a positive number"),
                ));
            }
        }
        Ok(())
    }

    /// Skeleton `s`'s joints at `time`, each in its parent's space: animated, or at rest.
    fn joint_locals(&mut self, s: usize, time: f64) -> Result<Vec<DMat4>, UsdError> {
        let skel = &self.scene.skeletons[s];
        Ok(match &self.anims[s] {
            Some((anim, map)) if !map.is_empty() => {
                let pose = self.reader.joint_pose(anim, time)?;
                map.local_transforms(&skel.skeleton, &pose).map_err(|e| {
                    let prop = match &e {
                        curvenet_model::SkelError::NonFinite { attr, .. }
                        | curvenet_model::SkelError::WrongLength { attr, .. } => attr,
                        _ => tokens::JOINTS,
                    };
                    UsdError::property(
                        self.reader.file(),
                        anim,
                        prop,
                        format!("{e} at time {time}"),
                    )
                })?
            }
            _ if skel.skeleton.rest_local.is_empty() => {
                return Err(UsdError::property(
                    self.reader.file(),
                    &skel.path,
                    tokens::REST_TRANSFORMS,
                    "has no value and no animation is bound, so the skeleton has no pose",
                ))
            }
            _ => skel.skeleton.rest_local.clone(),
        })
    }

    fn pose(&mut self, s: usize, time: f64) -> Result<SkelPose, UsdError> {
        let local = self.joint_locals(s, time)?;
        let skel = &self.scene.skeletons[s];
        let path = skel.path.clone();
        Ok(SkelPose {
            skinning: skel.skeleton.skinning_from_local(&local),
            to_world: self.reader.local_to_world(&path, time)?,
        })
    }

    /// Each skeleton's box at `time`, in its own space: its posed joints' origins, the extent
    /// UsdSkel's Skeleton computes for bounds. A skeleton with no pose has none.
    pub fn skeleton_bounds(&mut self, time: f64) -> Vec<(String, Aabb)> {
        (0..self.scene.skeletons.len())
            .filter_map(|s| {
                let local = self.joint_locals(s, time).ok()?;
                let skel = &self.scene.skeletons[s];
                let joints = skel.skeleton.world_from_local(&local);
                let origins: Vec<Vec3> = joints
                    .iter()
                    .map(|m| m.w_axis.truncate().as_vec3())
                    .collect();
                Some((skel.path.clone(), Aabb::from_points(&origins)))
            })
            .collect()
    }

    fn skeleton_pose<'a>(
        &mut self,
        poses: &'a mut [Option<SkelPose>],
        s: usize,
        time: f64,
    ) -> Result<&'a SkelPose, UsdError> {
        if poses[s].is_none() {
            poses[s] = Some(self.pose(s, time)?);
        }
        poses[s]
            .as_ref()
            .ok_or_else(|| UsdError::file(self.reader.file(), "internal: missing skeleton pose"))
    }

    /// Skins `rest` (in the prim's space) by `binding`, returning points in the prim's space.
    fn skin(
        rest: &[Vec3],
        binding: &SkelBinding,
        pose: &SkelPose,
        prim_to_world: &DMat4,
    ) -> (Vec<Vec3>, DMat4) {
        // Skinned points live in skeleton space; USD stores them in the prim's own space.
        let post = prim_to_world.inverse() * pose.to_world;
        (
            skinning::skin(rest, binding, pose, &post, skinning::POINTS),
            post,
        )
    }

    fn pose_curvenet(
        &mut self,
        c: usize,
        poses: &mut [Option<SkelPose>],
        time: f64,
    ) -> Result<PosedNet, UsdError> {
        let path = self.scene.curvenets[c].path.clone();
        let to_world = self.reader.local_to_world(&path, time)?;
        let mut adjustments = Vec::new();
        for a in self.scene.adjustments.iter().filter(|a| a.curvenet == c) {
            adjustments.push((a.knot, a.path.clone()));
        }
        let mut locals = Vec::with_capacity(adjustments.len());
        for (knot, apath) in &adjustments {
            locals.push((*knot, self.reader.local_transform(apath, time)?));
        }
        if let Some(s) = self.scene.curvenets[c].binding.as_ref().map(|b| b.skeleton) {
            self.skeleton_pose(poses, s, time)?;
        }
        let binding = self.scene.curvenets[c].binding.as_ref();
        let (base, skinning) =
            match binding.and_then(|b| poses[b.skeleton].as_ref().map(|p| (b, p))) {
                Some((b, pose)) => {
                    let rest = &self.scene.curvenets[c].curvenet.points;
                    let (mut skinned, post) = Self::skin(rest, b, pose, &to_world);
                    // A control point with no weight is not part of the rig: it stays where it was
                    // drawn rather than collapsing to the origin as linear blending would put it.
                    for (i, p) in skinned.iter_mut().enumerate() {
                        if b.influences.of_point(i).1.iter().sum::<f32>() == 0.0 {
                            *p = rest[i];
                        }
                    }
                    (skinned, Some((pose.skinning.clone(), post)))
                }
                None => (self.scene.curvenets[c].curvenet.points.clone(), None),
            };
        let net = &self.scene.curvenets[c].curvenet;
        let mut deformed = base.clone();
        for (knot, local) in &locals {
            let rotation = knot_rotation(
                binding
                    .zip(skinning.as_ref())
                    .map(|(b, (k, post))| (b, k.as_slice(), post)),
                *knot as usize,
            );
            apply_adjustment(net, &mut deformed, *knot, rotation, local);
        }
        if let Some(i) = first_non_finite(&deformed) {
            return Err(UsdError::prim(
                self.reader.file(),
                &path,
                format!("posed control point {i} is not finite at time {time}"),
            ));
        }
        Ok(PosedNet {
            base,
            deformed,
            to_world,
        })
    }

    /// Deformed points of every prim [`deformed`](Self::deformed) lists, at stage time `time`.
    pub fn evaluate(&mut self, time: f64) -> Result<Frame, EvalError> {
        let deformed = self.deformed();
        let mut poses: Vec<Option<SkelPose>> =
            (0..self.scene.skeletons.len()).map(|_| None).collect();
        let mut nets: Vec<Option<PosedNet>> =
            (0..self.scene.curvenets.len()).map(|_| None).collect();
        let needed: Vec<usize> = (0..self.scene.curvenets.len())
            .filter(|&c| self.deformers[c].is_some() || deformed.contains(&Deformed::Curvenet(c)))
            .collect();
        for c in needed {
            nets[c] = Some(self.pose_curvenet(c, &mut poses, time)?);
        }
        let mut prims = Vec::with_capacity(deformed.len());
        for &d in &deformed {
            match d {
                Deformed::Curvenet(c) => {
                    if let Some(n) = &nets[c] {
                        prims.push((d, n.deformed.clone(), None));
                    }
                }
                Deformed::Mesh(m) => {
                    let (points, normals) = self.deform_mesh(m, &mut poses, &nets, time, None)?;
                    prims.push((d, points, normals));
                }
                Deformed::PointBased(i) => {
                    let points = self.deform_point_based(i, &mut poses, time)?;
                    prims.push((d, points, None));
                }
            }
        }
        let mut transforms = Vec::new();
        for moved in self.moved() {
            transforms.push((moved, self.transform_at(moved, &mut poses, time)?));
        }
        Ok(Frame {
            time,
            prims,
            transforms,
        })
    }

    /// Mesh `m`'s points at `time`, when they are animated: what UsdSkel skins then.
    fn animated_points(&mut self, m: usize, time: f64) -> Result<Vec<Vec3>, UsdError> {
        let path = &self.scene.meshes[m].path;
        let points = self.reader.points_at(path, time)?;
        let n = self.scene.meshes[m].mesh.points.len();
        if points.len() != n {
            return Err(UsdError::property(
                self.reader.file(),
                path,
                tokens::POINTS,
                format!(
                    "has {} points at time {time} but {n} at its first sample; the topology needs {n}",
                    points.len()
                ),
            ));
        }
        Ok(points)
    }

    /// Mesh `m` at `time`: skinned, then deformed by its curvenets. With `trace`, each
    /// curvenet's input (scene index, the points it comes in on) is pushed there first.
    fn deform_mesh(
        &mut self,
        m: usize,
        poses: &mut [Option<SkelPose>],
        nets: &[Option<PosedNet>],
        time: f64,
        mut trace: Option<&mut Vec<(usize, Vec<Vec3>)>>,
    ) -> Result<(Vec<Vec3>, Option<Vec<Vec3>>), EvalError> {
        let path = self.scene.meshes[m].path.clone();
        let to_world = self.reader.local_to_world(&path, time)?;
        // Pose first (it reads the stage), then borrow the bound mesh without copying it.
        if let Some(s) = self.scene.meshes[m].binding.as_ref().map(|b| b.skeleton) {
            self.skeleton_pose(poses, s, time)?;
        }
        let animated = match self.scene.meshes[m].points_animated {
            true => Some(self.animated_points(m, time)?),
            false => None,
        };
        // Blend shapes act on the rest shape, before skinning.
        let shaped = self.blend_shaped(m, time, animated.as_deref())?;
        let has_shapes = self.blend_drivers[m].is_some();
        let mesh = &self.scene.meshes[m];
        let (rest, rest_normals) = match (&shaped, &animated) {
            (Some((points, normals)), _) => (points, normals.as_ref()),
            (None, Some(points)) => (points, mesh.normals.as_ref().map(|n| &n.values)),
            (None, None) => (&mesh.mesh.points, mesh.normals.as_ref().map(|n| &n.values)),
        };
        let (mut points, mut normals) = match (
            &mesh.binding,
            mesh.binding
                .as_ref()
                .and_then(|b| poses[b.skeleton].as_ref()),
        ) {
            (Some(b), Some(pose)) => {
                let (points, post) = Self::skin(rest, b, pose, &to_world);
                let normal_binding = self.normal_bindings[m].as_ref().unwrap_or(b);
                let normals = rest_normals
                    .map(|n| skinning::skin(n, normal_binding, pose, &post, skinning::NORMALS));
                (points, normals)
            }
            _ => (rest.clone(), rest_normals.filter(|_| has_shapes).cloned()),
        };
        let world_to_mesh = to_world.inverse();
        let deformers = self.deformers_on(m).to_vec();
        for &c in &deformers {
            let (Some(bound), Some(net)) = (&self.deformers[c], &nets[c]) else {
                continue;
            };
            // The deformers work in the mesh's space: bring the curvenet's poses there.
            let xf = world_to_mesh * net.to_world;
            let into = |p: &[Vec3]| -> Vec<Vec3> {
                p.iter()
                    .map(|q| xf.transform_point3(q.as_dvec3()).as_vec3())
                    .collect()
            };
            if let Some(t) = trace.as_deref_mut() {
                t.push((c, points.clone()));
            }
            let prim = &self.scene.curvenets[c];
            bound
                .apply(
                    &prim.curvenet,
                    &into(&net.base),
                    &into(&net.deformed),
                    &mut points,
                )
                .map_err(|e| EvalError::Deformer {
                    file: self.reader.file().to_path_buf(),
                    prim: prim.path.clone(),
                    param: None,
                    message: format!("{e} at time {time}"),
                })?;
        }
        if !deformers.is_empty() && normals.is_some() {
            // Skinned normals no longer describe a surface the curvenets reshaped: recompute
            // them from the deformed points.
            let mesh = &self.scene.meshes[m];
            let mut n = mesh.mesh.vertex_normals(&points);
            if mesh.left_handed {
                n.iter_mut().for_each(|v| *v = -*v);
            }
            if mesh.normals.as_ref().is_some_and(|n| n.face_varying) {
                n = mesh
                    .mesh
                    .face_indices
                    .iter()
                    .map(|&p| n[p as usize])
                    .collect();
            }
            normals = Some(n);
        }
        if let Some(i) = first_non_finite(&points) {
            return Err(UsdError::prim(
                self.reader.file(),
                &path,
                format!("deformed point {i} is not finite at time {time}"),
            )
            .into());
        }
        Ok((points, normals))
    }
}

/// The index of the first point with a NaN or infinite coordinate. It runs on every deformed point
/// of every frame, so each chunk is first tested without branches (an exponent of all ones marks
/// NaN and infinity), which vectorises; a scalar `position` with `is_finite` cost a fifth of
/// skinning 50k points. (Testing the chunks on rayon's threads was slower still: they had gone
/// to sleep after the skinning.)
fn first_non_finite(points: &[Vec3]) -> Option<usize> {
    const EXPONENT: u32 = 0x7f80_0000;
    const CHUNK: usize = 256;
    let bad = |v: f32| (v.to_bits() & EXPONENT == EXPONENT) as u32;
    points
        .chunks(CHUNK)
        .enumerate()
        .find(|(_, c)| {
            c.iter()
                .fold(0, |acc, p| acc | bad(p.x) | bad(p.y) | bad(p.z))
                != 0
        })
        .and_then(|(k, c)| Some(k * CHUNK + c.iter().position(|p| !p.is_finite())?))
}

/// The frames to bake when none are given: the stage's authored range, else the span of the
/// animations' time samples, else nothing. Needs only the read scene, not a bound evaluator.
pub fn default_frames(reader: &StageReader, scene: &Scene) -> Result<Vec<f64>, UsdError> {
    if reader.has_authored_time_range() {
        let t = &scene.time;
        if let Some(problem) = curvenet_model::frame_range_problem(t.start, t.end) {
            let field = if t.start.is_finite() {
                "endTimeCode"
            } else {
                "startTimeCode"
            };
            return Err(UsdError::metadata(reader.file(), field, problem));
        }
        return Ok(t.frames());
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for a in &scene.animations {
        let attrs = [
            tokens::TRANSLATIONS,
            tokens::ROTATIONS,
            tokens::SCALES,
            tokens::BLEND_SHAPE_WEIGHTS,
        ];
        for attr in attrs {
            for t in reader.sample_times(&a.path, attr)? {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
    }
    Ok(curvenet_model::frames_between(lo.floor(), hi.ceil()))
}

/// Binds every curvenet's deformer to the mesh it names, once (or takes it from `binds`). A
/// profile deformer is bound in the mesh's space with the transforms at the stage's start time
/// (the drawn pose).
fn bind_deformers(
    reader: &mut StageReader,
    scene: &Scene,
    path: &Path,
    warnings: &mut Vec<String>,
    binds: &mut BindCache,
) -> Result<Vec<Option<Arc<Bound>>>, EvalError> {
    // One copy of each mesh's rest geometry for the keys of all its curvenets.
    let mut mesh_bits = vec![None; scene.meshes.len()];
    let mut out = Vec::with_capacity(scene.curvenets.len());
    for c in &scene.curvenets {
        let Some(surface) = &c.surface else {
            if c.curvenet.deformer == DeformerMethod::Wire {
                return Err(UsdError::property(
                    path,
                    &c.path,
                    tokens::SURFACE,
                    "names no mesh to deform",
                )
                .into());
            }
            // A profile curvenet without a surface may be a guide still being drawn; it deforms
            // nothing, and a bake says so rather than dropping it silently.
            if !c.curvenet.splines.is_empty() {
                warnings.push(format!(
                    "{}: {}.{}: names no mesh; the curvenet deforms nothing",
                    path.display(),
                    c.path,
                    tokens::SURFACE
                ));
            }
            out.push(None);
            continue;
        };
        out.push(Some(match c.curvenet.deformer {
            DeformerMethod::Wire => binds
                .get_or_bind(BindKey::wire(&c.path, &c.curvenet), || {
                    Bound::wire(path, &c.path, &c.curvenet)
                })?,
            DeformerMethod::Profile => {
                let Some(m) = scene.meshes.iter().position(|m| &m.path == surface) else {
                    return Err(UsdError::property(
                        path,
                        &c.path,
                        tokens::SURFACE,
                        format!("names {surface}, which is not a mesh the stage defines"),
                    )
                    .into());
                };
                let mesh = &scene.meshes[m];
                let t = scene.time.start;
                let to_mesh = reader.local_to_world(surface, t)?.inverse()
                    * reader.local_to_world(&c.path, t)?;
                let (in_mesh, options) = Bound::profile_inputs(mesh, &c.curvenet, to_mesh);
                let bits = mesh_bits[m]
                    .get_or_insert_with(|| binds.mesh_bits(&mesh.mesh))
                    .clone();
                let key = BindKey::profile(&c.path, mesh, bits, &in_mesh, &options);
                binds.get_or_bind(key, || {
                    Bound::profile(path, &c.path, surface, mesh, &in_mesh, &options)
                })?
            }
        }));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::first_non_finite;
    use glam::Vec3;

    #[test]
    fn the_first_non_finite_point_is_found_in_any_chunk() {
        let mut points = vec![Vec3::splat(f32::MAX); 10_000];
        assert_eq!(first_non_finite(&points), None);
        for (i, bad) in [
            (9999, f32::NAN),
            (4097, f32::INFINITY),
            (0, f32::NEG_INFINITY),
        ] {
            points[i].y = bad;
            assert_eq!(first_non_finite(&points), Some(i));
        }
        assert_eq!(first_non_finite(&[]), None);
    }
}
