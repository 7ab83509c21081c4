//! Views into an evaluation for tools that show a rig rather than bake it (the editor): the
//! meshes as skinning leaves them, before the curvenets, to compare with what they add, and the
//! profile deformer's per-side frames at its samples, to see why a fold folds.

use super::Evaluator;
use crate::deformers::Bound;
use crate::pose::SkelPose;
use crate::EvalError;
use curvenet_model::RestPose;
use curvenet_profile::frames::{Frames, SegmentFrame, Side};
use curvenet_profile::sampling::Sampling;
use glam::{DMat4, DVec3, Vec3};

/// One side of a segment as the profile deformer frames it, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideAxes {
    /// The side's normal `n` (unit).
    pub normal: DVec3,
    /// `b = n × t`, towards the curve's left, scaled by the side's width `w`.
    pub across: DVec3,
}

/// A segment between two consecutive samples: where it is, its tangent scaled by its length,
/// and its two sides, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentAxes {
    pub midpoint: DVec3,
    pub along: DVec3,
    pub left: SideAxes,
    pub right: SideAxes,
}

/// What one curvenet's deformer did to its mesh at one time: the points it came in on and the
/// points it left, in the mesh's own space.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvenetEffect {
    /// Index into the scene's curvenets.
    pub curvenet: usize,
    /// Index into the scene's meshes.
    pub mesh: usize,
    pub before: Vec<Vec3>,
    pub after: Vec<Vec3>,
}

impl Evaluator {
    /// What every bound curvenet deformer does at `time`, each on the mesh as skinning and the
    /// curvenets before it leave it (one evaluation of each mesh, as a bake makes it).
    pub fn curvenet_effects(&mut self, time: f64) -> Result<Vec<CurvenetEffect>, EvalError> {
        let mut poses: Vec<Option<SkelPose>> =
            (0..self.scene.skeletons.len()).map(|_| None).collect();
        let mut nets: Vec<Option<super::PosedNet>> =
            (0..self.scene.curvenets.len()).map(|_| None).collect();
        for (c, net) in nets.iter_mut().enumerate() {
            if self.deformers[c].is_some() {
                *net = Some(self.pose_curvenet(c, &mut poses, time)?);
            }
        }
        let mut out = Vec::new();
        for m in 0..self.scene.meshes.len() {
            if self.mesh_deformers[m].is_empty() {
                continue;
            }
            let mut trace = Vec::new();
            let (last, _) = self.deform_mesh(m, &mut poses, &nets, time, Some(&mut trace))?;
            let mut afters: Vec<Vec<Vec3>> = trace.iter().skip(1).map(|(_, p)| p.clone()).collect();
            afters.push(last);
            for ((curvenet, before), after) in trace.into_iter().zip(afters) {
                out.push(CurvenetEffect {
                    curvenet,
                    mesh: m,
                    before,
                    after,
                });
            }
        }
        Ok(out)
    }

    /// Each mesh at `time` as the evaluator leaves it before any curvenet deforms it (UsdSkel's
    /// skinning after blend shapes; at rest, or as animated, when not skinned): (index into
    /// [`Scene::meshes`](curvenet_model::Scene), points in the mesh's own space).
    pub fn evaluate_skinning(&mut self, time: f64) -> Result<Vec<(usize, Vec<Vec3>)>, EvalError> {
        let mut poses: Vec<Option<SkelPose>> =
            (0..self.scene.skeletons.len()).map(|_| None).collect();
        let mut out = Vec::with_capacity(self.scene.meshes.len());
        for m in 0..self.scene.meshes.len() {
            out.push((m, self.deform_mesh_by(m, Vec::new(), &mut poses, time)?));
        }
        Ok(out)
    }

    /// Mesh `m` at `time` deformed by only the curvenets `deformers` (scene indices, in
    /// evaluation order): the evaluator's own mesh evaluation with the others set aside, so
    /// what comes before a curvenet is computed by the code that computes it for a bake.
    fn deform_mesh_by(
        &mut self,
        m: usize,
        deformers: Vec<usize>,
        poses: &mut [Option<SkelPose>],
        time: f64,
    ) -> Result<Vec<Vec3>, EvalError> {
        let mut nets: Vec<Option<super::PosedNet>> =
            (0..self.scene.curvenets.len()).map(|_| None).collect();
        for &d in &deformers {
            nets[d] = Some(self.pose_curvenet(d, poses, time)?);
        }
        let all = std::mem::replace(&mut self.mesh_deformers[m], deformers);
        let result = self.deform_mesh(m, poses, &nets, time, None);
        self.mesh_deformers[m] = all;
        Ok(result?.0)
    }
}

impl Evaluator {
    /// The frames the profile deformer of curvenet `c` (index into the scene's curvenets) builds
    /// at `time`, one per segment between consecutive samples, in world space; `None` when `c`
    /// has no bound profile deformer. Under `restPose = preceding` they are measured on the
    /// mesh as skinning and the curvenets before `c` leave it, as in a bake.
    pub fn profile_frames(
        &mut self,
        c: usize,
        time: f64,
    ) -> Result<Option<Vec<SegmentAxes>>, EvalError> {
        let Some(Some(Bound::Profile(_))) = self.deformers.get(c).map(|d| d.as_deref()) else {
            return Ok(None);
        };
        let prim = &self.scene.curvenets[c];
        let (path, rest_pose) = (prim.path.clone(), prim.curvenet.rest_pose);
        let Some(m) = prim
            .surface
            .as_ref()
            .and_then(|s| self.scene.meshes.iter().position(|x| &x.path == s))
        else {
            return Ok(None);
        };
        let mut poses: Vec<Option<SkelPose>> =
            (0..self.scene.skeletons.len()).map(|_| None).collect();
        let incoming = match rest_pose {
            RestPose::Projection => None,
            RestPose::Preceding => {
                let before = self.mesh_deformers[m].iter().take_while(|&&d| d != c);
                let before = before.copied().collect();
                Some(self.deform_mesh_by(m, before, &mut poses, time)?)
            }
        };
        let net = self.pose_curvenet(c, &mut poses, time)?;
        let mesh_path = self.scene.meshes[m].path.clone();
        let mesh_to_world = self.reader.local_to_world(&mesh_path, time)?;
        // The deformer works in the mesh's space.
        let to_mesh = mesh_to_world.inverse() * net.to_world;
        let posed: Vec<Vec3> = net
            .deformed
            .iter()
            .map(|q| to_mesh.transform_point3(q.as_dvec3()).as_vec3())
            .collect();
        let Some(Some(Bound::Profile(profile))) = self.deformers.get(c).map(|d| d.as_deref())
        else {
            return Ok(None);
        };
        let layer = incoming.as_deref().map(|p| (p, rest_pose));
        let (samples, frames) =
            profile
                .pose_frames(&posed, layer)
                .map_err(|e| EvalError::Deformer {
                    file: self.reader.file().to_path_buf(),
                    prim: path,
                    param: None,
                    message: format!("the profile deformer failed: {e} at time {time}"),
                })?;
        Ok(Some(world_axes(
            profile.sampling(),
            &samples,
            &frames,
            mesh_to_world,
        )))
    }
}

/// Each segment's frame carried into world space by `to_world` (the mesh's transform).
fn world_axes(
    sampling: &Sampling,
    samples: &[DVec3],
    frames: &Frames,
    to_world: DMat4,
) -> Vec<SegmentAxes> {
    let point = |p: DVec3| to_world.transform_point3(p);
    let vector = |v: DVec3| to_world.transform_vector3(v);
    let side = |f: &SegmentFrame, s: Side| SideAxes {
        normal: vector(f.side(s).normal).normalize_or_zero(),
        across: vector(f.binormal(s) * f.side(s).width),
    };
    let mut out = Vec::new();
    for (cs, cf) in sampling.curves.iter().zip(&frames.curves) {
        let range = cs.range();
        for (j, f) in cf.segments.iter().enumerate() {
            let a = samples[range.start + j];
            let b = samples[range.start + (j + 1) % range.len()];
            out.push(SegmentAxes {
                midpoint: point((a + b) * 0.5),
                along: vector(f.tangent * f.length),
                left: side(f, Side::Left),
                right: side(f, Side::Right),
            });
        }
    }
    out
}
