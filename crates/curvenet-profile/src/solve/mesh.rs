//! The cut mesh as the solver takes it: faces as runs of corners, each corner copying an input
//! vertex or interpolating constraint values.

use super::sparse::sparse;
use super::SolveError;
use faer::sparse::{SparseColMat, Triplet};
use glam::DVec3;

/// Where a corner's value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CornerSource {
    /// The value of input-mesh vertex `0` (an unknown, unless its component is held).
    Vertex(u32),
    /// (1 − t)·φ_a + t·φ_b over constraint values; a corner at a sample uses a = b, t = 0.
    Constraint { a: u32, b: u32, t: f64 },
}

impl CornerSource {
    /// A corner exactly at constraint `c`.
    pub fn sample(c: u32) -> CornerSource {
        CornerSource::Constraint { a: c, b: c, t: 0.0 }
    }
}

/// One corner of a cut face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Position in the projection pose (where the cut mesh was built).
    pub rest: DVec3,
    pub source: CornerSource,
    /// For a constrained corner sitting on input-mesh vertex v (the curvenet won there): `Some(v)`.
    /// That vertex is then no unknown and its output is the mean of these corners' values
    /// (constraint interpolation plus F·offset). For a [`CornerSource::Vertex`] corner it must be `None` or name the same vertex.
    pub on_vertex: Option<u32>,
    /// For a constrained corner: its rest position minus the interpolation of its constraints'
    /// rest targets, (1 − t)·x̆_a + t·x̆_b. A corner between two samples (an edge crossing, a mesh
    /// vertex the curve passes) stands off their chord wherever the surface is curved; the
    /// solver carries this offset with the corner's own gradient, so the corner's target is
    /// (1 − t)·x_a + t·x_b + ((1 − t)·F_a + t·F_b)·offset — offset-preserving, like the samples'
    /// own targets — and the rest pose is reproduced exactly. Zero for vertex corners (unused).
    pub offset: DVec3,
}

impl Corner {
    pub fn vertex(vertex: u32, rest: DVec3) -> Corner {
        Corner {
            rest,
            source: CornerSource::Vertex(vertex),
            on_vertex: None,
            offset: DVec3::ZERO,
        }
    }

    pub fn sample(constraint: u32, rest: DVec3) -> Corner {
        Corner {
            rest,
            source: CornerSource::sample(constraint),
            on_vertex: None,
            offset: DVec3::ZERO,
        }
    }

    pub fn crossing(a: u32, b: u32, t: f64, rest: DVec3) -> Corner {
        Corner {
            rest,
            source: CornerSource::Constraint { a, b, t },
            on_vertex: None,
            offset: DVec3::ZERO,
        }
    }

    /// The same corner, marked as standing on input-mesh vertex `v`.
    pub fn on_vertex(self, v: u32) -> Corner {
        Corner {
            on_vertex: Some(v),
            ..self
        }
    }

    /// The same corner with its offset from its constraints' interpolated rest targets.
    pub fn with_offset(self, offset: DVec3) -> Corner {
        Corner { offset, ..self }
    }
}

/// The cut mesh as the solver needs it: faces as runs of corners, plus the input mesh's rest
/// vertices and the number of constraint values (two per curve sample, one per side; the
/// cut-cell binding decides the numbering).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CutMesh {
    /// Input-mesh vertices in the projection pose; their count is n_v.
    pub vertex_rest: Vec<DVec3>,
    /// n_c.
    pub num_constraints: usize,
    /// Face f owns `corners[face_starts[f]..face_starts[f + 1]]`, in order around the face;
    /// starts at 0 and ends at `corners.len()`.
    pub face_starts: Vec<usize>,
    pub corners: Vec<Corner>,
}

impl CutMesh {
    /// An empty cut mesh over these vertices and constraints.
    pub fn new(vertex_rest: Vec<DVec3>, num_constraints: usize) -> CutMesh {
        CutMesh {
            vertex_rest,
            num_constraints,
            face_starts: vec![0],
            corners: Vec::new(),
        }
    }

    /// Appends a face.
    pub fn push_face(&mut self, corners: impl IntoIterator<Item = Corner>) {
        if self.face_starts.is_empty() {
            self.face_starts.push(self.corners.len());
        }
        self.corners.extend(corners);
        self.face_starts.push(self.corners.len());
    }

    pub fn num_faces(&self) -> usize {
        self.face_starts.len().saturating_sub(1)
    }

    /// The corners of face f.
    pub fn face(&self, f: usize) -> Option<&[Corner]> {
        let start = *self.face_starts.get(f)?;
        let end = *self.face_starts.get(f + 1)?;
        self.corners.get(start..end)
    }

    /// Checks every index, count and number; [`ProfileSolver::new`](super::ProfileSolver::new) calls it.
    pub fn validate(&self) -> Result<(), SolveError> {
        let corners = self.corners.len();
        let starts_ok = self.face_starts.first() == Some(&0)
            && self.face_starts.last() == Some(&corners)
            && self.face_starts.windows(2).all(|w| w[0] <= w[1]);
        if !starts_ok {
            return Err(SolveError::BadFaceStarts { corners });
        }
        let n_v = self.vertex_rest.len();
        let n_c = self.num_constraints;
        if u32::try_from(n_v).is_err() || u32::try_from(n_c).is_err() {
            return Err(SolveError::TooLarge);
        }
        if let Some(vertex) = self.vertex_rest.iter().position(|p| !p.is_finite()) {
            return Err(SolveError::NonFiniteVertex { vertex });
        }
        for (face, w) in self.face_starts.windows(2).enumerate() {
            let count = w[1] - w[0];
            if count < 3 {
                return Err(SolveError::FaceTooSmall { face, count });
            }
            for (corner, c) in self.corners[w[0]..w[1]].iter().enumerate() {
                if !(c.rest.is_finite() && c.offset.is_finite()) {
                    return Err(SolveError::NonFiniteCorner { face, corner });
                }
                match c.source {
                    CornerSource::Vertex(v) => {
                        if v as usize >= n_v {
                            return Err(SolveError::VertexOutOfRange {
                                face,
                                corner,
                                vertex: v,
                                vertices: n_v,
                            });
                        }
                        if c.on_vertex.is_some_and(|o| o != v) {
                            return Err(SolveError::OnVertexMismatch { face, corner });
                        }
                    }
                    CornerSource::Constraint { a, b, t } => {
                        for k in [a, b] {
                            if k as usize >= n_c {
                                return Err(SolveError::ConstraintOutOfRange {
                                    face,
                                    corner,
                                    constraint: k,
                                    constraints: n_c,
                                });
                            }
                        }
                        if !(0.0..=1.0).contains(&t) {
                            return Err(SolveError::BadInterpolation { face, corner, t });
                        }
                        if let Some(v) = c.on_vertex {
                            if v as usize >= n_v {
                                return Err(SolveError::VertexOutOfRange {
                                    face,
                                    corner,
                                    vertex: v,
                                    vertices: n_v,
                                });
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// V as a sparse n_h × n_v matrix (n_h = number of corners), for inspection and tests.
    pub fn vertex_map(&self) -> Result<SparseColMat<usize, f64>, SolveError> {
        self.validate()?;
        let triplets: Vec<_> = self
            .corners
            .iter()
            .enumerate()
            .filter_map(|(h, c)| match c.source {
                CornerSource::Vertex(v) => Some(Triplet::new(h, v as usize, 1.0)),
                CornerSource::Constraint { .. } => None,
            })
            .collect();
        sparse(self.corners.len(), self.vertex_rest.len(), &triplets)
    }

    /// C as a sparse n_h × n_c matrix, for inspection and tests.
    pub fn constraint_map(&self) -> Result<SparseColMat<usize, f64>, SolveError> {
        self.validate()?;
        let mut triplets = Vec::new();
        for (h, c) in self.corners.iter().enumerate() {
            if let CornerSource::Constraint { a, b, t } = c.source {
                triplets.push(Triplet::new(h, a as usize, 1.0 - t));
                triplets.push(Triplet::new(h, b as usize, t));
            }
        }
        sparse(self.corners.len(), self.num_constraints, &triplets)
    }
}
