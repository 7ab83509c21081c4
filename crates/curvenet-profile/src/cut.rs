//! The cut-cell binding (de Goes et al. 2022, §4–5): the input mesh cut along the sampled
//! curvenet, as the [`CutMesh`] the solver consumes, plus each sample's projection onto the
//! surface: together a [`Cut`].
//!
//! Built once, in the projection pose, by [`bind`]:
//!
//! 1. **Projection.** Every rest sample q̆ goes to its closest surface point p̆ and is classified
//!    with the snapping tolerance ε = [`SNAP_RATIO`] × the bounding-box diagonal D: within ε of a
//!    mesh vertex it *is* that vertex, within ε of an edge it lies on that edge, otherwise inside
//!    its face ([`ProjectedSample::location`]); p̆ is snapped accordingly. A sample farther than
//!    [`BindOptions::max_distance_ratio`] × D from the surface is an error naming it. The offset
//!    p̆ − q̆ is kept ([`ProjectedSample::offset`]) for the offset-preserving targets
//!    p = q − F (q̆ − p̆); at rest those targets are p̆ ([`Cut::rest_targets`]). The samples of
//!    one knot (an intersection is sampled once per curve end) become one point.
//! 2. **Tracing** (`trace.rs`). Each segment (two consecutive samples of a curve) is walked over
//!    the surface as straight pieces, each inside one face or along one edge. From a point inside
//!    a face, on an edge or at a vertex, the walk takes the face whose plane sees the far sample
//!    in its interior and leaves it where the chord does — through an edge (a cut vertex on it,
//!    a [`Crossing`]) or through a vertex (within ε; the cut vertex is the mesh vertex). Where the
//!    far sample lies on the line of an edge at the current point (within ε in that face's plane)
//!    the walk runs along the edge instead, and two samples on edges meeting at a vertex, sharing
//!    no face, follow those two edges when that path turns by less than [`EDGE_PATH_TURN`] (a
//!    curve drawn along an edge loop). A piece ends the walk as soon as both ends lie on one face.
//! 3. **Arrangement** (`arrangement.rs`). Per touched input face, the face boundary (split at the
//!    curve points on its edges) and the curve pieces inside it form a planar straight-line graph
//!    in the face's plane. A piece along an edge is that boundary stretch itself, on the side of
//!    the curve the face lies on. Outgoing halfedges are sorted by angle around every node and the
//!    cut faces are the cycles of "turn to the next halfedge clockwise from the one you came in
//!    on". A crack (a curve piece ending inside the face) is walked along one side and back along
//!    the other, so its corners appear twice — left values on one pass, right values on the
//!    other — and the polygon stays simple.
//! 4. **Corner sources** (`corners.rs`). A corner at an input vertex off the curvenet copies that
//!    vertex ([`CornerSource::Vertex`](crate::solve::CornerSource::Vertex)); a corner on the curve
//!    takes the constraint values of the side its cut face lies on: constraint `2k` (left, the
//!    side of N × t) or `2k + 1` (right), at a sample directly, between samples interpolated with
//!    the parameter of the corner's projection onto the chord p̆ₐp̆_b. The side is read off the
//!    nearest curve halfedge clockwise around the corner's node, even when it lies in another
//!    face (a face touching the curve at one vertex or edge point only). Where the curvenet
//!    passes a mesh vertex every corner there is a constraint corner
//!    ([`Corner::on_vertex`](crate::solve::Corner::on_vertex)): the vertex is no unknown and moves with the curve. Each
//!    constrained corner carries its offset from the chord ([`Corner::offset`](crate::solve::Corner::offset)), which the
//!    solver turns into an offset-preserving target, so the rest pose is reproduced exactly on
//!    curved surfaces too.
//!
//! **Islands.** A connected part of the curvenet that lies inside a single face, touching none of
//! its edges or vertices, cannot cut it into anything but holes, which the polygon Laplacian has
//! no room for. It is removed: its samples are flagged ([`ProjectedSample::island`]), no corner
//! refers to their constraints, and whatever the frames say about them has no effect on the mesh.
//!
//! **Boundaries.** A curve may run along, end on or touch a boundary edge or vertex; beside a
//! boundary edge there is one face, so only the side of the curve that face lies on is read.
//!
//! **Supported.** Triangles, quads and convex, nearly planar n-gons wherever a curve runs inside
//! them (faces a curve only touches at a vertex or along an edge may be anything); curves
//! crossing edges, through vertices, along edges, ending inside faces (cracks), on edges or at
//! vertices, closed loops, and intersections at knots inside faces, on edges or at vertices.
//! **Unsupported** (a [`CutError::Unsupported`] naming the sample and face, never a wrong mesh),
//! because the cut is ill-posed there: two curves crossing or touching away from a shared knot
//! (including two curve points within ε on one edge, or two curves at one mesh vertex), two
//! pieces overlapping, a curve running off the mesh boundary, non-manifold or inconsistently
//! oriented edges on a curve's path, and curves entering non-convex, non-planar or degenerate
//! faces.

use crate::sampling::Sampling;
use crate::solve::{CutMesh, SolveError};
use curvenet_geom::mesh::PolyMesh;
use curvenet_geom::surface::{Surface, SurfaceError};
use glam::DVec3;
use std::collections::HashMap;

mod arrangement;
mod corners;
mod geom;
#[cfg(test)]
mod tests;
mod trace;

use geom::{barycentric, edge_key, refine, FaceGeom, MeshGeom};

/// The snapping tolerance, relative to the mesh's bounding-box diagonal.
pub const SNAP_RATIO: f64 = 1e-5;

/// How far a face's vertices may stand off its best plane, relative to the face's diameter, for a
/// curve to be traced across it.
pub const PLANARITY_RATIO: f64 = 1e-2;

/// The largest turn, in radians, of a segment routed along two edges through their shared vertex
/// (both samples on edges, no face holding both): 45°. Larger turns are traced across the faces
/// between, as the straight chord would be.
pub const EDGE_PATH_TURN: f64 = std::f64::consts::FRAC_PI_4;

/// Why the mesh could not be cut along the curvenet.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CutError {
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    #[error("the surface given is not the mesh's")]
    SurfaceMismatch,
    #[error("{got} sample positions for {expected} samples")]
    PositionCount { got: usize, expected: usize },
    #[error("max_distance_ratio = {0}: must be finite and at least 0")]
    BadOptions(f64),
    #[error("sample {sample} (curve {curve}) is not finite")]
    NonFiniteSample { sample: usize, curve: usize },
    #[error("sample {sample} (curve {curve}) is {distance:.3e} from the surface, farther than the tolerance {tolerance:.3e}")]
    TooFar {
        sample: usize,
        curve: usize,
        distance: f64,
        tolerance: f64,
    },
    #[error("curve {curve}: its samples {first}.. do not follow the previous curve's or it has fewer than two")]
    BadSampling { curve: usize, first: usize },
    #[error("samples {sample} and {other} share knot {knot} but project {distance} apart")]
    SplitKnot {
        sample: usize,
        other: usize,
        knot: u32,
        distance: f64,
    },
    #[error("unsupported: {what}{}", where_text(*sample, *face))]
    Unsupported {
        what: &'static str,
        sample: Option<usize>,
        face: Option<usize>,
    },
    #[error("tracing segment {a}–{b} over the surface got lost in face {face}")]
    TraceLost { a: usize, b: usize, face: usize },
    #[error("face {face} could not be rebuilt: {what}")]
    Arrangement { face: usize, what: &'static str },
    #[error("more samples or vertices than 32-bit indices can name")]
    TooLarge,
    #[error("the cut mesh is invalid: {0}")]
    Solve(#[from] SolveError),
}

/// " (sample 12, face 40)", naming what is known, for [`CutError::Unsupported`].
fn where_text(sample: Option<usize>, face: Option<usize>) -> String {
    match (sample, face) {
        (Some(s), Some(f)) => format!(" (sample {s}, face {f})"),
        (Some(s), None) => format!(" (sample {s})"),
        (None, Some(f)) => format!(" (face {f})"),
        (None, None) => String::new(),
    }
}

/// Settings of [`bind`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BindOptions {
    /// The farthest a rest sample may be from the surface, relative to the bounding-box diagonal.
    pub max_distance_ratio: f64,
}

impl Default for BindOptions {
    fn default() -> Self {
        BindOptions {
            max_distance_ratio: 1e-2,
        }
    }
}

/// A place on the input mesh, in terms of its vertices (so it can be found again on any copy of
/// the mesh with the same topology, e.g. a skinned one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SurfaceLocation {
    /// Exactly at input vertex `0`.
    Vertex(u32),
    /// On the input edge `edge` (lower vertex index first) at (1 − s)·`edge[0]` + s·`edge[1]`,
    /// 0 < s < 1.
    Edge { edge: [u32; 2], s: f64 },
    /// Inside input face `face`: barycentric weights of three of its vertices (its fan triangle).
    Face {
        face: usize,
        vertices: [u32; 3],
        barycentric: [f64; 3],
    },
}

impl SurfaceLocation {
    /// The point on a mesh whose vertices are at `points`; `None` if an index is out of range.
    pub fn position(&self, points: &[DVec3]) -> Option<DVec3> {
        let at = |v: u32| points.get(v as usize).copied();
        match *self {
            SurfaceLocation::Vertex(v) => at(v),
            SurfaceLocation::Edge { edge, s } => Some(at(edge[0])?.lerp(at(edge[1])?, s)),
            SurfaceLocation::Face {
                vertices,
                barycentric,
                ..
            } => {
                let mut p = DVec3::ZERO;
                for (v, w) in vertices.iter().zip(barycentric) {
                    p += at(*v)? * w;
                }
                Some(p)
            }
        }
    }
}

/// A rest sample projected onto the surface: where it sits there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectedSample {
    /// An input face holding the (snapped) surface point.
    pub face: usize,
    /// Its fan triangle ([`Surface::triangles`]).
    pub triangle: usize,
    /// Weights of the triangle's corners for the surface point.
    pub barycentric: [f64; 3],
    /// The surface point p̆ (the corner position at this sample): the closest point, snapped to
    /// the vertex or edge it is within ε of; for the samples of one knot, the knot's first
    /// sample's.
    pub surface: DVec3,
    /// p̆ − q̆: from the rest sample to its surface point.
    pub offset: DVec3,
    /// The surface point as a vertex, edge or face location.
    pub location: SurfaceLocation,
    /// Part of a curvenet island inside one face, removed from the cut (no corner uses it).
    pub island: bool,
}

/// A cut vertex between two samples of a segment: where it crosses an input edge or passes an
/// input vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The segment's samples, in walking order.
    pub a: usize,
    pub b: usize,
    /// The chord parameter: the corner interpolates (1 − t)·a + t·b (plus its offset).
    pub t: f64,
    /// On an edge interior or at a vertex.
    pub location: SurfaceLocation,
    /// The crossing in the projection pose.
    pub position: DVec3,
}

/// The input mesh cut along the sampled curvenet: the cut mesh, and where its corners and the
/// samples lie on the input mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Cut {
    /// What [`crate::solve::ProfileSolver::new`] takes; constraint `2k` is sample `k`'s left side,
    /// `2k + 1` its right side.
    pub mesh: CutMesh,
    /// The input face each cut face came from.
    pub face_origin: Vec<usize>,
    /// Where each cut corner lies on the input mesh, parallel to `mesh.corners`: vertex corners
    /// and corners where the curve passes a vertex at that vertex, crossings on their edge,
    /// samples wherever they were bound. To carry the cut mesh onto a deformed copy of the input
    /// mesh, evaluate these there ([`SurfaceLocation::position`]).
    pub corner_locations: Vec<SurfaceLocation>,
    /// One per sample, in global sample order.
    pub samples: Vec<ProjectedSample>,
    /// Every cut vertex between samples (on an edge or at a vertex).
    pub crossings: Vec<Crossing>,
    /// ε, the snapping tolerance used.
    pub tolerance: f64,
}

impl Cut {
    /// The rest constraint targets x̆_c: each sample's surface point, once per side.
    pub fn rest_targets(&self) -> Vec<DVec3> {
        self.samples
            .iter()
            .flat_map(|s| [s.surface, s.surface])
            .collect()
    }
}

/// One end of a curve piece.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// A sample (global index).
    Sample(usize),
    /// A crossing (index into the crossings).
    Crossing(usize),
}

/// A straight piece of a segment, in walking order: inside one face, or along one of its edges.
#[derive(Clone, Copy, Debug)]
struct Piece {
    from: End,
    to: End,
    along: bool,
}

/// A curve point: one per knot group of samples and one per crossing.
#[derive(Clone, Copy, Debug)]
struct Point {
    location: SurfaceLocation,
    position: DVec3,
}

/// The curve points and where they are, so that no two claim one vertex or coincide on an edge.
#[derive(Debug, Default)]
struct Points {
    list: Vec<Point>,
    by_vertex: HashMap<u32, usize>,
    by_edge: HashMap<(u32, u32), Vec<usize>>,
    /// Per sample, its point.
    of_sample: Vec<usize>,
    /// Per crossing, its point.
    of_crossing: Vec<usize>,
}

impl Points {
    /// Adds a point; a second point on one vertex is refused (two curves meeting there without a
    /// shared knot, or one curve passing it twice).
    fn add(&mut self, p: Point, sample: usize, face: usize) -> Result<usize, CutError> {
        let id = self.list.len();
        match p.location {
            SurfaceLocation::Vertex(v) => {
                if self.by_vertex.insert(v, id).is_some() {
                    return Err(CutError::Unsupported {
                        what: "two curve points at one mesh vertex (curves meeting there must share a knot)",
                        sample: Some(sample),
                        face: Some(face),
                    });
                }
            }
            SurfaceLocation::Edge { edge, .. } => {
                self.by_edge.entry((edge[0], edge[1])).or_default().push(id)
            }
            SurfaceLocation::Face { .. } => {}
        }
        self.list.push(p);
        Ok(id)
    }

    /// The point of a piece's end: tracing registers every sample's before any piece and each
    /// crossing's as it makes it.
    fn of_end(&self, end: End) -> usize {
        match end {
            End::Sample(k) => self.of_sample[k],
            End::Crossing(c) => self.of_crossing[c],
        }
    }

    fn get(&self, id: usize) -> &Point {
        &self.list[id]
    }
}

/// Cuts `mesh` (in the projection pose) along the curvenet sampled by `sampling`, whose rest
/// sample positions (in global sample order, [`Sampling::positions`]) are `positions`.
pub fn bind(
    mesh: &PolyMesh,
    sampling: &Sampling,
    positions: &[DVec3],
    options: &BindOptions,
) -> Result<Cut, CutError> {
    bind_on(mesh, &Surface::new(mesh)?, sampling, positions, options)
}

/// As [`bind`], projecting onto `surface`, which must be [`Surface::new`] of `mesh` (a caller
/// that has one already saves building its BVH twice).
pub fn bind_on(
    mesh: &PolyMesh,
    surface: &Surface,
    sampling: &Sampling,
    positions: &[DVec3],
    options: &BindOptions,
) -> Result<Cut, CutError> {
    check_inputs(mesh, surface, sampling, positions, options)?;
    let n_samples = sampling.len();
    let points: Vec<DVec3> = mesh.points.iter().map(|p| p.as_dvec3()).collect();
    let diagonal = diagonal(&points);
    let eps = SNAP_RATIO * diagonal;
    let mesh_geom = MeshGeom::new(mesh, points)?;
    let curve_of = curve_of_samples(sampling)?;

    // (1) Projection and classification; one point per knot.
    let projection = Projection {
        surface,
        mesh_geom: &mesh_geom,
        eps,
        max_distance: options.max_distance_ratio * diagonal,
    };
    let mut samples = positions
        .iter()
        .enumerate()
        .map(|(k, q)| projection.sample(k, *q, curve_of[k]))
        .collect::<Result<Vec<_>, _>>()?;
    let group = join_knots(sampling, positions, eps, &mut samples)?;
    let mut registry = register_samples(&samples, &group)?;

    // (2) Tracing.
    let (crossings, pieces) = trace_segments(sampling, &mesh_geom, &samples, eps, &mut registry)?;

    // (3) Arrangements, face by face.
    let faces = FacePieces {
        mesh_geom: &mesh_geom,
        pieces: &pieces,
        registry: &registry,
        crossings: &crossings,
        eps,
    };
    let (rebuilt, island) = faces.rebuild(n_samples)?;
    for (s, flag) in samples.iter_mut().zip(island) {
        s.island = flag;
    }

    // (4) Corner sources, offsets and locations.
    let (cut, face_origin, corner_locations) =
        corners::resolve(rebuilt, &mesh_geom, &registry, &samples, n_samples)?;
    cut.validate()?;
    Ok(Cut {
        mesh: cut,
        face_origin,
        corner_locations,
        samples,
        crossings,
        tolerance: eps,
    })
}

/// The checks of [`bind_on`]'s arguments against each other, before any work.
fn check_inputs(
    mesh: &PolyMesh,
    surface: &Surface,
    sampling: &Sampling,
    positions: &[DVec3],
    options: &BindOptions,
) -> Result<(), CutError> {
    let ratio = options.max_distance_ratio;
    if !(ratio.is_finite() && ratio >= 0.0) {
        return Err(CutError::BadOptions(ratio));
    }
    if surface.points().len() != mesh.points.len() || surface.num_faces() != mesh.num_faces() {
        return Err(CutError::SurfaceMismatch);
    }
    let n_samples = sampling.len();
    if positions.len() != n_samples {
        return Err(CutError::PositionCount {
            got: positions.len(),
            expected: n_samples,
        });
    }
    // Constraint 2k + 1 and every vertex must have a 32-bit index.
    if u32::try_from(2 * n_samples + 1).is_err() || u32::try_from(mesh.points.len()).is_err() {
        return Err(CutError::TooLarge);
    }
    Ok(())
}

/// The bounding-box diagonal of `points`, the scale of every tolerance.
fn diagonal(points: &[DVec3]) -> f64 {
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    (hi - lo).length()
}

/// The curve of each sample, for error messages, checking the sampling's numbering on the way.
fn curve_of_samples(sampling: &Sampling) -> Result<Vec<usize>, CutError> {
    let mut curve_of = vec![0usize; sampling.len()];
    let mut expected_first = 0usize;
    for (c, curve) in sampling.curves.iter().enumerate() {
        if curve.first != expected_first || curve.samples.len() < 2 {
            return Err(CutError::BadSampling {
                curve: c,
                first: curve.first,
            });
        }
        // Contiguous from 0, so every range lies within the sampling's samples.
        for k in curve.range() {
            curve_of[k] = c;
        }
        expected_first += curve.samples.len();
    }
    Ok(curve_of)
}

/// Step (1): where rest samples land on the surface.
struct Projection<'a> {
    surface: &'a Surface,
    mesh_geom: &'a MeshGeom,
    eps: f64,
    max_distance: f64,
}

impl Projection<'_> {
    /// Rest sample `k` (of curve `curve`) at `q`, projected and classified.
    fn sample(&self, k: usize, q: DVec3, curve: usize) -> Result<ProjectedSample, CutError> {
        if !q.is_finite() {
            return Err(CutError::NonFiniteSample { sample: k, curve });
        }
        let sp = self.surface.closest(q.as_vec3())?;
        let tri =
            self.surface
                .triangles()
                .get(sp.triangle)
                .copied()
                .ok_or(CutError::Arrangement {
                    face: sp.face,
                    what: "closest point on an unknown triangle",
                })?;
        let corners = tri.map(|v| self.mesh_geom.point(v));
        // The f32 query refined in f64; failing that, its own answer.
        let (p, bary) = refine(q, corners).unwrap_or_else(|| {
            let b = sp.barycentric.map(f64::from);
            let sum = b[0] + b[1] + b[2];
            if sum.abs() > 0.5 {
                let b = b.map(|x| x / sum);
                (corners[0] * b[0] + corners[1] * b[1] + corners[2] * b[2], b)
            } else {
                (sp.position.as_dvec3(), b)
            }
        });
        let distance = (q - p).length();
        if distance > self.max_distance {
            return Err(CutError::TooFar {
                sample: k,
                curve,
                distance,
                tolerance: self.max_distance,
            });
        }
        let face = self.mesh_geom.face(sp.face).ok_or(CutError::Arrangement {
            face: sp.face,
            what: "closest point on an unknown face",
        })?;
        let (location, p) = classify(face, sp.face, tri, p, bary, self.eps, k)?;
        let bary = barycentric(p, corners).unwrap_or(bary);
        Ok(ProjectedSample {
            face: sp.face,
            triangle: sp.triangle,
            barycentric: bary,
            surface: p,
            offset: p - q,
            location,
            island: false,
        })
    }
}

/// Knots sampled once per curve end are one point: returns `group`, where `group[k]` is the first
/// sample of k's knot, whose surface point and location the others take (in `samples`).
fn join_knots(
    sampling: &Sampling,
    positions: &[DVec3],
    eps: f64,
    samples: &mut [ProjectedSample],
) -> Result<Vec<usize>, CutError> {
    let mut group: Vec<usize> = (0..samples.len()).collect();
    let mut by_knot: HashMap<u32, usize> = HashMap::new();
    for (k, s) in sampling.samples().enumerate() {
        let Some(knot) = s.knot else { continue };
        match by_knot.get(&knot) {
            Some(&first) => {
                let (pa, pb) = (samples[first], samples[k]);
                let distance = (pa.surface - pb.surface).length();
                if distance > eps {
                    return Err(CutError::SplitKnot {
                        sample: k,
                        other: first,
                        knot,
                        distance,
                    });
                }
                group[k] = first;
                samples[k] = ProjectedSample {
                    offset: pa.surface - positions[k],
                    ..pa
                };
            }
            None => {
                by_knot.insert(knot, k);
            }
        }
    }
    Ok(group)
}

/// The curve points of the samples, one per knot group, before tracing adds the crossings'.
fn register_samples(samples: &[ProjectedSample], group: &[usize]) -> Result<Points, CutError> {
    let mut registry = Points::default();
    for (k, s) in samples.iter().enumerate() {
        let g = group[k];
        let id = if g == k {
            registry.add(
                Point {
                    location: s.location,
                    position: s.surface,
                },
                k,
                s.face,
            )?
        } else {
            // The knot's first sample, registered already.
            registry.of_sample[g]
        };
        registry.of_sample.push(id);
    }
    Ok(registry)
}

/// Step (2): every segment traced over the surface, curve by curve. Returns the crossings and,
/// per input face, its pieces; `registry` gains the crossings' points.
fn trace_segments(
    sampling: &Sampling,
    mesh_geom: &MeshGeom,
    samples: &[ProjectedSample],
    eps: f64,
    registry: &mut Points,
) -> Result<(Vec<Crossing>, Vec<Vec<Piece>>), CutError> {
    let mut crossings: Vec<Crossing> = Vec::new();
    let mut pieces: Vec<Vec<Piece>> = vec![Vec::new(); mesh_geom.faces.len()];
    let mut tracer = trace::Tracer {
        mesh_geom,
        samples,
        eps,
        points: registry,
        crossings: &mut crossings,
        pieces: &mut pieces,
        seg: (0, 0),
    };
    for curve in &sampling.curves {
        let n = curve.samples.len();
        for j in 0..curve.segment_count() {
            tracer.segment(curve.first + j, curve.first + (j + 1) % n)?;
        }
    }
    Ok((crossings, pieces))
}

/// Step (3)'s input: the traced curve, face by face.
struct FacePieces<'a> {
    mesh_geom: &'a MeshGeom,
    /// Per input face, the pieces inside it or along its edges.
    pieces: &'a [Vec<Piece>],
    registry: &'a Points,
    crossings: &'a [Crossing],
    eps: f64,
}

impl FacePieces<'_> {
    /// Every input face as its cut faces (untouched ones as they are), in face order, and which
    /// of the `n_samples` samples were removed as islands.
    fn rebuild(&self, n_samples: usize) -> Result<(Vec<corners::Rebuilt>, Vec<bool>), CutError> {
        let touched = self.touched();
        let mut rebuilt = Vec::with_capacity(self.mesh_geom.faces.len());
        let mut island = vec![false; n_samples];
        for (f, face) in self.mesh_geom.faces.iter().enumerate() {
            if !touched[f] {
                rebuilt.push(corners::Rebuilt::Untouched(f));
                continue;
            }
            let input = arrangement::FaceInput {
                face: f,
                geom: face,
                pieces: &self.pieces[f],
                points: self.registry,
                crossings: self.crossings,
                eps: self.eps,
            };
            let out = arrangement::build(&input)?;
            for k in out.island_samples {
                island[k] = true;
            }
            rebuilt.extend(out.faces.into_iter().map(|c| corners::Rebuilt::Cut(f, c)));
        }
        Ok((rebuilt, island))
    }

    /// The faces the curve touches: with a piece, or with a curve point at a vertex or on an edge
    /// of theirs (which splits their boundary or makes a corner a curve corner, though no piece
    /// runs inside them).
    fn touched(&self) -> Vec<bool> {
        let mut touched: Vec<bool> = self.pieces.iter().map(|list| !list.is_empty()).collect();
        for &v in self.registry.by_vertex.keys() {
            for &(f, _) in self
                .mesh_geom
                .vertex_faces
                .get(v as usize)
                .map_or(&[][..], |l| l)
            {
                touched[f] = true;
            }
        }
        for key in self.registry.by_edge.keys() {
            for &(f, _) in self.mesh_geom.edge_faces(*key) {
                touched[f] = true;
            }
        }
        touched
    }
}

/// Where a surface point `p` of face `f` (in fan triangle `tri` at `bary`) lies: at a vertex of
/// the face (within ε), on one of its edges, or inside it; and the point snapped there.
fn classify(
    face: &FaceGeom,
    f: usize,
    tri: [u32; 3],
    p: DVec3,
    bary: [f64; 3],
    eps: f64,
    sample: usize,
) -> Result<(SurfaceLocation, DVec3), CutError> {
    if let Some(k) = (0..face.len()).find(|&k| (face.p3[k] - p).length() <= eps) {
        return Ok((SurfaceLocation::Vertex(face.verts[k]), face.p3[k]));
    }
    // On an edge: within ε of it, measured in the face's plane where it has one (a point the
    // f32 query put a hair outside the face counts too), else in space.
    let mut best: Option<(f64, usize, f64)> = None;
    for k in 0..face.len() {
        let (a3, b3) = face.edge3(k);
        let e = b3 - a3;
        let len2 = e.length_squared();
        if len2 == 0.0 {
            continue;
        }
        let s = (p - a3).dot(e) / len2;
        if !(0.0..=1.0).contains(&s) {
            continue;
        }
        let distance = match face.frame {
            Some(fr) => {
                let (a, b) = face.edge2(k);
                let e2 = b - a;
                (e2.perp_dot(fr.to2(p) - a) / e2.length().max(f64::MIN_POSITIVE)).abs()
            }
            None => (p - a3.lerp(b3, s)).length(),
        };
        if distance <= eps && best.is_none_or(|(d, _, _)| distance < d) {
            best = Some((distance, k, s));
        }
    }
    if let Some((_, k, s)) = best {
        let (u, v) = face.edge_verts(k);
        let (a3, b3) = face.edge3(k);
        let key = edge_key(u, v);
        let s_key = if u == key.0 { s } else { 1.0 - s };
        return Ok((
            SurfaceLocation::Edge {
                edge: [key.0, key.1],
                s: s_key,
            },
            a3.lerp(b3, s),
        ));
    }
    face.cuttable(f, sample)?;
    Ok((
        SurfaceLocation::Face {
            face: f,
            vertices: tri,
            barycentric: bary,
        },
        p,
    ))
}
