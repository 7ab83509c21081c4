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
//! can split the columns over two threads.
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
//! The tests hold the solver to that. Under a [`RestPose`] the offsets are measured again on the
//! frame's rest corners, each constraint's rest target read at a corner sitting exactly on it (a
//! sample corner: a = b, t = 0, no offset); a corner whose constraints no such corner reads keeps
//! its projection-pose offset.
//!
//! **Projection vs rest.** L_h and K come from the corner positions given at build time (the
//! projection pose). [`ProfileSolver::poisson`] takes an optional [`RestPose`] with the current
//! rest corners and vertices (the skinned surface) for the rest polygons and held vertices; the
//! factorisation is reused.
//!
//! Degenerate cut faces (no area to speak of, [`crate::laplacian::DEGENERATE_AREA_RATIO`]) get
//! the fallback λDᵀD ([`crate::laplacian::edge_laplacian`]) and are listed in
//! [`ProfileSolver::degenerate_faces`]. They keep every exactness property above, since those
//! need only symmetry and constants in the kernel.

mod kernel;
mod mesh;
mod sparse;

pub use mesh::{Corner, CornerSource, CutMesh};

use crate::laplacian::{self, LaplacianError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Par, Side};
use glam::{DMat3, DVec3};
use kernel::{Lane, Layout};
use sparse::sparse;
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
    /// thread; 2 or more splits the right-hand sides into two column groups (5 + 4 and 2 + 1)
    /// solved side by side against the shared factor. The build is always sequential.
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

/// The rest pose of a frame when it differs from the projection pose the solver was built in.
#[derive(Clone, Copy, Debug)]
pub struct RestPose<'a> {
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

/// Minimal union–find over vertices, to find the components no constraint reaches.
struct Components {
    parent: Vec<usize>,
}

impl Components {
    fn new(n: usize) -> Components {
        Components {
            parent: (0..n).collect(),
        }
    }

    fn find(&mut self, mut v: usize) -> usize {
        while let Some(&p) = self.parent.get(v) {
            if p == v {
                break;
            }
            let gp = self.parent.get(p).copied().unwrap_or(p);
            if let Some(slot) = self.parent.get_mut(v) {
                *slot = gp;
            }
            v = gp;
        }
        v
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            if let Some(slot) = self.parent.get_mut(ra) {
                *slot = rb;
            }
        }
    }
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
        let n_v = mesh.vertex_rest.len();
        let n_c = mesh.num_constraints;
        let n_faces = mesh.num_faces();

        // Which vertices are unknowns: those with a vertex corner, in a component that some
        // constrained corner touches. The validation above makes every index below in range.
        let mut comps = Components::new(n_v);
        let mut has_vertex_corner = vec![false; n_v];
        let mut on_curve = vec![false; n_v];
        for w in mesh.face_starts.windows(2) {
            let face = &mesh.corners[w[0]..w[1]];
            let mut first = None;
            for c in face {
                match c.source {
                    CornerSource::Vertex(v) => {
                        let v = v as usize;
                        has_vertex_corner[v] = true;
                        match first {
                            None => first = Some(v),
                            Some(f) => comps.union(f, v),
                        }
                    }
                    CornerSource::Constraint { .. } => {
                        if let Some(v) = c.on_vertex {
                            on_curve[v as usize] = true;
                        }
                    }
                }
            }
        }
        if let Some(vertex) = (0..n_v).find(|&v| has_vertex_corner[v] && on_curve[v]) {
            return Err(SolveError::MixedVertex { vertex });
        }
        let mut constrained_root = vec![false; n_v];
        for w in mesh.face_starts.windows(2) {
            let face = &mesh.corners[w[0]..w[1]];
            let constrained = face
                .iter()
                .any(|c| matches!(c.source, CornerSource::Constraint { .. }));
            let vertex = face.iter().find_map(|c| match c.source {
                CornerSource::Vertex(v) => Some(v as usize),
                CornerSource::Constraint { .. } => None,
            });
            if let (true, Some(v)) = (constrained, vertex) {
                let r = comps.find(v);
                constrained_root[r] = true;
            }
        }
        let mut roles = vec![VertexRole::Held; n_v];
        let mut unknown_vertices = Vec::new();
        let mut held = Vec::new();
        for v in 0..n_v {
            if has_vertex_corner[v] && constrained_root[comps.find(v)] {
                roles[v] = VertexRole::Unknown(unknown_vertices.len());
                unknown_vertices.push(v as u32);
            } else if on_curve[v] {
                roles[v] = VertexRole::Curve;
            } else {
                held.push(v as u32);
            }
        }
        let n_u = unknown_vertices.len();

        let sources: Vec<Source> = mesh
            .corners
            .iter()
            .map(|c| match c.source {
                CornerSource::Vertex(v) => match roles[v as usize] {
                    VertexRole::Unknown(u) => Source::Unknown(u),
                    _ => Source::Held,
                },
                CornerSource::Constraint { a, b, t } => Source::Constraint {
                    a: a as usize,
                    b: b as usize,
                    t,
                },
            })
            .collect();

        let mut offsets = Vec::new();
        let mut offset_of = vec![usize::MAX; mesh.corners.len()];
        let mut representative = vec![usize::MAX; n_c];
        for (face, w) in mesh.face_starts.windows(2).enumerate() {
            for (local, c) in mesh.corners[w[0]..w[1]].iter().enumerate() {
                if let CornerSource::Constraint { a, b, t } = c.source {
                    let at_sample = a == b && t == 0.0 && c.offset == DVec3::ZERO;
                    if at_sample {
                        let slot = &mut representative[a as usize];
                        if *slot == usize::MAX {
                            *slot = w[0] + local;
                        }
                    } else {
                        offset_of[w[0] + local] = offsets.len();
                        offsets.push(OffsetCorner {
                            corner: w[0] + local,
                            face,
                            local,
                            a: a as usize,
                            b: b as usize,
                            t,
                            offset: c.offset,
                        });
                    }
                }
            }
        }

        let mut curve_starts = vec![0usize; n_v + 1];
        for c in &mesh.corners {
            if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
                curve_starts[v as usize + 1] += 1;
            }
        }
        for v in 0..n_v {
            curve_starts[v + 1] += curve_starts[v];
        }
        let mut fill = curve_starts.clone();
        let mut curve_corners = vec![0usize; curve_starts[n_v]];
        for (h, c) in mesh.corners.iter().enumerate() {
            if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
                let slot = &mut fill[v as usize];
                curve_corners[*slot] = h;
                *slot += 1;
            }
        }

        // Per-face Laplacians, K and B.
        let mut lap_starts = Vec::with_capacity(n_faces + 1);
        lap_starts.push(0);
        // Sized up front: growing these by doubling copied and page-faulted tens of megabytes on
        // a 94k-vertex mesh, a good part of the assembly time.
        let lap_len: usize = mesh
            .face_starts
            .windows(2)
            .map(|w| (w[1] - w[0]).pow(2))
            .sum();
        let mut lap = Vec::with_capacity(lap_len);
        let mut face_has_unknown = Vec::with_capacity(n_faces);
        let mut rest_moments = Vec::with_capacity(mesh.corners.len());
        let mut degenerate_faces = Vec::new();
        let mut k_triplets = Vec::with_capacity(lap_len);
        let mut b_triplets = Vec::new();
        let mut lf = Vec::new();
        let mut grad = Vec::new();
        let mut x = Vec::new();
        for (face, w) in mesh.face_starts.windows(2).enumerate() {
            let corners = &mesh.corners[w[0]..w[1]];
            let srcs = &sources[w[0]..w[1]];
            let n = corners.len();
            x.clear();
            x.extend(corners.iter().map(|c| c.rest));
            match laplacian::polygon_laplacian_into(&x, lambda, &mut lf, &mut grad) {
                Ok(_) => {}
                Err(LaplacianError::Degenerate { .. }) => {
                    lf = laplacian::edge_laplacian(n, lambda);
                    degenerate_faces.push(face);
                }
                Err(source) => return Err(SolveError::Laplacian { face, source }),
            }
            let mut any_unknown = false;
            for (i, si) in srcs.iter().enumerate() {
                let Source::Unknown(ui) = *si else { continue };
                any_unknown = true;
                for (k, sk) in srcs.iter().enumerate() {
                    let l = lf[i * n + k];
                    match *sk {
                        Source::Unknown(uk) => k_triplets.push(Triplet::new(ui, uk, l)),
                        Source::Held => {}
                        Source::Constraint { a, b, t } => {
                            b_triplets.push(Triplet::new(ui, a, l * (1.0 - t)));
                            b_triplets.push(Triplet::new(ui, b, l * t));
                        }
                    }
                }
            }
            face_has_unknown.push(any_unknown);
            let centre = laplacian::centroid(&x);
            for (i, si) in srcs.iter().enumerate() {
                rest_moments.push(match si {
                    Source::Unknown(_) => rest_moment(&lf, i, &x, centre),
                    _ => DVec3::ZERO,
                });
            }
            lap.extend_from_slice(&lf);
            lap_starts.push(lap.len());
        }
        let k = sparse(n_u, n_u, &k_triplets)?;
        let b = sparse(n_u, n_c, &b_triplets)?;
        drop(k_triplets);
        drop(b_triplets);
        let assembly = t0.elapsed();

        let mut stats = BuildStats {
            assembly,
            k_nnz: k.compute_nnz(),
            ..BuildStats::default()
        };
        let factor = if n_u == 0 {
            None
        } else {
            let t1 = Instant::now();
            // Always supernodal, since the solve kernel reads that layout, and without relaxed
            // supernodes: merging them stores explicit zeros, which helps dense block kernels
            // but is pure extra traffic for the entry-by-entry solve.
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                supernodal_params: SymbolicSupernodalParams { relax: None },
                ..CholeskySymbolicParams::default()
            };
            let symbolic = factorize_symbolic_cholesky(
                k.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                params,
            )
            .map_err(|e| SolveError::Faer(format!("{e:?}")))?;
            stats.symbolic = t1.elapsed();
            let t2 = Instant::now();
            let mut values = Vec::new();
            values
                .try_reserve_exact(symbolic.len_val())
                .map_err(|_| SolveError::Faer("out of memory for the factor".into()))?;
            values.resize(symbolic.len_val(), 0.0);
            let req = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
            let mut mem = MemBuffer::try_new(req)
                .map_err(|_| SolveError::Faer("out of memory for the factorisation".into()))?;
            symbolic
                .factorize_numeric_llt(
                    &mut values,
                    k.as_ref(),
                    Side::Lower,
                    LltRegularization::default(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map_err(|e| match e {
                    LltError::NonPositivePivot { index } => {
                        SolveError::NotPositiveDefinite { pivot: index }
                    }
                })?;
            stats.numeric = t2.elapsed();
            stats.factor_nnz = values.len();
            let layout = Layout::new(&symbolic, &values).ok_or_else(|| {
                SolveError::Faer(
                    "the Cholesky factor is not in the expected supernodal layout".into(),
                )
            })?;
            Some(Factor { values, layout })
        };

        Ok(ProfileSolver {
            num_vertices: n_v,
            num_constraints: n_c,
            face_starts: mesh.face_starts.clone(),
            sources,
            corner_rest: mesh.corners.iter().map(|c| c.rest).collect(),
            vertex_rest: mesh.vertex_rest.clone(),
            lap_starts,
            lap,
            face_has_unknown,
            rest_moments,
            roles,
            unknown_vertices,
            offsets,
            representative,
            offset_of,
            curve_starts,
            curve_corners,
            held,
            degenerate_faces,
            k,
            b,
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

    /// Buffers for [`ProfileSolver::deform`], sized for this solver; make one and reuse it.
    pub fn workspace(&self) -> Result<FrameWorkspace, SolveError> {
        let n_u = self.num_unknowns();
        let lanes = match &self.factor {
            None => Lanes::Empty,
            Some(f) if self.split => Lanes::Split {
                five: Lane::new(&f.layout),
                four: Lane::new(&f.layout),
                two: Lane::new(&f.layout),
                one: Lane::new(&f.layout),
            },
            Some(f) => Lanes::Sequential {
                nine: Lane::new(&f.layout),
                three: Lane::new(&f.layout),
            },
        };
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

    fn check_workspace(&self, ws: &FrameWorkspace) -> Result<(), SolveError> {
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
    fn solve9(&self, rows: &mut [[f64; 9]], lanes: &mut Lanes) -> Result<(), SolveError> {
        let Some(factor) = &self.factor else {
            return Ok(());
        };
        let (layout, values) = (&factor.layout, &factor.values[..]);
        let done = match lanes {
            Lanes::Sequential { nine, .. } => layout.solve_unpermuted(values, rows, nine),
            Lanes::Split { five, four, .. } => layout.solve_split(values, rows, five, four),
            Lanes::Empty => false,
        };
        solved(done)
    }

    /// Solves K x = b in place for the three Poisson columns.
    fn solve3(&self, rows: &mut [[f64; 3]], lanes: &mut Lanes) -> Result<(), SolveError> {
        let Some(factor) = &self.factor else {
            return Ok(());
        };
        let (layout, values) = (&factor.layout, &factor.values[..]);
        let done = match lanes {
            Lanes::Sequential { three, .. } => layout.solve_unpermuted(values, rows, three),
            Lanes::Split { two, one, .. } => layout.solve_split(values, rows, two, one),
            Lanes::Empty => false,
        };
        solved(done)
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
        for (c, fc) in f_c.iter().enumerate() {
            let fc = fc.to_cols_array();
            for (r, val) in self.coupling_of(c) {
                let row = &mut rhs[r];
                for (x, f) in row.iter_mut().zip(&fc) {
                    *x -= val * f;
                }
            }
        }
        let t1 = Instant::now();
        self.solve9(rhs, &mut ws.lanes)?;
        ws.stats.harmonic_solve = t1.elapsed();

        let unknown_gradient = |row: usize| DMat3::from_cols_array(&rhs[row]);
        let constraint_value = |a: usize, b: usize, t: f64| f_c[a] * (1.0 - t) + f_c[b] * t;
        for (f, w) in self.face_starts.windows(2).enumerate() {
            let mut sum = DMat3::ZERO;
            for s in &self.sources[w[0]..w[1]] {
                sum += match *s {
                    Source::Unknown(u) => unknown_gradient(u),
                    Source::Held => DMat3::IDENTITY,
                    Source::Constraint { a, b, t } => constraint_value(a, b, t),
                };
            }
            ws.face_gradients[f] = sum * (1.0 / (w[1] - w[0]) as f64);
        }
        for (slot, o) in ws.offset_gradients.iter_mut().zip(&self.offsets) {
            *slot = constraint_value(o.a, o.b, o.t);
        }
        for (v, role) in self.roles.iter().enumerate() {
            ws.vertex_gradients[v] = match *role {
                VertexRole::Unknown(u) => unknown_gradient(u),
                VertexRole::Held => DMat3::IDENTITY,
                VertexRole::Curve => {
                    let hs = &self.curve_corners[self.curve_starts[v]..self.curve_starts[v + 1]];
                    let mut sum = DMat3::ZERO;
                    for &h in hs {
                        if let Source::Constraint { a, b, t } = self.sources[h] {
                            sum += constraint_value(a, b, t);
                        }
                    }
                    sum * (1.0 / hs.len().max(1) as f64)
                }
            };
        }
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
        rest: Option<RestPose<'_>>,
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
            Some(r) => {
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
                (r.corners, r.vertices)
            }
            None => (&self.corner_rest[..], &self.vertex_rest[..]),
        };
        let projection = rest.is_none();
        let t0 = Instant::now();
        let rhs = &mut ws.coordinates;
        rhs.fill([0.0; 3]);

        // −B x_c: the constraint side of −VᵀL(C x_c − y_h).
        for (c, xc) in x_c.iter().enumerate() {
            for (r, val) in self.coupling_of(c) {
                let row = &mut rhs[r];
                row[0] -= val * xc.x;
                row[1] -= val * xc.y;
                row[2] -= val * xc.z;
            }
        }
        // +VᵀL y_h, face by face; faces without unknowns contribute nothing.
        // Row i of L_f Y_f is F_f Σ_k L_f[i][k] (x̆_k − c̆_f): the sum is fixed in the
        // projection pose (`rest_moments`) and formed afresh for another rest pose.
        for (f, w) in self.face_starts.windows(2).enumerate() {
            if !self.face_has_unknown[f] {
                continue;
            }
            let ff = ws.face_gradients[f];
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
        // Each offset corner's F·δ, δ measured again in another rest pose where its constraints'
        // rest targets can be read; then −VᵀL_hΔ, spread over the unknowns of its face.
        let read = |c: usize| {
            let h = *self.representative.get(c)?;
            corner_rest.get(h).copied()
        };
        for ((slot, o), f) in ws
            .offset_values
            .iter_mut()
            .zip(&self.offsets)
            .zip(&ws.offset_gradients)
        {
            let delta = match (projection, read(o.a), read(o.b)) {
                (false, Some(ra), Some(rb)) => corner_rest[o.corner] - ra.lerp(rb, o.t),
                _ => o.offset,
            };
            *slot = *f * delta;
        }
        for (o, delta) in self.offsets.iter().zip(&ws.offset_values) {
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
        let t1 = Instant::now();
        self.solve3(rhs, &mut ws.lanes)?;
        ws.stats.poisson_solve = t1.elapsed();

        let constraint_value = |a: usize, b: usize, t: f64| x_c[a] * (1.0 - t) + x_c[b] * t;
        for (v, role) in self.roles.iter().enumerate() {
            ws.positions[v] = match *role {
                VertexRole::Unknown(u) => DVec3::from_array(rhs[u]),
                VertexRole::Held => vertex_rest[v],
                VertexRole::Curve => {
                    let hs = &self.curve_corners[self.curve_starts[v]..self.curve_starts[v + 1]];
                    let mut sum = DVec3::ZERO;
                    for &h in hs {
                        if let Source::Constraint { a, b, t } = self.sources[h] {
                            sum += constraint_value(a, b, t);
                        }
                        if let Some(delta) = ws.offset_values.get(self.offset_of[h]) {
                            sum += *delta;
                        }
                    }
                    sum / hs.len().max(1) as f64
                }
            };
        }
        ws.stats.poisson = t0.elapsed();
        Ok(())
    }

    /// One frame: [`ProfileSolver::harmonic`] then [`ProfileSolver::poisson`]. The deformed
    /// vertices are in [`FrameWorkspace::positions`].
    pub fn deform(
        &self,
        f_c: &[DMat3],
        x_c: &[DVec3],
        rest: Option<RestPose<'_>>,
        ws: &mut FrameWorkspace,
    ) -> Result<(), SolveError> {
        self.harmonic(f_c, ws)?;
        self.poisson(x_c, rest, ws)
    }
}

/// Σ_k L_f[i][k] (x_k − centre) for corner i of a face with corners `xs` and row-major L_f.
fn rest_moment(lf: &[f64], i: usize, xs: &[DVec3], centre: DVec3) -> DVec3 {
    let m = xs.len();
    lf.get(i * m..(i + 1) * m)
        .map(|row| {
            row.iter()
                .zip(xs)
                .fold(DVec3::ZERO, |acc, (l, x)| acc + (*x - centre) * *l)
        })
        .unwrap_or(DVec3::ZERO)
}

/// Buffers for the triangular solves, per column group.
#[derive(Debug)]
enum Lanes {
    /// No unknowns, nothing to solve.
    Empty,
    Sequential {
        nine: Lane<9>,
        three: Lane<3>,
    },
    Split {
        five: Lane<5>,
        four: Lane<4>,
        two: Lane<2>,
        one: Lane<1>,
    },
}

fn solved(done: bool) -> Result<(), SolveError> {
    if done {
        Ok(())
    } else {
        Err(SolveError::WorkspaceMismatch)
    }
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

/// Per-frame buffers and results, made by [`ProfileSolver::workspace`].
pub struct FrameWorkspace {
    /// Harmonic right-hand sides and solutions, one row per unknown in permuted order.
    gradients: Vec<[f64; 9]>,
    /// Poisson right-hand sides and solutions, likewise.
    coordinates: Vec<[f64; 3]>,
    lanes: Lanes,
    positions: Vec<DVec3>,
    vertex_gradients: Vec<DMat3>,
    face_gradients: Vec<DMat3>,
    /// The interpolated constraint gradient F of each offset corner, from the last harmonic step.
    offset_gradients: Vec<DMat3>,
    /// F·δ per offset corner, from the last Poisson step.
    offset_values: Vec<DVec3>,
    stats: FrameStats,
    harmonic_done: bool,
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

#[cfg(test)]
mod tests;
