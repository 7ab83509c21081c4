//! The phases of [`ProfileSolver::new`](super::ProfileSolver::new), in order: vertex roles,
//! corner sources, offset corners, corners per curve vertex, assembly of L_h, K and B, and the
//! factorisation of K. Each takes a cut mesh that [`CutMesh::validate`] accepted, so every
//! index it reads from the mesh is in range.

use super::kernel::Layout;
use super::sparse::sparse;
use super::{rest_moment, CornerSource, CutMesh, Factor, OffsetCorner, SolveError, Source};
use super::{BuildStats, VertexRole};
use crate::laplacian::{self, LaplacianError};
use crate::union_find::UnionFind;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Par, Side};
use glam::DVec3;
use rayon::prelude::*;
use std::ops::Range;
use std::time::Instant;

/// What each input vertex is to the solver.
pub(super) struct Roles {
    pub roles: Vec<VertexRole>,
    /// Unknown i is vertex `unknown_vertices[i]`.
    pub unknown_vertices: Vec<u32>,
    pub held: Vec<u32>,
}

/// Which vertices are unknowns: those with a vertex corner, in a component that some
/// constrained corner touches. Vertices a constrained corner stands on are on the curve; the
/// rest are held. A vertex that is both a vertex corner and on the curve is an error.
pub(super) fn vertex_roles(mesh: &CutMesh) -> Result<Roles, SolveError> {
    let n_v = mesh.vertex_rest.len();
    let mut comps = UnionFind::new(n_v);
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
                        Some(f) => {
                            comps.union(f, v);
                        }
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
    Ok(Roles {
        roles,
        unknown_vertices,
        held,
    })
}

/// Each corner's source with the unknown numbering of `roles`.
pub(super) fn corner_sources(mesh: &CutMesh, roles: &[VertexRole]) -> Vec<Source> {
    mesh.corners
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
        .collect()
}

/// The constrained corners other than plain sample corners, and per constraint the first
/// sample corner sitting exactly on it.
pub(super) struct Offsets {
    pub offsets: Vec<OffsetCorner>,
    /// Per corner, its index in `offsets`, or `usize::MAX`.
    pub offset_of: Vec<usize>,
    /// Per constraint, a corner at it, or `usize::MAX`.
    pub representative: Vec<usize>,
}

/// Sorts the constrained corners into offset corners and representatives of their constraint.
pub(super) fn offset_corners(mesh: &CutMesh) -> Offsets {
    let mut offsets = Vec::new();
    let mut offset_of = vec![usize::MAX; mesh.corners.len()];
    let mut representative = vec![usize::MAX; mesh.num_constraints];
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
    Offsets {
        offsets,
        offset_of,
        representative,
    }
}

/// The constrained corners standing on each vertex, compressed: those of vertex v are
/// `corners[starts[v]..starts[v + 1]]`. Returns `(starts, corners)`.
pub(super) fn curve_corners(mesh: &CutMesh) -> (Vec<usize>, Vec<usize>) {
    let n_v = mesh.vertex_rest.len();
    let mut starts = vec![0usize; n_v + 1];
    for c in &mesh.corners {
        if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
            starts[v as usize + 1] += 1;
        }
    }
    for v in 0..n_v {
        starts[v + 1] += starts[v];
    }
    let mut fill = starts.clone();
    let mut corners = vec![0usize; starts[n_v]];
    for (h, c) in mesh.corners.iter().enumerate() {
        if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
            let slot = &mut fill[v as usize];
            corners[*slot] = h;
            *slot += 1;
        }
    }
    (starts, corners)
}

/// The per-face Laplacians and the matrices assembled from them.
pub(super) struct Assembly {
    /// Face f's L_f is `lap[lap_starts[f]..lap_starts[f + 1]]`, row-major.
    pub lap_starts: Vec<usize>,
    pub lap: Vec<f64>,
    pub face_has_unknown: Vec<bool>,
    pub rest_moments: Vec<DVec3>,
    pub degenerate_faces: Vec<usize>,
    pub k: SparseColMat<usize, f64>,
    pub b: SparseColMat<usize, f64>,
}

/// L_f per face (the λDᵀD fallback where a face is degenerate), K = VᵀL_hV over `n_u`
/// unknowns, B = VᵀL_hC, and the rest moments of the unknowns' corners.
pub(super) fn assemble(
    mesh: &CutMesh,
    sources: &[Source],
    lambda: f64,
    n_u: usize,
) -> Result<Assembly, SolveError> {
    // Faces go in fixed runs, assembled side by side on rayon's pool and joined in order, so
    // the triplets, and K, are the same whatever the thread count.
    let n_faces = mesh.num_faces();
    let runs: Vec<Range<usize>> = (0..n_faces)
        .step_by(FACES_PER_RUN)
        .map(|s| s..(s + FACES_PER_RUN).min(n_faces))
        .collect();
    let parts: Vec<Part> = runs
        .into_par_iter()
        .map(|faces| assemble_faces(mesh, sources, lambda, faces))
        .collect::<Result<_, _>>()?;
    let mut out = Part::default();
    let mut lap_starts = Vec::with_capacity(n_faces + 1);
    lap_starts.push(0);
    for part in parts {
        let base = out.lap.len();
        lap_starts.extend(part.lap_ends.iter().map(|e| base + e));
        out.lap.extend_from_slice(&part.lap);
        out.face_has_unknown
            .extend_from_slice(&part.face_has_unknown);
        out.rest_moments.extend_from_slice(&part.rest_moments);
        out.degenerate_faces
            .extend_from_slice(&part.degenerate_faces);
    }
    let (k, b) = matrices(mesh, sources, &lap_starts, &out.lap, n_u)?;
    Ok(Assembly {
        lap_starts,
        lap: out.lap,
        face_has_unknown: out.face_has_unknown,
        rest_moments: out.rest_moments,
        degenerate_faces: out.degenerate_faces,
        k,
        b,
    })
}

/// K and B from the faces' Laplacians, in face order. (Made after the parallel runs rather than
/// in them: the runs' triplets, held at once, cost more peak memory than making them here costs
/// time.)
fn matrices(
    mesh: &CutMesh,
    sources: &[Source],
    lap_starts: &[usize],
    lap: &[f64],
    n_u: usize,
) -> Result<(Matrix, Matrix), SolveError> {
    let mut k_triplets = Vec::with_capacity(lap.len());
    let mut b_triplets = Vec::new();
    for (face, w) in mesh.face_starts.windows(2).enumerate() {
        let srcs = &sources[w[0]..w[1]];
        let n = srcs.len();
        let lf = &lap[lap_starts[face]..lap_starts[face + 1]];
        for (i, si) in srcs.iter().enumerate() {
            let Source::Unknown(ui) = *si else { continue };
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
    }
    let k = sparse(n_u, n_u, &k_triplets)?;
    let b = sparse(n_u, mesh.num_constraints, &b_triplets)?;
    Ok((k, b))
}

type Matrix = SparseColMat<usize, f64>;

/// Faces per run of the parallel assembly: enough that a run's bookkeeping is small beside its
/// Laplacians, few enough that two threads share a 1k-face mesh.
const FACES_PER_RUN: usize = 512;

/// What a run of faces contributes; `lap_ends` are its faces' ends within its own `lap`.
#[derive(Default)]
struct Part {
    lap_ends: Vec<usize>,
    lap: Vec<f64>,
    face_has_unknown: Vec<bool>,
    rest_moments: Vec<DVec3>,
    degenerate_faces: Vec<usize>,
}

fn assemble_faces(
    mesh: &CutMesh,
    sources: &[Source],
    lambda: f64,
    faces: Range<usize>,
) -> Result<Part, SolveError> {
    let starts = &mesh.face_starts[faces.start..=faces.end];
    // Sized up front: growing these by doubling copied and page-faulted tens of megabytes on
    // a 94k-vertex mesh, a good part of the assembly time.
    let lap_len: usize = starts.windows(2).map(|w| (w[1] - w[0]).pow(2)).sum();
    let mut part = Part {
        lap_ends: Vec::with_capacity(faces.len()),
        lap: Vec::with_capacity(lap_len),
        face_has_unknown: Vec::with_capacity(faces.len()),
        rest_moments: Vec::with_capacity(starts[starts.len() - 1] - starts[0]),
        ..Part::default()
    };
    let (mut lf, mut grad, mut x) = (Vec::new(), Vec::new(), Vec::new());
    for (face, w) in faces.zip(starts.windows(2)) {
        let corners = &mesh.corners[w[0]..w[1]];
        let srcs = &sources[w[0]..w[1]];
        let n = corners.len();
        x.clear();
        x.extend(corners.iter().map(|c| c.rest));
        match laplacian::polygon_laplacian_into(&x, lambda, &mut lf, &mut grad) {
            Ok(_) => {}
            Err(LaplacianError::Degenerate { .. }) => {
                lf = laplacian::edge_laplacian(n, lambda);
                part.degenerate_faces.push(face);
            }
            Err(source) => return Err(SolveError::Laplacian { face, source }),
        }
        let any_unknown = srcs.iter().any(|s| matches!(s, Source::Unknown(_)));
        part.face_has_unknown.push(any_unknown);
        let centre = laplacian::centroid(&x);
        for (i, si) in srcs.iter().enumerate() {
            part.rest_moments.push(match si {
                Source::Unknown(_) => rest_moment(&lf, i, &x, centre),
                _ => DVec3::ZERO,
            });
        }
        part.lap.extend_from_slice(&lf);
        part.lap_ends.push(part.lap.len());
    }
    Ok(part)
}

/// The supernodal Cholesky factor of K (`None` without unknowns), timing its symbolic and
/// numeric phases into `stats`.
pub(super) fn factor(
    k: &SparseColMat<usize, f64>,
    stats: &mut BuildStats,
) -> Result<Option<Factor>, SolveError> {
    if k.nrows() == 0 {
        return Ok(None);
    }
    let t1 = Instant::now();
    // Always supernodal, since the solve kernel reads that layout, and without relaxed
    // supernodes: merging them stores explicit zeros, which helps dense block kernels
    // but is pure extra traffic for the entry-by-entry solve.
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        supernodal_params: SymbolicSupernodalParams { relax: None },
        ..CholeskySymbolicParams::default()
    };
    let symbolic =
        factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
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
    let (layout, values) = Layout::new(&symbolic, &values).ok_or_else(|| {
        SolveError::Faer("the Cholesky factor is not in the expected supernodal layout".into())
    })?;
    Ok(Some(Factor { values, layout }))
}
