//! A polygon mesh prepared for closest-point queries: the surface curvenets are drawn on.
//!
//! [`Surface::new`] fan-triangulates every polygon (remembering which polygon each triangle came
//! from), computes polygon, triangle and area-weighted vertex normals, face adjacency through
//! shared vertices, and a parry3d BVH over the triangles. [`Surface::closest`] then answers
//! "where on the mesh is the point nearest to `p`" with the polygon, triangle, barycentric
//! coordinates, the triangle's geometric normal and a smooth normal interpolated from the vertex
//! normals. The smooth normal is the one to build tangent planes from: it varies continuously
//! across edges, so a handle computed on one side of an edge does not flip when the click lands on
//! the other.
//!
//! Length scales for handle sizes and snapping thresholds come from the mesh itself:
//! [`Surface::local_edge_length`] (the mean edge length of a polygon and the polygons around it)
//! and [`Surface::mean_edge_length`], so thresholds mean the same on a 1 mm prop and a 100 m set.
//!
//! Degenerate input never produces NaN: zero-area triangles are left out of the BVH (a closest
//! point is always on a triangle with area), and a polygon without area takes its normal from
//! its neighbours. parry3d works in glam 0.33 (through glamx) while this project uses glam 0.30;
//! values cross that boundary as plain `f32` triples.
//!
//! [`Surface::with_exact`] puts an [`ExactSurface`] behind the triangles (a subdivision limit
//! surface, say): closest points are then polished onto it and take its normal, while `face`,
//! `triangle` and `barycentric` still locate the tessellation's point next to it.

use crate::bounds::Aabb;
use crate::exact::ExactSurface;
use crate::mesh::{MeshError, PolyMesh};
use crate::normals;
use glam::Vec3;
use parry3d::math::Vector as PVec;
use parry3d::query::PointQueryWithLocation;
use parry3d::shape::TriMesh;
use std::sync::Arc;

/// Why a surface could not be built or queried.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("the mesh has no face with a non-zero area, so it has no surface to project onto")]
    NoArea,
    #[error(
        "the mesh has {0} triangles after triangulation, more than 32-bit indices can address"
    )]
    TooLarge(usize),
    #[error("query point {0:?} is not finite")]
    NonFiniteQuery([f32; 3]),
    #[error("face {face} is out of range for {faces} faces")]
    FaceOutOfRange { face: usize, faces: usize },
}

/// The closest point of a [`Surface`] to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The point on the surface.
    pub position: Vec3,
    /// Unit geometric normal of the triangle the point lies on (its polygon's winding).
    pub normal: Vec3,
    /// Unit normal interpolated from the area-weighted vertex normals with `barycentric`; smooth
    /// across edges, so use it for tangent planes.
    pub smooth_normal: Vec3,
    /// The polygon (index into the mesh's faces).
    pub face: usize,
    /// The triangle (index into [`Surface::triangles`]).
    pub triangle: usize,
    /// Weights of the triangle's three corners: `Σ barycentric[i] * points[triangle[i]]` is
    /// `position` (on a surface with an exact surface behind it, the tessellation's point next
    /// to `position`).
    pub barycentric: [f32; 3],
    /// Distance from the query point to `position`.
    pub distance: f32,
}

/// A mesh with a BVH for closest-point queries, normals and local length scales.
#[derive(Clone, Debug)]
pub struct Surface {
    points: Vec<Vec3>,
    /// Polygon `f` is `face_indices[face_starts[f]..face_starts[f + 1]]`.
    face_starts: Vec<usize>,
    face_indices: Vec<u32>,
    face_normals: Vec<Vec3>,
    face_areas: Vec<f32>,
    /// Sum of the polygon's edge lengths and its edge count.
    face_perimeters: Vec<f32>,
    triangles: Vec<[u32; 3]>,
    triangle_faces: Vec<u32>,
    triangle_normals: Vec<Vec3>,
    vertex_normals: Vec<Vec3>,
    /// Polygons around vertex `v` are `vertex_faces[vertex_starts[v]..vertex_starts[v + 1]]`.
    vertex_starts: Vec<usize>,
    vertex_faces: Vec<u32>,
    bvh: TriMesh,
    /// parry's triangle `i` is our triangle `bvh_triangles[i]` (degenerate ones are left out).
    bvh_triangles: Vec<u32>,
    bounds: Aabb,
    mean_edge_length: f32,
    /// The smooth surface the triangles approximate, if any ([`Surface::with_exact`]).
    exact: Option<Arc<dyn ExactSurface>>,
}

fn to_parry(p: Vec3) -> PVec {
    PVec::new(p.x, p.y, p.z)
}

fn from_parry(p: PVec) -> Vec3 {
    Vec3::new(p.x, p.y, p.z)
}

/// The checks of [`PolyMesh::new`], repeated because a `PolyMesh`'s fields are public.
fn check_mesh(mesh: &PolyMesh) -> Result<(), MeshError> {
    let mut expected = 0usize;
    for (face, &c) in mesh.face_counts.iter().enumerate() {
        if c < 3 {
            return Err(MeshError::FaceTooSmall {
                face,
                count: c.into(),
            });
        }
        expected += c as usize;
    }
    if expected != mesh.face_indices.len() {
        return Err(MeshError::IndexCountMismatch {
            expected,
            actual: mesh.face_indices.len(),
        });
    }
    let n = mesh.points.len();
    if let Some(at) = mesh.face_indices.iter().position(|&i| i as usize >= n) {
        return Err(MeshError::IndexOutOfRange {
            at,
            index: mesh.face_indices[at].into(),
            points: n,
        });
    }
    crate::mesh::check_finite(&mesh.points)
}

impl Surface {
    /// Prepares `mesh` for queries. Fails on malformed topology or non-finite points, and on a mesh
    /// none of whose faces has an area.
    pub fn new(mesh: &PolyMesh) -> Result<Surface, SurfaceError> {
        check_mesh(mesh)?;
        let points = mesh.points.clone();
        let nf = mesh.face_counts.len();
        let mut face_starts = Vec::with_capacity(nf + 1);
        face_starts.push(0usize);
        for &c in &mesh.face_counts {
            let last = face_starts.last().copied().unwrap_or(0);
            face_starts.push(last + c as usize);
        }
        let face_indices = mesh.face_indices.clone();
        let face = |f: usize| &face_indices[face_starts[f]..face_starts[f + 1]];

        // Fan triangulation, triangle normals, polygon vector areas (Newell) and perimeters.
        let mut triangles = Vec::with_capacity(face_indices.len().saturating_sub(2 * nf));
        let mut triangle_faces = Vec::with_capacity(triangles.capacity());
        let mut triangle_normals = Vec::with_capacity(triangles.capacity());
        let mut triangle_ok = Vec::with_capacity(triangles.capacity());
        let mut vector_areas = Vec::with_capacity(nf);
        let mut face_perimeters = Vec::with_capacity(nf);
        for f in 0..nf {
            let vs = face(f);
            let (area, perimeter) = normals::vector_area(&points, vs);
            vector_areas.push(area);
            face_perimeters.push(perimeter);
            let a = points[vs[0] as usize];
            for k in 1..vs.len() - 1 {
                let (b, c) = (points[vs[k] as usize], points[vs[k + 1] as usize]);
                let cross = (b - a).cross(c - a);
                let edge = a.distance(b).max(b.distance(c)).max(c.distance(a));
                let ok = !normals::is_degenerate(cross, edge);
                triangles.push([vs[0], vs[k], vs[k + 1]]);
                triangle_faces.push(f as u32);
                triangle_normals.push(if ok { cross.normalize() } else { Vec3::ZERO });
                triangle_ok.push(ok);
            }
        }
        if triangles.len() > u32::MAX as usize {
            return Err(SurfaceError::TooLarge(triangles.len()));
        }

        let adjacency = normals::VertexFaces::new(points.len(), &face_starts, &face_indices);
        let face_areas: Vec<f32> = vector_areas.iter().map(|a| a.length()).collect();
        let face_has_normal: Vec<bool> = (0..nf)
            .map(|f| normals::has_area(face_areas[f], face_perimeters[f]))
            .collect();
        let face_normals =
            normals::face_normals(&points, face, &vector_areas, &face_has_normal, &adjacency);
        for (t, n) in triangle_normals.iter_mut().enumerate() {
            if !triangle_ok[t] {
                *n = face_normals[triangle_faces[t] as usize];
            }
        }
        let vertex_normals =
            normals::vertex_normals(&adjacency, &vector_areas, &face_has_normal, &face_normals);
        let normals::VertexFaces {
            starts: vertex_starts,
            faces: vertex_faces,
        } = adjacency;

        // BVH over the triangles with an area.
        let bvh_triangles: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&t| triangle_ok[t as usize])
            .collect();
        if bvh_triangles.is_empty() {
            return Err(SurfaceError::NoArea);
        }
        let bvh_indices: Vec<[u32; 3]> = bvh_triangles
            .iter()
            .map(|&t| triangles[t as usize])
            .collect();
        let bvh = TriMesh::new(points.iter().map(|&p| to_parry(p)).collect(), bvh_indices)
            .map_err(|_| SurfaceError::NoArea)?;

        let bounds = Aabb::from_points(&points);
        let edges = face_indices.len();
        let mean_edge_length = if edges == 0 {
            0.0
        } else {
            (face_perimeters.iter().map(|&p| f64::from(p)).sum::<f64>() / edges as f64) as f32
        };
        Ok(Surface {
            points,
            face_starts,
            face_indices,
            face_normals,
            face_areas,
            face_perimeters,
            triangles,
            triangle_faces,
            triangle_normals,
            vertex_normals,
            vertex_starts,
            vertex_faces,
            bvh,
            bvh_triangles,
            bounds,
            mean_edge_length,
            exact: None,
        })
    }

    /// Prepares `tessellation`, a fine polygonal approximation of `exact`, for queries whose
    /// answers lie on `exact`: closest points are polished onto it and take its normal, and
    /// length scales are the control mesh's (see [`crate::exact`]).
    pub fn with_exact(
        tessellation: &PolyMesh,
        exact: Arc<dyn ExactSurface>,
    ) -> Result<Surface, SurfaceError> {
        let mut s = Surface::new(tessellation)?;
        s.exact = Some(exact);
        Ok(s)
    }

    /// The exact surface behind the tessellation, if any.
    pub fn exact(&self) -> Option<&dyn ExactSurface> {
        self.exact.as_deref()
    }

    /// The closest point of the surface to `p`: on the exact surface, if there is one
    /// ([`Surface::with_exact`]), else on the triangles.
    pub fn closest(&self, p: Vec3) -> Result<SurfacePoint, SurfaceError> {
        let mut at = self.closest_on_tessellation(p)?;
        if let Some(x) = self.exact.as_ref().and_then(|e| e.project(p, &at)) {
            if x.position.is_finite() && x.normal.is_finite() {
                // The exact surface is smooth: its normal is both the geometric and the smooth one.
                at.position = x.position;
                at.normal = x.normal;
                at.smooth_normal = x.normal;
                at.distance = p.distance(x.position);
            }
        }
        Ok(at)
    }

    /// The closest point of the triangles to `p`, ignoring any exact surface.
    pub fn closest_on_tessellation(&self, p: Vec3) -> Result<SurfacePoint, SurfaceError> {
        if !p.is_finite() {
            return Err(SurfaceError::NonFiniteQuery(p.to_array()));
        }
        let (proj, (part, location)) = self
            .bvh
            .project_local_point_and_get_location_with_max_dist(to_parry(p), false, f32::MAX)
            .ok_or(SurfaceError::NonFiniteQuery(p.to_array()))?;
        let triangle = self
            .bvh_triangles
            .get(part as usize)
            .copied()
            .unwrap_or_default() as usize;
        let corners = self.triangles[triangle].map(|i| self.points[i as usize]);
        let position = from_parry(proj.point);
        let barycentric = location
            .barycentric_coordinates()
            .filter(|b| b.iter().all(|x| x.is_finite()))
            .unwrap_or_else(|| barycentric(position, corners));
        let normal = self.triangle_normals[triangle];
        let smooth: Vec3 = (0..3)
            .map(|k| self.vertex_normals[self.triangles[triangle][k] as usize] * barycentric[k])
            .sum();
        let smooth_normal = match smooth.try_normalize() {
            Some(n) => n,
            None => normal,
        };
        Ok(SurfacePoint {
            position,
            normal,
            smooth_normal,
            face: self.triangle_faces[triangle] as usize,
            triangle,
            barycentric,
            distance: p.distance(position),
        })
    }

    /// The mean edge length of polygon `face` and of every polygon sharing a vertex with it: the
    /// mesh's resolution where `face` is. Falls back to [`Surface::mean_edge_length`] where all of
    /// those edges have zero length.
    pub fn local_edge_length(&self, face: usize) -> Result<f32, SurfaceError> {
        let vs = self.face(face)?;
        if let Some(l) = self.exact.as_ref().and_then(|e| e.local_edge_length(face)) {
            return Ok(l);
        }
        let mut ring: Vec<u32> = Vec::new();
        for &v in vs {
            let (s, e) = (
                self.vertex_starts[v as usize],
                self.vertex_starts[v as usize + 1],
            );
            ring.extend_from_slice(&self.vertex_faces[s..e]);
        }
        ring.sort_unstable();
        ring.dedup();
        let (mut sum, mut n) = (0.0f64, 0usize);
        for &f in &ring {
            let f = f as usize;
            sum += f64::from(self.face_perimeters[f]);
            n += self.face_starts[f + 1] - self.face_starts[f];
        }
        let local = if n == 0 { 0.0 } else { (sum / n as f64) as f32 };
        Ok(if local > 0.0 && local.is_finite() {
            local
        } else {
            self.mean_edge_length
        })
    }

    /// The local edge length where a closest-point query landed.
    pub fn local_edge_length_at(&self, at: &SurfacePoint) -> f32 {
        self.local_edge_length(at.face)
            .unwrap_or(self.mean_edge_length())
    }

    /// Mean length of the polygons' edges (a shared edge counted once per polygon using it), as
    /// [`PolyMesh::mean_edge_length`] computes it.
    pub fn mean_edge_length(&self) -> f32 {
        match &self.exact {
            Some(e) => e.mean_edge_length(),
            None => self.mean_edge_length,
        }
    }

    /// Bounding box of the mesh's points.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    pub fn num_faces(&self) -> usize {
        self.face_normals.len()
    }

    /// The vertex indices of polygon `face`.
    pub fn face(&self, face: usize) -> Result<&[u32], SurfaceError> {
        if face >= self.num_faces() {
            return Err(SurfaceError::FaceOutOfRange {
                face,
                faces: self.num_faces(),
            });
        }
        Ok(&self.face_indices[self.face_starts[face]..self.face_starts[face + 1]])
    }

    /// Unit normal of polygon `face` (Newell's method; borrowed from its neighbours where the
    /// polygon has no area).
    pub fn face_normal(&self, face: usize) -> Result<Vec3, SurfaceError> {
        self.face(face)?;
        Ok(self.face_normals[face])
    }

    /// Area of polygon `face` (the length of its vector area; for a planar polygon, its area).
    pub fn face_area(&self, face: usize) -> Result<f32, SurfaceError> {
        self.face(face)?;
        if let Some(a) = self.exact.as_ref().and_then(|e| e.face_area(face)) {
            return Ok(a);
        }
        Ok(self.face_areas[face])
    }

    /// The fan triangles of every polygon, in polygon order.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The polygon each triangle came from.
    pub fn triangle_faces(&self) -> &[u32] {
        &self.triangle_faces
    }

    /// Unit area-weighted vertex normals, one per mesh point (+Z for points no face uses).
    pub fn vertex_normals(&self) -> &[Vec3] {
        &self.vertex_normals
    }
}

/// Barycentric coordinates of `p` (assumed in the triangle's plane) in triangle `t`.
fn barycentric(p: Vec3, t: [Vec3; 3]) -> [f32; 3] {
    let (e0, e1, e2) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (e2.dot(e0), e2.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() <= f32::MIN_POSITIVE || !den.is_finite() {
        return [1.0, 0.0, 0.0];
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    [1.0 - v - w, v, w]
}
