//! The cut-mesh system of the profile deformer (de Goes, Sheffler and Fleischer 2022, §4): one
//! factorisation of K = VᵀLV, then per frame a harmonic step for deformation gradients and a
//! Poisson step for positions.
//!
//! **Unknowns and constraints.** Values live on the corners of the cut faces (so they can jump
//! across a curve). A corner either copies an input-mesh vertex value φ_v (the map V) or
//! interpolates constraint values φ_c (the map C): at a curve sample it takes that sample's value
//! on its side, at a segment's crossing of a mesh edge it interpolates linearly between the
//! segment's two samples on the same side. A corner is one or the other, never both, so VᵀC = 0,
//! and every row of V and C sums to one between them (V1 + C1 = 1). Where a mesh vertex lies on
//! the curvenet, all its corners are constraints ("the curvenet wins") and the vertex is not an
//! unknown; [`Corner::on_vertex`] tells the solver which vertex to move with them.
//!
//! **The system.** L_h gathers the per-face Laplacians ([`crate::laplacian`]), K = VᵀL_hV has the
//! input mesh's one-ring sparsity and B = VᵀL_hC couples unknowns to constraints. A mesh component
//! that no constrained corner touches leaves K singular (constants in the kernel); its vertices
//! are *held*: removed from the unknowns and reported at their rest positions (deformation
//! gradient I). No face joins a held vertex to an unknown one, so holding them changes nothing
//! else. K is factored once, symbolic and numeric, with faer's sparse Cholesky in sequential mode
//! (AMD ordering, supernodal, unrelaxed). The per-frame triangular solves are our own, over that
//! factor (`solve/kernel.rs`): faer's solve hands each supernode to its dense kernels, and at 3 or
//! 9 right-hand sides that dispatch costs more than the arithmetic. [`SolveOptions::threads`]
//! lets two threads share the factor's elimination tree, with the same bits as one.
//!
//! **Per frame.**
//! 1. Harmonic step: K f_v = −B f_c for the nine entries of the per-constraint deformation
//!    gradients f_c. Each face's gradient F_f is the plain mean of its corner values
//!    f_h = V f_v + C f_c — the paper averages corner values; G is not involved, since f_h
//!    already is a deformation gradient, not something to differentiate.
//! 2. Deformed rest polygons: corner i of face f gets y = F_f (x̆ᵢ − c̆_f), c̆_f the mean of the
//!    face's rest corners. The paper writes X̆_f F_fᵀ; the two differ by a constant per face,
//!    which L_f annihilates, and centring keeps far-from-origin meshes from cancelling digits.
//! 3. Poisson step: K x_v = −VᵀL_h(C x_c − y_h) for the three coordinates, x_c the per-constraint
//!    target positions (already offset-corrected by the caller).
//!
//! **Corner offsets.** A constrained corner between two samples (an edge crossing, or a mesh vertex
//! the curve passes through) lies off its samples' chord wherever the surface is curved, so C x̆_c
//! alone would not give its rest position. Each such corner carries its offset
//! δ = x̆ − (1 − t)·x̆_a − t·x̆_b ([`Corner::offset`]), and its value in the Poisson step is
//! (1 − t)·x_a + t·x_b + F·δ with F = (1 − t)·F_a + t·F_b, its own harmonic value: the paper's
//! offset-preserving targets, applied per corner. The correction enters the right-hand side as
//! −VᵀL_hΔ (Δ the F·δ per corner) and the output of curve vertices; K is unchanged.
//!
//! With f_c ≡ M and x_c = M x̆_c + t, f_v ≡ M and x_v = M x̆_v + t solve both steps exactly on any
//! mesh (planar or not) because L_h kills constants and C x̆_c + δ reproduces the rest corners.
//! The tests hold the solver to that. Under a [`RestGeometry`] the offsets are measured again on the
//! frame's rest corners, each constraint's rest target read at a corner sitting exactly on it (a
//! sample corner: a = b, t = 0, no offset); a corner whose constraints no such corner reads keeps
//! its projection-pose offset.
//!
//! **Projection vs rest.** L_h and K come from the corner positions given at build time (the
//! projection pose). [`ProfileSolver::poisson`] takes an optional [`RestGeometry`] with the current
//! rest corners and vertices (the skinned surface) for the rest polygons and held vertices; the
//! factorisation is reused.
//!
//! Degenerate cut faces (no area to speak of, [`crate::laplacian::DEGENERATE_AREA_RATIO`]) get
//! the fallback λDᵀD ([`crate::laplacian::edge_laplacian`]) and are listed in
//! [`ProfileSolver::degenerate_faces`]. They keep every exactness property above, since those
//! need only symmetry and constants in the kernel.

mod build;
mod kernel;
mod mesh;
mod sparse;
mod workspace;

pub use mesh::{Corner, CornerSource, CutMesh};
pub use workspace::{FrameStats, FrameWorkspace};

use crate::laplacian::{self, LaplacianError};
use faer::sparse::{SparseColMat, SparseColMatRef};
use glam::{DMat3, DVec3};
use kernel::Layout;
use std::time::{Duration, Instant};

/// Why a cut mesh could not be bound or a frame could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("face_starts must start at 0, never decrease and end at the {corners} corners")]
    BadFaceStarts { corners: usize },
    #[error("more vertices or constraints than 32-bit indices can name")]
    TooLarge,
    #[error("face {face} has {count} corners; a face needs at least 3")]
    FaceTooSmall { face: usize, count: usize },
    #[error("vertex {vertex} has a non-finite rest position")]
    NonFiniteVertex { vertex: usize },
    #[error("face {face}, corner {corner}: non-finite rest position or offset")]
    NonFiniteCorner { face: usize, corner: usize },
    #[error(
        "face {face}, corner {corner}: vertex {vertex} is out of range for {vertices} vertices"
    )]
    VertexOutOfRange {
        face: usize,
        corner: usize,
        vertex: u32,
        vertices: usize,
    },
    #[error("face {face}, corner {corner}: constraint {constraint} is out of range for {constraints} constraints")]
    ConstraintOutOfRange {
        face: usize,
        corner: usize,
        constraint: u32,
        constraints: usize,
    },
    #[error("face {face}, corner {corner}: interpolation parameter {t} is not in [0, 1]")]
    BadInterpolation { face: usize, corner: usize, t: f64 },
    #[error("face {face}, corner {corner}: a vertex corner's on_vertex names another vertex")]
    OnVertexMismatch { face: usize, corner: usize },
    #[error("vertex {vertex} is both an unknown (a vertex corner) and on the curvenet (a constrained corner stands on it); the curvenet must win at every corner")]
    MixedVertex { vertex: usize },
    #[error("lambda = {lambda}: must be finite and greater than 0")]
    InvalidLambda { lambda: f64 },
    #[error("face {face}: {source}")]
    Laplacian { face: usize, source: LaplacianError },
    #[error("{what} has {len} entries, expected {expected}")]
    InputLength {
        what: &'static str,
        len: usize,
        expected: usize,
    },
    #[error("{what}[{index}] is not finite")]
    NonFiniteInput { what: &'static str, index: usize },
    #[error("K = VᵀLV is not numerically positive definite (pivot {pivot}); the cut mesh is likely degenerate")]
    NotPositiveDefinite { pivot: usize },
    #[error("sparse linear algebra failed: {0}")]
    Faer(String),
    #[error("this workspace was made for a different solver")]
    WorkspaceMismatch,
}

/// Build-time settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveOptions {
    /// Weight of the polygon Laplacian's stabilising term.
    pub lambda: f64,
    /// Threads for the per-frame triangular solves: 1 (the default) solves on the calling
    /// thread; 2 or more solves the two halves of the factor's elimination tree side by side
    /// (rayon's pool), with the same bits as one thread. The build is always sequential.
    pub threads: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            lambda: laplacian::DEFAULT_LAMBDA,
            threads: 1,
        }
    }
}

/// What a mesh vertex is to the solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexRole {
    /// Unknown number `0` (its row and column in K).
    Unknown(usize),
    /// On the curvenet: moved with its constrained corners.
    Curve,
    /// In a component no constraint reaches, or in no face at all: kept at rest.
    Held,
}

/// Timings and sizes of the build.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Per-face Laplacians, K and B.
    pub assembly: Duration,
    /// Fill-reducing ordering and symbolic Cholesky.
    pub symbolic: Duration,
    /// Numeric Cholesky.
    pub numeric: Duration,
    /// Non-zeros in K (both triangles).
    pub k_nnz: usize,
    /// Stored values of the Cholesky factor.
    pub factor_nnz: usize,
}

/// The rest pose of a frame when it differs from the projection pose the solver was built in.
#[derive(Clone, Copy, Debug)]
pub struct RestGeometry<'a> {
    /// One position per corner, in [`CutMesh::corners`] order.
    pub corners: &'a [DVec3],
    /// One position per input-mesh vertex (held vertices take these).
    pub vertices: &'a [DVec3],
}

/// A corner's source with the unknown numbering resolved.
#[derive(Clone, Copy, Debug)]
enum Source {
    Unknown(usize),
    Held,
    Constraint { a: usize, b: usize, t: f64 },
}

/// The bound cut mesh: per-face Laplacians, K, B and the Cholesky factor of K.
#[derive(Debug)]
pub struct ProfileSolver {
    num_vertices: usize,
    num_constraints: usize,
    face_starts: Vec<usize>,
    sources: Vec<Source>,
    corner_rest: Vec<DVec3>,
    vertex_rest: Vec<DVec3>,
    /// Face f's L_f is `lap[lap_starts[f]..lap_starts[f + 1]]`, row-major.
    lap_starts: Vec<usize>,
    lap: Vec<f64>,
    face_has_unknown: Vec<bool>,
    /// Per corner of an unknown, Σ_k L_f[i][k] (x̆_k − c̆_f) in the projection pose; zero elsewhere.
    rest_moments: Vec<DVec3>,
    roles: Vec<VertexRole>,
    unknown_vertices: Vec<u32>,
    /// Constrained corners other than plain sample corners.
    offsets: Vec<OffsetCorner>,
    /// Per constraint, a corner sitting exactly at it (where its rest target is read in another
    /// rest pose), or `usize::MAX`.
    representative: Vec<usize>,
    /// Per corner, its index in `offsets`, or `usize::MAX`.
    offset_of: Vec<usize>,
    /// Corners standing on curve vertex v: `curve_corners[curve_starts[v]..curve_starts[v + 1]]`.
    curve_starts: Vec<usize>,
    curve_corners: Vec<usize>,
    held: Vec<u32>,
    degenerate_faces: Vec<usize>,
    k: SparseColMat<usize, f64>,
    b: SparseColMat<usize, f64>,
    factor: Option<Factor>,
    split: bool,
    stats: BuildStats,
}

/// A constrained corner whose target is corrected by F·offset: one standing off its constraints
/// (in the projection pose, or possibly in another rest pose).
#[derive(Clone, Copy, Debug)]
struct OffsetCorner {
    corner: usize,
    face: usize,
    /// Its position within the face.
    local: usize,
    a: usize,
    b: usize,
    t: f64,
    offset: DVec3,
}

#[derive(Debug)]
struct Factor {
    values: Vec<f64>,
    layout: Layout,
}

impl ProfileSolver {
    /// Binds a cut mesh: validates it, assembles L_h, K and B, finds held vertices and factors K.
    pub fn new(mesh: &CutMesh, options: &SolveOptions) -> Result<ProfileSolver, SolveError> {
        let lambda = options.lambda;
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(SolveError::InvalidLambda { lambda });
        }
        mesh.validate()?;
        let t0 = Instant::now();
        let roles = build::vertex_roles(mesh)?;
        let sources = build::corner_sources(mesh, &roles.roles);
        let offsets = build::offset_corners(mesh);
        let (curve_starts, curve_corners) = build::curve_corners(mesh);
        let n_u = roles.unknown_vertices.len();
        let assembly = build::assemble(mesh, &sources, lambda, n_u)?;
        let mut stats = BuildStats {
            assembly: t0.elapsed(),
            k_nnz: assembly.k.compute_nnz(),
            ..BuildStats::default()
        };
        let factor = build::factor(&assembly.k, &mut stats)?;
        Ok(ProfileSolver {
            num_vertices: mesh.vertex_rest.len(),
            num_constraints: mesh.num_constraints,
            face_starts: mesh.face_starts.clone(),
            sources,
            corner_rest: mesh.corners.iter().map(|c| c.rest).collect(),
            vertex_rest: mesh.vertex_rest.clone(),
            lap_starts: assembly.lap_starts,
            lap: assembly.lap,
            face_has_unknown: assembly.face_has_unknown,
            rest_moments: assembly.rest_moments,
            roles: roles.roles,
            unknown_vertices: roles.unknown_vertices,
            offsets: offsets.offsets,
            representative: offsets.representative,
            offset_of: offsets.offset_of,
            curve_starts,
            curve_corners,
            held: roles.held,
            degenerate_faces: assembly.degenerate_faces,
            k: assembly.k,
            b: assembly.b,
            factor,
            split: options.threads >= 2,
            stats,
        })
    }

    /// n_v, the input mesh's vertex count.
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// n_c.
    pub fn num_constraints(&self) -> usize {
        self.num_constraints
    }

    pub fn num_faces(&self) -> usize {
        self.face_starts.len().saturating_sub(1)
    }

    /// The number of corners, n_h.
    pub fn num_corners(&self) -> usize {
        self.sources.len()
    }

    /// The size of K.
    pub fn num_unknowns(&self) -> usize {
        self.unknown_vertices.len()
    }

    /// Unknown i is mesh vertex `unknown_vertices()[i]`.
    pub fn unknown_vertices(&self) -> &[u32] {
        &self.unknown_vertices
    }

    /// What vertex v is to the solver; `None` out of range.
    pub fn vertex_role(&self, v: usize) -> Option<VertexRole> {
        self.roles.get(v).copied()
    }

    /// Vertices kept at rest: in components no constraint reaches, or in no face.
    pub fn held_vertices(&self) -> &[u32] {
        &self.held
    }

    /// Faces that got the λDᵀD fallback.
    pub fn degenerate_faces(&self) -> &[usize] {
        &self.degenerate_faces
    }

    /// K = VᵀL_hV over the unknowns, both triangles stored.
    pub fn stiffness(&self) -> SparseColMatRef<'_, usize, f64> {
        self.k.as_ref()
    }

    /// B = VᵀL_hC, unknowns × constraints.
    pub fn coupling(&self) -> SparseColMatRef<'_, usize, f64> {
        self.b.as_ref()
    }

    /// L_f of face f, row-major.
    pub fn face_laplacian(&self, f: usize) -> Option<&[f64]> {
        let start = *self.lap_starts.get(f)?;
        let end = *self.lap_starts.get(f + 1)?;
        self.lap.get(start..end)
    }

    pub fn build_stats(&self) -> BuildStats {
        self.stats
    }

    /// Column c of B: (unknown, value) pairs.
    fn coupling_of(&self, c: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let b = self.b.as_ref();
        b.row_idx_of_col_raw(c)
            .iter()
            .copied()
            .zip(b.val_of_col(c).iter().copied())
    }

    /// Step (a), the harmonic step. `f_c` holds one deformation gradient per constraint. Fills
    /// the workspace's face gradients (F_f) and vertex gradients (unknowns: f_v; curve vertices:
    /// the mean of their corners' values; held: I).
    pub fn harmonic(&self, f_c: &[DMat3], ws: &mut FrameWorkspace) -> Result<(), SolveError> {
        self.check_workspace(ws)?;
        check_input("f_c", f_c.len(), self.num_constraints)?;
        if let Some(index) = f_c.iter().position(|m| !m.is_finite()) {
            return Err(SolveError::NonFiniteInput { what: "f_c", index });
        }
        ws.harmonic_done = false;
        let t0 = Instant::now();
        let rhs = &mut ws.gradients;
        rhs.fill([0.0; 9]);
        self.subtract_coupling9(f_c, rhs);
        let t1 = Instant::now();
        self.solve9(rhs, &mut ws.lanes)?;
        ws.stats.harmonic_solve = t1.elapsed();

        self.face_gradients(f_c, rhs, &mut ws.face_gradients);
        for (slot, o) in ws.offset_gradients.iter_mut().zip(&self.offsets) {
            *slot = between(f_c, o.a, o.b, o.t);
        }
        self.vertex_gradients(f_c, rhs, &mut ws.vertex_gradients);
        ws.harmonic_done = true;
        ws.stats.harmonic = t0.elapsed();
        Ok(())
    }

    /// Steps (b) and (c): deformed rest polygons from the face gradients of the last
    /// [`ProfileSolver::harmonic`] call on this workspace, then the Poisson step for the
    /// per-constraint targets `x_c`. `rest` replaces the projection pose's corners and vertices
    /// when the frame's rest surface differs. Fills the workspace's positions.
    pub fn poisson(
        &self,
        x_c: &[DVec3],
        rest: Option<RestGeometry<'_>>,
        ws: &mut FrameWorkspace,
    ) -> Result<(), SolveError> {
        self.check_workspace(ws)?;
        if !ws.harmonic_done {
            return Err(SolveError::WorkspaceMismatch);
        }
        check_input("x_c", x_c.len(), self.num_constraints)?;
        if let Some(index) = x_c.iter().position(|p| !p.is_finite()) {
            return Err(SolveError::NonFiniteInput { what: "x_c", index });
        }
        let (corner_rest, vertex_rest) = match rest {
            Some(r) => self.checked_rest(r)?,
            None => (&self.corner_rest[..], &self.vertex_rest[..]),
        };
        let projection = rest.is_none();
        let t0 = Instant::now();
        let rhs = &mut ws.coordinates;
        rhs.fill([0.0; 3]);
        // −VᵀL_h(C x_c + Δ − y_h) in three parts: −B x_c, +VᵀL_h y_h and −VᵀL_hΔ.
        self.subtract_coupling3(x_c, rhs);
        self.add_rest_polygons(&ws.face_gradients, corner_rest, projection, rhs);
        self.offset_values(
            &ws.offset_gradients,
            corner_rest,
            projection,
            &mut ws.offset_values,
        );
        self.subtract_offsets(&ws.offset_values, rhs);
        let t1 = Instant::now();
        self.solve3(rhs, &mut ws.lanes)?;
        ws.stats.poisson_solve = t1.elapsed();

        self.positions(x_c, vertex_rest, rhs, &ws.offset_values, &mut ws.positions);
        ws.stats.poisson = t0.elapsed();
        Ok(())
    }

    /// One frame: [`ProfileSolver::harmonic`] then [`ProfileSolver::poisson`]. The deformed
    /// vertices are in [`FrameWorkspace::positions`].
    pub fn deform(
        &self,
        f_c: &[DMat3],
        x_c: &[DVec3],
        rest: Option<RestGeometry<'_>>,
        ws: &mut FrameWorkspace,
    ) -> Result<(), SolveError> {
        self.harmonic(f_c, ws)?;
        self.poisson(x_c, rest, ws)
    }
}

/// The phases of the per-frame steps ([`ProfileSolver::harmonic`], [`ProfileSolver::poisson`]).
impl ProfileSolver {
    /// rhs −= B f_c, nine entries a row (the columns of each f_c, as `to_cols_array` lays them).
    fn subtract_coupling9(&self, f_c: &[DMat3], rhs: &mut [[f64; 9]]) {
        for (c, fc) in f_c.iter().enumerate() {
            let fc = fc.to_cols_array();
            for (r, val) in self.coupling_of(c) {
                let row = &mut rhs[r];
                for (x, f) in row.iter_mut().zip(&fc) {
                    *x -= val * f;
                }
            }
        }
    }

    /// Each face's F_f: the plain mean of its corner values, from the solved unknowns `f_v`.
    fn face_gradients(&self, f_c: &[DMat3], f_v: &[[f64; 9]], out: &mut [DMat3]) {
        for (f, w) in self.face_starts.windows(2).enumerate() {
            let mut sum = DMat3::ZERO;
            for s in &self.sources[w[0]..w[1]] {
                sum += match *s {
                    Source::Unknown(u) => DMat3::from_cols_array(&f_v[u]),
                    Source::Held => DMat3::IDENTITY,
                    Source::Constraint { a, b, t } => between(f_c, a, b, t),
                };
            }
            out[f] = sum * (1.0 / (w[1] - w[0]) as f64);
        }
    }

    /// Each mesh vertex's gradient: its unknown's, the mean of its corners' on the curve, I held.
    fn vertex_gradients(&self, f_c: &[DMat3], f_v: &[[f64; 9]], out: &mut [DMat3]) {
        for (v, role) in self.roles.iter().enumerate() {
            out[v] = match *role {
                VertexRole::Unknown(u) => DMat3::from_cols_array(&f_v[u]),
                VertexRole::Held => DMat3::IDENTITY,
                VertexRole::Curve => {
                    let hs = &self.curve_corners[self.curve_starts[v]..self.curve_starts[v + 1]];
                    let mut sum = DMat3::ZERO;
                    for &h in hs {
                        if let Source::Constraint { a, b, t } = self.sources[h] {
                            sum += between(f_c, a, b, t);
                        }
                    }
                    sum * (1.0 / hs.len().max(1) as f64)
                }
            };
        }
    }

    /// A frame's own rest pose, checked: one finite position per corner and per vertex.
    fn checked_rest<'r>(
        &self,
        r: RestGeometry<'r>,
    ) -> Result<(&'r [DVec3], &'r [DVec3]), SolveError> {
        check_input("rest corners", r.corners.len(), self.num_corners())?;
        check_input("rest vertices", r.vertices.len(), self.num_vertices)?;
        if let Some(index) = r.corners.iter().position(|p| !p.is_finite()) {
            return Err(SolveError::NonFiniteInput {
                what: "rest corners",
                index,
            });
        }
        if let Some(index) = r.vertices.iter().position(|p| !p.is_finite()) {
            return Err(SolveError::NonFiniteInput {
                what: "rest vertices",
                index,
            });
        }
        Ok((r.corners, r.vertices))
    }

    /// rhs −= B x_c.
    fn subtract_coupling3(&self, x_c: &[DVec3], rhs: &mut [[f64; 3]]) {
        for (c, xc) in x_c.iter().enumerate() {
            for (r, val) in self.coupling_of(c) {
                let row = &mut rhs[r];
                row[0] -= val * xc.x;
                row[1] -= val * xc.y;
                row[2] -= val * xc.z;
            }
        }
    }

    /// rhs += VᵀL_h y_h, face by face; faces without unknowns contribute nothing. Row i of L_f Y_f
    /// is F_f Σ_k L_f[i][k] (x̆_k − c̆_f): the sum is fixed in the projection pose
    /// (`rest_moments`) and formed afresh for another rest pose (`corner_rest`).
    fn add_rest_polygons(
        &self,
        face_gradients: &[DMat3],
        corner_rest: &[DVec3],
        projection: bool,
        rhs: &mut [[f64; 3]],
    ) {
        for (f, w) in self.face_starts.windows(2).enumerate() {
            if !self.face_has_unknown[f] {
                continue;
            }
            let ff = face_gradients[f];
            let lf = &self.lap[self.lap_starts[f]..self.lap_starts[f + 1]];
            let xs = &corner_rest[w[0]..w[1]];
            let centre = if projection {
                DVec3::ZERO
            } else {
                laplacian::centroid(xs)
            };
            for (i, s) in self.sources[w[0]..w[1]].iter().enumerate() {
                let Source::Unknown(u) = *s else { continue };
                let moment = if projection {
                    self.rest_moments[w[0] + i]
                } else {
                    rest_moment(lf, i, xs, centre)
                };
                let r = ff * moment;
                let row = &mut rhs[u];
                row[0] += r.x;
                row[1] += r.y;
                row[2] += r.z;
            }
        }
    }

    /// Each offset corner's F·δ, δ measured again in another rest pose where its constraints'
    /// rest targets can be read (else the projection pose's).
    fn offset_values(
        &self,
        offset_gradients: &[DMat3],
        corner_rest: &[DVec3],
        projection: bool,
        out: &mut [DVec3],
    ) {
        let read = |c: usize| {
            let h = self.representative[c];
            (h != usize::MAX).then(|| corner_rest[h])
        };
        for ((slot, o), f) in out.iter_mut().zip(&self.offsets).zip(offset_gradients) {
            let delta = match (projection, read(o.a), read(o.b)) {
                (false, Some(ra), Some(rb)) => corner_rest[o.corner] - ra.lerp(rb, o.t),
                _ => o.offset,
            };
            *slot = *f * delta;
        }
    }

    /// rhs −= VᵀL_hΔ: each offset corner's value spread over the unknowns of its face.
    fn subtract_offsets(&self, offset_values: &[DVec3], rhs: &mut [[f64; 3]]) {
        for (o, delta) in self.offsets.iter().zip(offset_values) {
            if !self.face_has_unknown[o.face] {
                continue;
            }
            let (start, end) = (self.face_starts[o.face], self.face_starts[o.face + 1]);
            let n = end - start;
            let lf = &self.lap[self.lap_starts[o.face]..self.lap_starts[o.face + 1]];
            for (i, s) in self.sources[start..end].iter().enumerate() {
                let Source::Unknown(u) = *s else { continue };
                let l = lf[i * n + o.local];
                let row = &mut rhs[u];
                row[0] -= l * delta.x;
                row[1] -= l * delta.y;
                row[2] -= l * delta.z;
            }
        }
    }

    /// Each mesh vertex's position: its unknown's (`x_v`, solved), its rest position held, or on
    /// the curve the mean of its corners' targets (offsets included).
    fn positions(
        &self,
        x_c: &[DVec3],
        vertex_rest: &[DVec3],
        x_v: &[[f64; 3]],
        offset_values: &[DVec3],
        out: &mut [DVec3],
    ) {
        for (v, role) in self.roles.iter().enumerate() {
            out[v] = match *role {
                VertexRole::Unknown(u) => DVec3::from_array(x_v[u]),
                VertexRole::Held => vertex_rest[v],
                VertexRole::Curve => {
                    let hs = &self.curve_corners[self.curve_starts[v]..self.curve_starts[v + 1]];
                    let mut sum = DVec3::ZERO;
                    for &h in hs {
                        if let Source::Constraint { a, b, t } = self.sources[h] {
                            sum += between(x_c, a, b, t);
                        }
                        if self.offset_of[h] != usize::MAX {
                            sum += offset_values[self.offset_of[h]];
                        }
                    }
                    sum / hs.len().max(1) as f64
                }
            };
        }
    }
}

/// A constraint corner's value between constraints `a` and `b`: (1 − t)·v_a + t·v_b.
fn between<T>(v: &[T], a: usize, b: usize, t: f64) -> T
where
    T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    v[a] * (1.0 - t) + v[b] * t
}

/// Σ_k L_f[i][k] (x_k − centre) for corner i of a face with corners `xs` and row-major L_f.
fn rest_moment(lf: &[f64], i: usize, xs: &[DVec3], centre: DVec3) -> DVec3 {
    let m = xs.len();
    lf[i * m..(i + 1) * m]
        .iter()
        .zip(xs)
        .fold(DVec3::ZERO, |acc, (l, x)| acc + (*x - centre) * *l)
}

fn check_input(what: &'static str, len: usize, expected: usize) -> Result<(), SolveError> {
    if len == expected {
        Ok(())
    } else {
        Err(SolveError::InputLength {
            what,
            len,
            expected,
        })
    }
}

#[cfg(test)]
mod tests;
