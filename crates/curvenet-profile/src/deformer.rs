//! The profile deformer's per-frame pipeline on plain data (de Goes et al. 2022, §4–5): bound once
//! in the projection pose, then evaluated per frame with the one factorisation made at bind time.
//!
//! [`ProfileDeformer::bind`] takes the mesh and the curvenet in the projection pose (the
//! curvenet's own `points`, in the mesh's space) and runs, in order:
//!
//! 1. **surface**: [`Surface::new`] over the mesh, for closest points and smooth normals;
//! 2. **analysis**: [`analysis::analyse`], the normal at each knot being the smooth surface normal
//!    at its closest surface point;
//! 3. **sampling**: [`sampling::sample`] with the mesh's mean edge length, then the rest sample
//!    positions q̆;
//! 4. **frames**: the rest frames ([`frames::frames`], normals from the surface);
//! 5. **cut**: [`cut::bind_on`] (on the same surface), the cut mesh and each sample's surface point p̆ (offset p̆ − q̆);
//! 6. **solve**: [`ProfileSolver::new`], assembling and factoring K = VᵀLV once.
//!
//! [`ProfileDeformer::deform`] then, per frame, for a posed control-point pool:
//!
//! 1. evaluates the posed samples q at the fixed sample parameters;
//! 2. builds the posed frames with [`frames::frames_near`] (the rest frames as the twist
//!    reference, so every curve's twist stays on the rest branch);
//! 3. takes the per-sample, per-side gradients F ([`frames::gradients`]) as the solver's f_c
//!    (constraint `2k` is sample `k`'s left side, `2k + 1` its right);
//! 4. forms the offset-preserving targets p = q − F (q̆ − p̆) = q + F · offset, one per
//!    constraint with that side's F;
//! 5. runs the harmonic and Poisson steps ([`ProfileSolver::deform`]) and writes the vertices.
//!
//! Islands (curvenet parts inside a single face, removed by the cut) still get gradients and
//! targets, but no corner reads them. Components no curve reaches stay at their rest positions,
//! as the solver holds them.
//!
//! **Posed normals.** The posed frames ask for a surface normal only at the first sample of an
//! isolated curve (whose gradient ignores it) and at an intersection whose corner vectors all
//! cancel. There is no posed surface to ask, so the rest surface normal at that sample is carried
//! by the smallest rotation taking the sample's rest tangent to its posed tangent.
//!
//! Every error names the stage that failed ([`ProfileError::stage`]), so a caller can report
//! "curvenet X cannot bind: cut: …".
//!
//! **Layering** ([`ProfileDeformer::deform_layered`]). With the `projection` rest pose the curvenet
//! alone articulates what it reaches from the drawn pose; components it does not reach keep the
//! incoming positions (what skinning and earlier curvenets made of them). With `preceding` the
//! rest surface of each frame is the incoming mesh: the cut mesh and samples are warped onto it
//! ([`warp`]), rest frames are rebuilt there, and the factor of K is reused.

use crate::analysis::{self, AnalysisError, Topology};
use crate::cut::{self, BindOptions, CutError, ProjectedSample};
use crate::frames::{self, smallest_rotation, FrameError, Frames};
use crate::sampling::{self, Sampling, SamplingError};
use crate::solve::{
    FrameStats, FrameWorkspace, ProfileSolver, RestGeometry, SolveError, SolveOptions, VertexRole,
};
use curvenet_geom::mesh::PolyMesh;
use curvenet_geom::surface::{Surface, SurfaceError};
use curvenet_model::{Curvenet, RestPose as RestMode};
use glam::{DMat3, DVec3, Vec3};
pub use reach::{Reach, ReachField};
use std::borrow::Cow;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use warp::Anchor;
use weld::Weld;

#[cfg(test)]
pub(crate) mod fixtures;
#[cfg(test)]
mod layer_tests;
pub mod reach;
#[cfg(test)]
mod tests;
pub mod warp;
pub mod weld;

/// Why a curvenet could not be bound to a mesh or a frame could not be deformed; the variant is
/// the stage that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error("surface: {0}")]
    Surface(#[source] SurfaceError),
    #[error("analysis: {0}")]
    Analysis(#[source] AnalysisError),
    #[error("sampling: {0}")]
    Sampling(#[source] SamplingError),
    #[error("frames: {0}")]
    Frames(#[source] FrameError),
    #[error("cut: {0}")]
    Cut(#[source] CutError),
    #[error("solve: {0}")]
    Solve(#[source] SolveError),
    #[error("input: {what} has {len} entries, expected {expected}")]
    InputLength {
        what: &'static str,
        len: usize,
        expected: usize,
    },
    #[error("input: the bound cut has {got} constraints for {samples} samples (expected two per sample)")]
    ConstraintCount { got: usize, samples: usize },
    #[error("solve: the frame workspace was poisoned by a panic in another thread")]
    Poisoned,
}

impl ProfileError {
    /// The stage that failed: `surface`, `analysis`, `sampling`, `frames`, `cut`, `solve` or
    /// `input`.
    pub fn stage(&self) -> &'static str {
        match self {
            ProfileError::Surface(_) => "surface",
            ProfileError::Analysis(_) => "analysis",
            ProfileError::Sampling(_) => "sampling",
            ProfileError::Frames(_) => "frames",
            ProfileError::Cut(_) => "cut",
            ProfileError::Solve(_) | ProfileError::Poisoned => "solve",
            ProfileError::InputLength { .. } | ProfileError::ConstraintCount { .. } => "input",
        }
    }

    /// The curvenet parameter whose value caused a bind error, where one is to blame.
    pub fn param(&self) -> Option<curvenet_model::Param> {
        use crate::analysis::AnalysisError as A;
        use crate::sampling::SamplingError as S;
        use curvenet_model::Param;
        match self {
            ProfileError::Sampling(S::BadSamplesPerSpline(_)) => Some(Param::SamplesPerSpline),
            ProfileError::Analysis(A::IndexOutOfRange { .. } | A::DuplicateSpline { .. })
            | ProfileError::Sampling(S::MissingSpline { .. }) => Some(Param::SplineIndices),
            ProfileError::Analysis(A::NonFinitePoint { .. } | A::ZeroLengthSpline { .. })
            | ProfileError::Sampling(S::NonFinitePoint { .. } | S::ZeroLengthSpline { .. })
            | ProfileError::Cut(CutError::TooFar { .. } | CutError::NonFiniteSample { .. }) => {
                Some(Param::Points)
            }
            _ => None,
        }
    }
}

/// Bind-time settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeformerOptions {
    pub bind: BindOptions,
    pub solve: SolveOptions,
    /// How far the deformation reaches from the curves: vertices beyond it keep their incoming
    /// positions (they are pinned as boundary values of both solves). Derived from the curvenet
    /// unless told otherwise ([`reach`]).
    pub reach: Reach,
}

/// Timings and sizes of [`ProfileDeformer::bind`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BindReport {
    /// Surface construction, analysis, sampling and rest frames.
    pub analysis: Duration,
    /// The cut-cell binding.
    pub cut: Duration,
    /// Assembly and factorisation of K.
    pub factor: Duration,
    pub samples: usize,
    pub constraints: usize,
    pub cut_faces: usize,
    pub unknowns: usize,
    pub held_vertices: usize,
    /// Vertices beyond [`DeformerOptions::reach`], pinned to their incoming positions.
    pub pinned_vertices: usize,
}

/// Timings of one [`ProfileDeformer::deform`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// Posed samples, posed frames, gradients and targets.
    pub constraints: Duration,
    /// The solver's harmonic and Poisson steps.
    pub solve: FrameStats,
    /// The whole frame.
    pub total: Duration,
}

/// What the per-sample constraints are measured against: the samples on the rest surface.
#[derive(Clone, Debug)]
struct RestState {
    /// q̆, in global sample order.
    positions: Vec<DVec3>,
    /// Unit surface normal at each sample.
    normals: Vec<DVec3>,
    /// Unit tangent at each sample ([`sample_tangents`]).
    tangents: Vec<DVec3>,
    frames: Frames,
    /// p̆ − q̆ per sample.
    offsets: Vec<DVec3>,
}

/// A curvenet bound to a mesh in the projection pose, ready to deform it frame after frame.
#[derive(Debug)]
pub struct ProfileDeformer {
    curvenet: Curvenet,
    topology: Topology,
    sampling: Sampling,
    rest: RestState,
    samples: Vec<ProjectedSample>,
    /// Where each sample's surface point p̆ sits, for the `preceding` warp.
    sample_anchors: Vec<Anchor>,
    /// The fan triangle each sample projected into (its turn is the sample's), and that
    /// triangle's bind-time geometric normal.
    sample_triangles: Vec<Anchor>,
    sample_anchor_normals: Vec<DVec3>,
    /// Where each cut corner sits, in [`crate::solve::CutMesh::corners`] order.
    corner_anchors: Vec<Anchor>,
    corner_rest: Vec<DVec3>,
    /// Vertices pinned beyond the reach, in the order of their constraints (after the samples').
    pins: Vec<u32>,
    pin_rest: Vec<DVec3>,
    solver: ProfileSolver,
    workspace: Mutex<FrameWorkspace>,
    /// Vertices of the (welded) mesh the deformer works on.
    num_welded: usize,
    /// Seams closed before binding ([`weld`]); `None` when no vertices coincide.
    weld: Option<Weld>,
    /// Vertices of the mesh as given, which [`ProfileDeformer::deform`] writes.
    num_vertices: usize,
    report: BindReport,
}

/// The smooth surface normal nearest `p`, if the surface answers and it is usable.
fn surface_normal(surface: &Surface, p: Vec3) -> Option<Vec3> {
    surface
        .closest(p)
        .ok()
        .map(|sp| sp.smooth_normal)
        .filter(|n| n.is_finite() && n.length_squared() > 0.0)
}

/// A unit tangent at each sample: along its curve's segment leaving it (or arriving, at an open
/// curve's last sample). Zero where the samples coincide.
fn sample_tangents(sampling: &Sampling, positions: &[DVec3]) -> Vec<DVec3> {
    let mut out = vec![DVec3::ZERO; positions.len()];
    for cs in &sampling.curves {
        let range = cs.range();
        let n = range.len();
        for j in 0..n {
            let at = |i: usize| positions[range.start + i];
            let (a, b) = if j + 1 < n {
                (at(j), at(j + 1))
            } else if cs.closed {
                (at(j), at(0))
            } else {
                (at(j.saturating_sub(1)), at(j))
            };
            out[range.start + j] = (b - a).normalize_or_zero();
        }
    }
    out
}

impl ProfileDeformer {
    /// Binds `curvenet` (its `points` are the projection pose, in the mesh's space) to `mesh`.
    /// Vertices at one position (seams) are welded first ([`weld`]).
    pub fn bind(
        mesh: &PolyMesh,
        curvenet: &Curvenet,
        options: &DeformerOptions,
    ) -> Result<ProfileDeformer, ProfileError> {
        match Weld::new(mesh) {
            None => Self::bind_welded(mesh, curvenet, options),
            Some((weld, welded)) => {
                let mut d = Self::bind_welded(&welded, curvenet, options)?;
                d.num_vertices = mesh.points.len();
                d.weld = Some(weld);
                Ok(d)
            }
        }
    }

    fn bind_welded(
        mesh: &PolyMesh,
        curvenet: &Curvenet,
        options: &DeformerOptions,
    ) -> Result<ProfileDeformer, ProfileError> {
        let t0 = Instant::now();
        let surface = Surface::new(mesh).map_err(ProfileError::Surface)?;
        let topology = analysis::analyse(curvenet, |_, p| surface_normal(&surface, p))
            .map_err(ProfileError::Analysis)?;
        let sampling = sampling::sample(
            curvenet,
            &topology,
            &curvenet.points,
            f64::from(mesh.mean_edge_length()),
        )
        .map_err(ProfileError::Sampling)?;
        let rest_positions = sampling
            .positions(curvenet, &curvenet.points)
            .map_err(ProfileError::Sampling)?;
        let rest_normals: Vec<DVec3> = rest_positions
            .iter()
            .map(|q| {
                surface_normal(&surface, q.as_vec3())
                    .map(|n| n.as_dvec3().normalize_or_zero())
                    .unwrap_or(DVec3::ZERO)
            })
            .collect();
        let rest_tangents = sample_tangents(&sampling, &rest_positions);
        let rest_frames = frames::frames(&topology, &sampling, &rest_positions, |p| {
            surface_normal(&surface, p.as_vec3()).map(|n| n.as_dvec3())
        })
        .map_err(ProfileError::Frames)?;
        let t1 = Instant::now();
        let mut cut = cut::bind_on(mesh, &surface, &sampling, &rest_positions, &options.bind)
            .map_err(ProfileError::Cut)?;
        if cut.mesh.num_constraints != 2 * sampling.len() || cut.samples.len() != sampling.len() {
            return Err(ProfileError::ConstraintCount {
                got: cut.mesh.num_constraints,
                samples: sampling.len(),
            });
        }
        let far = ReachField::new(
            curvenet,
            options.reach,
            f64::from(mesh.mean_edge_length()),
            1.0,
        )
        .map_or_else(Vec::new, |field| field.beyond(&mesh.points));
        let pins = reach::pin(&mut cut.mesh, &far);
        let pin_rest = reach::pin_targets(&pins, &mesh.points);
        let sample_anchors: Vec<Anchor> = cut
            .samples
            .iter()
            .map(|b| Anchor::from_location(&b.location))
            .collect();
        let (sample_triangles, sample_anchor_normals) = sample_triangles(&cut.samples, &surface);
        // Pinned corners (reach) stand on their vertex, as their location already says.
        let corner_anchors: Vec<Anchor> = cut
            .corner_locations
            .iter()
            .map(Anchor::from_location)
            .collect();
        if corner_anchors.len() != cut.mesh.corners.len() {
            return Err(ProfileError::InputLength {
                what: "corner locations",
                len: corner_anchors.len(),
                expected: cut.mesh.corners.len(),
            });
        }
        let corner_rest = cut.mesh.corners.iter().map(|c| c.rest).collect();
        let t2 = Instant::now();
        let solver = ProfileSolver::new(&cut.mesh, &options.solve).map_err(ProfileError::Solve)?;
        let workspace = solver.workspace().map_err(ProfileError::Solve)?;
        let t3 = Instant::now();
        let report = BindReport {
            analysis: t1 - t0,
            cut: t2 - t1,
            factor: t3 - t2,
            samples: sampling.len(),
            constraints: cut.mesh.num_constraints,
            cut_faces: cut.mesh.num_faces(),
            unknowns: solver.num_unknowns(),
            held_vertices: solver.held_vertices().len(),
            pinned_vertices: pins.len(),
        };
        let offsets = cut.samples.iter().map(|b| b.offset).collect();
        Ok(ProfileDeformer {
            curvenet: curvenet.clone(),
            topology,
            sampling,
            rest: RestState {
                positions: rest_positions,
                normals: rest_normals,
                tangents: rest_tangents,
                frames: rest_frames,
                offsets,
            },
            samples: cut.samples,
            sample_anchors,
            sample_triangles,
            sample_anchor_normals,
            corner_anchors,
            corner_rest,
            pins,
            pin_rest,
            solver,
            workspace: Mutex::new(workspace),
            num_welded: mesh.points.len(),
            weld: None,
            num_vertices: mesh.points.len(),
            report,
        })
    }

    /// Timings and sizes of the bind.
    pub fn bind_report(&self) -> BindReport {
        self.report
    }

    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    pub fn sampling(&self) -> &Sampling {
        &self.sampling
    }

    /// The rest (projection-pose) sample positions q̆, in global sample order.
    pub fn rest_samples(&self) -> &[DVec3] {
        &self.rest.positions
    }

    /// The rest samples carried onto a mesh that earlier deformers moved to `incoming`: what the
    /// `preceding` rest pose measures the posed samples against.
    pub fn rest_samples_on(&self, incoming: &[Vec3]) -> Result<Vec<DVec3>, ProfileError> {
        if incoming.len() != self.num_vertices {
            return Err(ProfileError::InputLength {
                what: "incoming points",
                len: incoming.len(),
                expected: self.num_vertices,
            });
        }
        match &self.weld {
            Some(w) => Ok(self.warped_rest(&w.gather(incoming))?.positions),
            None => Ok(self.warped_rest(incoming)?.positions),
        }
    }

    /// Each sample's projection onto the rest surface (p̆, its offset p̆ − q̆, islands).
    pub fn projected_samples(&self) -> &[ProjectedSample] {
        &self.samples
    }

    pub fn rest_frames(&self) -> &Frames {
        &self.rest.frames
    }

    pub fn solver(&self) -> &ProfileSolver {
        &self.solver
    }

    /// Whether (welded) vertex `v` is one the deformer leaves where it comes in: held in a
    /// component no curve reaches, or pinned beyond the reach.
    fn untouched(&self, v: usize) -> bool {
        self.solver.vertex_role(v) == Some(VertexRole::Held)
            || self.pins.binary_search(&(v as u32)).is_ok()
    }

    /// The number of mesh vertices [`ProfileDeformer::deform`] writes (the mesh as given, before
    /// welding).
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// The number of control points a posed pool must have.
    pub fn num_points(&self) -> usize {
        self.curvenet.points.len()
    }

    /// A fresh workspace for [`ProfileDeformer::deform_with`] (one per thread).
    pub fn workspace(&self) -> Result<FrameWorkspace, ProfileError> {
        self.solver.workspace().map_err(ProfileError::Solve)
    }

    /// The posed sample positions q for a posed control-point pool.
    pub fn posed_samples(&self, posed_pool: &[Vec3]) -> Result<Vec<DVec3>, ProfileError> {
        if posed_pool.len() != self.curvenet.points.len() {
            return Err(ProfileError::InputLength {
                what: "posed control points",
                len: posed_pool.len(),
                expected: self.curvenet.points.len(),
            });
        }
        self.sampling
            .positions(&self.curvenet, posed_pool)
            .map_err(ProfileError::Sampling)
    }

    /// The solver's constraint values for a pose, against the projection pose: f_c (one F per
    /// constraint) and the offset-preserving targets x_c = q + F · (p̆ − q̆).
    pub fn constraints(
        &self,
        posed_samples: &[DVec3],
    ) -> Result<(Vec<DMat3>, Vec<DVec3>), ProfileError> {
        self.constraints_against(&self.rest, posed_samples)
    }

    fn constraints_against(
        &self,
        rest: &RestState,
        posed_samples: &[DVec3],
    ) -> Result<(Vec<DMat3>, Vec<DVec3>), ProfileError> {
        if posed_samples.len() != rest.positions.len() {
            return Err(ProfileError::InputLength {
                what: "posed samples",
                len: posed_samples.len(),
                expected: rest.positions.len(),
            });
        }
        let posed = self.posed_frames(rest, posed_samples)?;
        let gradients = frames::gradients(&rest.frames, &posed).map_err(ProfileError::Frames)?;
        if gradients.len() != rest.offsets.len() {
            return Err(ProfileError::InputLength {
                what: "sample gradients",
                len: gradients.len(),
                expected: rest.offsets.len(),
            });
        }
        let f_c = gradients.constraints();
        let mut x_c = Vec::with_capacity(f_c.len());
        for ((q, offset), (left, right)) in posed_samples
            .iter()
            .zip(&rest.offsets)
            .zip(gradients.left.iter().zip(&gradients.right))
        {
            x_c.push(*q + *left * *offset);
            x_c.push(*q + *right * *offset);
        }
        Ok((f_c, x_c))
    }

    /// The frames of the posed samples, measured against `rest` (the torsion branch nearest
    /// its, and surface normals turned from its where a curve needs one).
    fn posed_frames(
        &self,
        rest: &RestState,
        posed_samples: &[DVec3],
    ) -> Result<Frames, ProfileError> {
        let tangents_posed = sample_tangents(&self.sampling, posed_samples);
        let normal_at = |p: DVec3| -> Option<DVec3> {
            let k = posed_samples.iter().position(|q| *q == p)?;
            let (n, tr, tp) = (rest.normals[k], rest.tangents[k], tangents_posed[k]);
            if tr == DVec3::ZERO || tp == DVec3::ZERO {
                return Some(n);
            }
            Some(smallest_rotation(tr, tp) * n).filter(|n| n.is_finite())
        };
        frames::frames_near(
            &self.topology,
            &self.sampling,
            posed_samples,
            normal_at,
            &rest.frames,
        )
        .map_err(ProfileError::Frames)
    }

    /// What a frame's constraints are built from, for showing how the deformer sees a pose
    /// (the per-side frames at the samples): the posed sample positions and their frames, as
    /// [`ProfileDeformer::deform_layered`] computes them for the same arguments (`layer`:
    /// `incoming` and the rest pose; `None` as [`ProfileDeformer::deform`]).
    pub fn pose_frames(
        &self,
        posed_pool: &[Vec3],
        layer: Option<(&[Vec3], RestMode)>,
    ) -> Result<(Vec<DVec3>, Frames), ProfileError> {
        let posed = self.posed_samples(posed_pool)?;
        let warped = match layer {
            Some((incoming, RestMode::Preceding)) => {
                self.check_frame(self.num_vertices, Some(incoming))?;
                Some(self.warped_rest(&self.welded(incoming))?)
            }
            _ => None,
        };
        let frames = self.posed_frames(warped.as_ref().unwrap_or(&self.rest), &posed)?;
        Ok((posed, frames))
    }

    /// The rest state of a frame whose incoming mesh has vertex positions `incoming`: the bound
    /// samples carried onto that surface and their frames rebuilt there.
    fn warped_rest(&self, incoming: &[Vec3]) -> Result<RestState, ProfileError> {
        let n = self.sample_anchors.len();
        let (mut positions, mut normals, mut offsets) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        // Every anchor was made on the welded bind mesh, whose vertex count `incoming` has.
        for (k, anchor) in self.sample_anchors.iter().enumerate() {
            let surface = anchor.on(incoming);
            let turn = warp::turn(
                self.sample_anchor_normals[k],
                self.sample_triangles[k].triangle_normal(incoming),
            );
            let offset = turn * self.rest.offsets[k];
            positions.push(surface - offset);
            normals.push(turn * self.rest.normals[k]);
            offsets.push(offset);
        }
        let tangents = sample_tangents(&self.sampling, &positions);
        let normal_at = |p: DVec3| -> Option<DVec3> {
            let k = positions.iter().position(|q| *q == p)?;
            Some(normals[k]).filter(|n| *n != DVec3::ZERO)
        };
        let frames = frames::frames_near(
            &self.topology,
            &self.sampling,
            &positions,
            normal_at,
            &self.rest.frames,
        )
        .map_err(ProfileError::Frames)?;
        Ok(RestState {
            positions,
            normals,
            tangents,
            frames,
            offsets,
        })
    }

    /// Deforms the mesh for the posed control points `posed_pool` (same count and order as the
    /// curvenet's `points`), from the projection pose, writing one position per mesh vertex into
    /// `out`.
    pub fn deform(
        &self,
        posed_pool: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<FrameReport, ProfileError> {
        let mut ws = self.workspace.lock().map_err(|_| ProfileError::Poisoned)?;
        self.run(posed_pool, None, out, &mut ws)
    }

    /// As [`ProfileDeformer::deform`], with a caller-owned workspace
    /// ([`ProfileDeformer::workspace`]); the deformed positions in f64 stay in
    /// [`FrameWorkspace::positions`].
    pub fn deform_with(
        &self,
        posed_pool: &[Vec3],
        out: &mut [Vec3],
        ws: &mut FrameWorkspace,
    ) -> Result<FrameReport, ProfileError> {
        self.run(posed_pool, None, out, ws)
    }

    /// Deforms a mesh that earlier deformers already moved to `incoming` (one position per
    /// vertex, in the bind space), with rest pose `mode` (see the module docs), writing into
    /// `out`. `incoming` equal to the bind mesh makes both modes [`ProfileDeformer::deform`].
    pub fn deform_layered(
        &self,
        posed_pool: &[Vec3],
        incoming: &[Vec3],
        mode: RestMode,
        out: &mut [Vec3],
    ) -> Result<FrameReport, ProfileError> {
        let mut ws = self.workspace.lock().map_err(|_| ProfileError::Poisoned)?;
        self.run(posed_pool, Some((incoming, mode)), out, &mut ws)
    }

    /// One frame, as the module docs list its steps, on the welded mesh.
    fn run(
        &self,
        posed_pool: &[Vec3],
        layer: Option<(&[Vec3], RestMode)>,
        out: &mut [Vec3],
        ws: &mut FrameWorkspace,
    ) -> Result<FrameReport, ProfileError> {
        let t0 = Instant::now();
        let given = layer.map(|(incoming, _)| incoming);
        self.check_frame(out.len(), given)?;
        let welded = given.map(|incoming| self.welded(incoming));
        let layer = welded.as_deref().zip(layer.map(|(_, mode)| mode));
        let posed = self.posed_samples(posed_pool)?;
        let (f_c, x_c) = self.frame_constraints(&posed, layer)?;
        let t1 = Instant::now();
        let layer_rest = layer.map(|(incoming, mode)| self.layer_rest(incoming, mode));
        let rest = layer_rest
            .as_ref()
            .map(|(corners, vertices)| RestGeometry { corners, vertices });
        self.solver
            .deform(&f_c, &x_c, rest, ws)
            .map_err(ProfileError::Solve)?;
        self.write_output(ws.positions(), given, out)?;
        Ok(FrameReport {
            constraints: t1 - t0,
            solve: ws.stats(),
            total: t0.elapsed(),
        })
    }

    /// Refuses output or incoming positions for another number of vertices than the mesh's.
    fn check_frame(&self, out: usize, incoming: Option<&[Vec3]>) -> Result<(), ProfileError> {
        for (what, len) in [
            ("output positions", Some(out)),
            ("incoming points", incoming.map(<[Vec3]>::len)),
        ] {
            if let Some(len) = len.filter(|&l| l != self.num_vertices) {
                return Err(ProfileError::InputLength {
                    what,
                    len,
                    expected: self.num_vertices,
                });
            }
        }
        Ok(())
    }

    /// Incoming positions of the mesh as given, on the welded mesh the deformer works on.
    fn welded<'a>(&self, incoming: &'a [Vec3]) -> Cow<'a, [Vec3]> {
        match &self.weld {
            Some(w) => Cow::Owned(w.gather(incoming)),
            None => Cow::Borrowed(incoming),
        }
    }

    /// The solver's f_c and x_c for one frame: the samples' against the frame's rest state (the
    /// bound one, or carried onto the incoming mesh under `preceding`), then the pins'.
    fn frame_constraints(
        &self,
        posed: &[DVec3],
        layer: Option<(&[Vec3], RestMode)>,
    ) -> Result<(Vec<DMat3>, Vec<DVec3>), ProfileError> {
        let warped = match layer {
            Some((incoming, RestMode::Preceding)) => Some(self.warped_rest(incoming)?),
            _ => None,
        };
        let (mut f_c, mut x_c) =
            self.constraints_against(warped.as_ref().unwrap_or(&self.rest), posed)?;
        // Pinned vertices: the identity gradient and where they come in (or stand at rest).
        f_c.extend(self.pins.iter().map(|_| DMat3::IDENTITY));
        match layer {
            Some((incoming, _)) => x_c.extend(reach::pin_targets(&self.pins, incoming)),
            None => x_c.extend_from_slice(&self.pin_rest),
        }
        Ok((f_c, x_c))
    }

    /// The rest corners and vertices of a frame layered on the (welded) `incoming` mesh: the
    /// bound corners under `projection`, the corners carried onto it under `preceding`.
    fn layer_rest(&self, incoming: &[Vec3], mode: RestMode) -> (Vec<DVec3>, Vec<DVec3>) {
        let corners = match mode {
            RestMode::Projection => self.corner_rest.clone(),
            RestMode::Preceding => self.corner_anchors.iter().map(|a| a.on(incoming)).collect(),
        };
        (corners, incoming.iter().map(|p| p.as_dvec3()).collect())
    }

    /// Writes the solved (welded) positions into `out`, one per vertex of the mesh as given.
    fn write_output(
        &self,
        positions: &[DVec3],
        given: Option<&[Vec3]>,
        out: &mut [Vec3],
    ) -> Result<(), ProfileError> {
        if positions.len() != self.num_welded {
            return Err(ProfileError::InputLength {
                what: "solver positions",
                len: positions.len(),
                expected: self.num_welded,
            });
        }
        match &self.weld {
            Some(w) => {
                let welded: Vec<Vec3> = positions.iter().map(|p| p.as_vec3()).collect();
                match given {
                    Some(incoming) => {
                        w.scatter_keeping(&welded, incoming, |v| self.untouched(v as usize), out)
                    }
                    None => w.scatter(&welded, out),
                }
            }
            None => {
                for (o, p) in out.iter_mut().zip(positions) {
                    *o = p.as_vec3();
                }
            }
        }
        Ok(())
    }
}

/// The fan triangle each sample projected into, with its bind-time geometric normal.
fn sample_triangles(samples: &[ProjectedSample], surface: &Surface) -> (Vec<Anchor>, Vec<DVec3>) {
    let mut anchors = Vec::with_capacity(samples.len());
    let mut normals = Vec::with_capacity(samples.len());
    for b in samples {
        // The cut projected every sample onto this surface, so its triangle is one of its own.
        let anchor = Anchor {
            vertices: surface.triangles()[b.triangle],
            weights: b.barycentric,
        };
        normals.push(anchor.triangle_normal(surface.points()));
        anchors.push(anchor);
    }
    (anchors, normals)
}
