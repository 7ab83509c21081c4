//! The per-frame buffers of [`ProfileSolver`]: right-hand sides, the lanes of the triangular
//! solves, and the frame's results.

use super::kernel::Lane;
use super::{ProfileSolver, SolveError};
use glam::{DMat3, DVec3};
use std::time::Duration;

/// Timings of the last frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// The harmonic step: right-hand sides, the solve with 9 columns, face and vertex gradients.
    pub harmonic: Duration,
    /// Of which the triangular solves.
    pub harmonic_solve: Duration,
    /// The Poisson step: rest polygons, right-hand sides, the solve with 3 columns, positions.
    pub poisson: Duration,
    /// Of which the triangular solves.
    pub poisson_solve: Duration,
}

/// Per-frame buffers and results, made by [`ProfileSolver::workspace`].
pub struct FrameWorkspace {
    /// Harmonic right-hand sides and solutions, one row per unknown in permuted order.
    pub(super) gradients: Vec<[f64; 9]>,
    /// Poisson right-hand sides and solutions, likewise.
    pub(super) coordinates: Vec<[f64; 3]>,
    /// `None` without unknowns: nothing to solve.
    pub(super) lanes: Option<Lanes>,
    pub(super) positions: Vec<DVec3>,
    pub(super) vertex_gradients: Vec<DMat3>,
    pub(super) face_gradients: Vec<DMat3>,
    /// The interpolated constraint gradient F of each offset corner, from the last harmonic step.
    pub(super) offset_gradients: Vec<DMat3>,
    /// F·δ per offset corner, from the last Poisson step.
    pub(super) offset_values: Vec<DVec3>,
    pub(super) stats: FrameStats,
    pub(super) harmonic_done: bool,
}

impl std::fmt::Debug for FrameWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameWorkspace")
            .field("unknowns", &self.gradients.len())
            .field("vertices", &self.positions.len())
            .field("faces", &self.face_gradients.len())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl FrameWorkspace {
    /// Deformed input-mesh vertices from the last Poisson step.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Per input-mesh vertex deformation gradients from the last harmonic step.
    pub fn vertex_gradients(&self) -> &[DMat3] {
        &self.vertex_gradients
    }

    /// F_f per cut face from the last harmonic step.
    pub fn face_gradients(&self) -> &[DMat3] {
        &self.face_gradients
    }

    pub fn stats(&self) -> FrameStats {
        self.stats
    }
}

impl ProfileSolver {
    /// Buffers for [`ProfileSolver::deform`], sized for this solver; make one and reuse it.
    pub fn workspace(&self) -> Result<FrameWorkspace, SolveError> {
        let n_u = self.num_unknowns();
        let lanes = self.factor.as_ref().map(|f| Lanes {
            nine: Lane::new(&f.layout),
            three: Lane::new(&f.layout),
        });
        Ok(FrameWorkspace {
            gradients: vec![[0.0; 9]; n_u],
            coordinates: vec![[0.0; 3]; n_u],
            lanes,
            positions: vec![DVec3::ZERO; self.num_vertices],
            vertex_gradients: vec![DMat3::IDENTITY; self.num_vertices],
            face_gradients: vec![DMat3::IDENTITY; self.num_faces()],
            offset_gradients: vec![DMat3::IDENTITY; self.offsets.len()],
            offset_values: vec![DVec3::ZERO; self.offsets.len()],
            stats: FrameStats::default(),
            harmonic_done: false,
        })
    }

    pub(super) fn check_workspace(&self, ws: &FrameWorkspace) -> Result<(), SolveError> {
        let n_u = self.num_unknowns();
        let fits = ws.gradients.len() == n_u
            && ws.coordinates.len() == n_u
            && ws.positions.len() == self.num_vertices
            && ws.vertex_gradients.len() == self.num_vertices
            && ws.face_gradients.len() == self.num_faces()
            && ws.offset_values.len() == self.offsets.len()
            && ws.offset_gradients.len() == self.offsets.len();
        if fits {
            Ok(())
        } else {
            Err(SolveError::WorkspaceMismatch)
        }
    }

    /// Solves K x = b in place for the nine harmonic columns, one row per unknown.
    pub(super) fn solve9(
        &self,
        rows: &mut [[f64; 9]],
        lanes: &mut Option<Lanes>,
    ) -> Result<(), SolveError> {
        let Some(factor) = &self.factor else {
            return Ok(());
        };
        let (layout, values) = (&factor.layout, &factor.values[..]);
        let done = lanes
            .as_mut()
            .is_some_and(|l| layout.solve_unpermuted(values, rows, &mut l.nine, self.split));
        solved(done)
    }

    /// Solves K x = b in place for the three Poisson columns.
    pub(super) fn solve3(
        &self,
        rows: &mut [[f64; 3]],
        lanes: &mut Option<Lanes>,
    ) -> Result<(), SolveError> {
        let Some(factor) = &self.factor else {
            return Ok(());
        };
        let (layout, values) = (&factor.layout, &factor.values[..]);
        let done = lanes
            .as_mut()
            .is_some_and(|l| layout.solve_unpermuted(values, rows, &mut l.three, self.split));
        solved(done)
    }
}

/// Buffers for the triangular solves of each step.
#[derive(Debug)]
pub(super) struct Lanes {
    nine: Lane<9>,
    three: Lane<3>,
}

fn solved(done: bool) -> Result<(), SolveError> {
    if done {
        Ok(())
    } else {
        Err(SolveError::WorkspaceMismatch)
    }
}
