//! Polygon meshes as USD describes them: a point array and faces given as vertex counts plus a
//! flat index list. Faces may mix triangles, quads and n-gons.

use crate::bounds::Aabb;
use crate::normals;
use glam::Vec3;

/// What can be wrong with a mesh's arrays. Messages name the element so the caller, who knows the
/// file and prim, can add those and print one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("face {face} has {count} vertices; a face needs at least 3")]
    FaceTooSmall { face: usize, count: i64 },
    #[error("faceVertexCounts add up to {expected} but faceVertexIndices has {actual} entries")]
    IndexCountMismatch { expected: usize, actual: usize },
    #[error("faceVertexIndices[{at}] = {index} is out of range for {points} points")]
    IndexOutOfRange {
        at: usize,
        index: i64,
        points: usize,
    },
    #[error("point {index} is not finite ({value:?})")]
    NonFinitePoint { index: usize, value: [f32; 3] },
}

/// A polygon mesh with validated topology.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyMesh {
    pub points: Vec<Vec3>,
    pub face_counts: Vec<u32>,
    pub face_indices: Vec<u32>,
}

impl PolyMesh {
    /// Builds a mesh from USD's signed arrays, checking every count and index.
    pub fn new(
        points: Vec<Vec3>,
        face_counts: &[i32],
        face_indices: &[i32],
    ) -> Result<PolyMesh, MeshError> {
        let mut counts = Vec::with_capacity(face_counts.len());
        let mut expected = 0usize;
        for (face, &c) in face_counts.iter().enumerate() {
            if c < 3 {
                return Err(MeshError::FaceTooSmall {
                    face,
                    count: c.into(),
                });
            }
            counts.push(c as u32);
            expected += c as usize;
        }
        if expected != face_indices.len() {
            return Err(MeshError::IndexCountMismatch {
                expected,
                actual: face_indices.len(),
            });
        }
        let mut indices = Vec::with_capacity(face_indices.len());
        for (at, &i) in face_indices.iter().enumerate() {
            if i < 0 || i as usize >= points.len() {
                return Err(MeshError::IndexOutOfRange {
                    at,
                    index: i.into(),
                    points: points.len(),
                });
            }
            indices.push(i as u32);
        }
        check_finite(&points)?;
        Ok(PolyMesh {
            points,
            face_counts: counts,
            face_indices: indices,
        })
    }

    pub fn num_faces(&self) -> usize {
        self.face_counts.len()
    }

    /// The vertex indices of each face, in order.
    pub fn faces(&self) -> impl Iterator<Item = &[u32]> + '_ {
        let mut start = 0usize;
        self.face_counts.iter().map(move |&c| {
            let face = &self.face_indices[start..start + c as usize];
            start += c as usize;
            face
        })
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(&self.points)
    }

    /// Unit vertex normals of the mesh posed at `points` (same count as the mesh's), for USD's
    /// default right-handed winding, by the crate's one normal rule (area-weighted, with
    /// fallbacks for polygons and vertices without area; see `normals.rs`).
    pub fn vertex_normals(&self, points: &[Vec3]) -> Vec<Vec3> {
        let mut face_starts = Vec::with_capacity(self.face_counts.len() + 1);
        face_starts.push(0usize);
        for &c in &self.face_counts {
            face_starts.push(face_starts[face_starts.len() - 1] + c as usize);
        }
        let face = |f: usize| &self.face_indices[face_starts[f]..face_starts[f + 1]];
        let adjacency = normals::VertexFaces::new(points.len(), &face_starts, &self.face_indices);
        let (vector_areas, with_area): (Vec<Vec3>, Vec<bool>) = (0..self.face_counts.len())
            .map(|f| {
                let (area, perimeter) = normals::vector_area(points, face(f));
                (area, normals::has_area(area.length(), perimeter))
            })
            .unzip();
        let face_normals =
            normals::face_normals(points, face, &vector_areas, &with_area, &adjacency);
        normals::vertex_normals(&adjacency, &vector_areas, &with_area, &face_normals)
    }

    /// Mean length of the faces' edges (each shared edge counted once per face using it). This is
    /// the mesh's natural length scale for sampling and for snapping thresholds.
    pub fn mean_edge_length(&self) -> f32 {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for face in self.faces() {
            for k in 0..face.len() {
                let a = self.points[face[k] as usize];
                let b = self.points[face[(k + 1) % face.len()] as usize];
                sum += f64::from(a.distance(b));
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            (sum / n as f64) as f32
        }
    }
}

/// Fails on the first NaN or infinite coordinate.
pub fn check_finite(points: &[Vec3]) -> Result<(), MeshError> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(MeshError::NonFinitePoint {
            index,
            value: points[index].to_array(),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_points() -> Vec<Vec3> {
        vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]
    }

    #[test]
    fn mixed_faces_iterate_in_order() {
        let m = PolyMesh::new(quad_points(), &[3, 3], &[0, 1, 2, 0, 2, 3]).unwrap();
        let faces: Vec<_> = m.faces().collect();
        assert_eq!(faces, vec![&[0u32, 1, 2][..], &[0, 2, 3][..]]);
        let quad = PolyMesh::new(quad_points(), &[4], &[0, 1, 2, 3]).unwrap();
        assert!((quad.mean_edge_length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn vertex_normals_of_a_flat_quad_point_up() {
        let quad = PolyMesh::new(quad_points(), &[4], &[0, 1, 2, 3]).unwrap();
        for n in quad.vertex_normals(&quad.points) {
            assert!(n.abs_diff_eq(Vec3::Z, 1e-6));
        }
        let flipped: Vec<Vec3> = quad
            .points
            .iter()
            .map(|p| Vec3::new(p.x, -p.y, p.z))
            .collect();
        assert!(quad.vertex_normals(&flipped)[0].abs_diff_eq(-Vec3::Z, 1e-6));
    }

    /// One rule for normals: a mesh's vertex normals are the same whether asked of the mesh or of
    /// its [`crate::Surface`], including where a polygon has no area (a collapsed triangle
    /// beside a tilted quad takes the quad's direction, not zero).
    #[test]
    fn vertex_normals_follow_the_surface_rule_where_faces_have_no_area() {
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
            // Collinear with points 0 and 1: the triangle 0-1-4 has no area.
            Vec3::new(2.0, 0.0, 0.0),
        ];
        let mesh = PolyMesh::new(points, &[4, 3], &[0, 1, 2, 3, 0, 1, 4]).unwrap();
        let from_mesh = mesh.vertex_normals(&mesh.points);
        let surface = crate::Surface::new(&mesh).unwrap();
        assert_eq!(from_mesh, surface.vertex_normals());
        let tilted = Vec3::new(0.0, -1.0, 1.0).normalize();
        // Point 4 touches only the collapsed triangle, which takes its neighbours' direction.
        assert!(from_mesh[4].abs_diff_eq(tilted, 1e-6), "{}", from_mesh[4]);
        assert!(from_mesh[2].abs_diff_eq(tilted, 1e-6));
    }

    #[test]
    fn bad_topology_is_named() {
        assert_eq!(
            PolyMesh::new(quad_points(), &[4], &[0, 1, 2, 7]),
            Err(MeshError::IndexOutOfRange {
                at: 3,
                index: 7,
                points: 4
            })
        );
        assert_eq!(
            PolyMesh::new(quad_points(), &[4], &[0, 1, 2]),
            Err(MeshError::IndexCountMismatch {
                expected: 4,
                actual: 3
            })
        );
        assert_eq!(
            PolyMesh::new(quad_points(), &[2], &[0, 1]),
            Err(MeshError::FaceTooSmall { face: 0, count: 2 })
        );
        let mut pts = quad_points();
        pts[2].y = f32::NAN;
        assert!(matches!(
            PolyMesh::new(pts, &[4], &[0, 1, 2, 3]),
            Err(MeshError::NonFinitePoint { index: 2, .. })
        ));
    }
}
