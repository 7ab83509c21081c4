//! The `preceding` rest pose (paper §5): the deformer is bound once, in the projection pose, but
//! each frame it layers on the mesh as the preceding deformers (skinning, earlier curvenets) left
//! it. The bind-time cut mesh and samples are carried onto that surface through anchors fixed at
//! bind time — three input vertices and weights each — so the rest polygons, rest samples and
//! rest frames of the frame are read on the incoming surface while K and its factor stay as
//! they are.
//!
//! A sample's offset from the surface (q̆ − p̆, usually tiny) turns with the triangle it sits on,
//! by the smallest rotation between that triangle's bind-time and incoming normals.

use crate::cut::SurfaceLocation;
use crate::frames::smallest_rotation;
use curvenet_geom::surface::{Surface, SurfaceError};
use glam::{DMat3, DVec3, Vec3};

/// A point of the projection-pose surface held by three input vertices and weights, so the same
/// point can be found on any deformed copy of the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    pub vertices: [u32; 3],
    pub weights: [f64; 3],
}

impl Anchor {
    /// Exactly input vertex `v`.
    pub fn vertex(v: u32) -> Anchor {
        Anchor {
            vertices: [v; 3],
            weights: [1.0, 0.0, 0.0],
        }
    }

    /// The same point as a cut-cell location (vertex, edge point or face point).
    pub fn from_location(location: &SurfaceLocation) -> Anchor {
        match *location {
            SurfaceLocation::Vertex(v) => Anchor::vertex(v),
            SurfaceLocation::Edge { edge, s } => Anchor {
                vertices: [edge[0], edge[1], edge[1]],
                weights: [1.0 - s, s, 0.0],
            },
            SurfaceLocation::Face {
                vertices,
                barycentric,
                ..
            } => Anchor {
                vertices,
                weights: barycentric,
            },
        }
    }

    /// The closest point of `surface` to `p`, with weights recomputed in f64 (the surface answers
    /// in f32, which would leave 1e-7 of slack in every warped corner).
    pub fn closest(surface: &Surface, p: DVec3) -> Result<Anchor, SurfaceError> {
        let hit = surface.closest(p.as_vec3())?;
        let tri =
            surface
                .triangles()
                .get(hit.triangle)
                .copied()
                .ok_or(SurfaceError::FaceOutOfRange {
                    face: hit.triangle,
                    faces: surface.triangles().len(),
                })?;
        let corner = |i: usize| {
            surface
                .points()
                .get(tri[i] as usize)
                .map(|q| q.as_dvec3())
                .unwrap_or(DVec3::NAN)
        };
        let weights = barycentric(p, [corner(0), corner(1), corner(2)])
            .unwrap_or(hit.barycentric.map(f64::from));
        Ok(Anchor {
            vertices: tri,
            weights,
        })
    }

    /// The anchored point on a copy of the mesh with vertex positions `points`.
    pub fn at(&self, points: &[Vec3]) -> Option<DVec3> {
        let mut out = DVec3::ZERO;
        for (v, w) in self.vertices.iter().zip(self.weights) {
            if w != 0.0 {
                out += points.get(*v as usize)?.as_dvec3() * w;
            }
        }
        Some(out)
    }

    /// The geometric normal (unnormalised) of the anchoring triangle on `points`; zero for a
    /// vertex anchor or a degenerate triangle.
    pub fn normal(&self, points: &[Vec3]) -> Option<DVec3> {
        let [a, b, c] = self
            .vertices
            .map(|v| points.get(v as usize).map(|p| p.as_dvec3()));
        let (a, b, c) = (a?, b?, c?);
        Some((b - a).cross(c - a))
    }
}

/// Weights of the point of triangle `t`'s plane nearest `p`, or `None` for a degenerate triangle.
fn barycentric(p: DVec3, t: [DVec3; 3]) -> Option<[f64; 3]> {
    let (e0, e1, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (d.dot(e0), d.dot(e1));
    let det = d00 * d11 - d01 * d01;
    if !det.is_finite() || det.abs() <= f64::EPSILON * d00 * d11 {
        return None;
    }
    let v = (d11 * d20 - d01 * d21) / det;
    let w = (d00 * d21 - d01 * d20) / det;
    Some([1.0 - v - w, v, w])
}

/// The rotation carrying the bind-time normal of an anchor's triangle to its incoming normal;
/// identity where either is degenerate.
pub(crate) fn turn(bind: DVec3, incoming: DVec3) -> DMat3 {
    let (a, b) = (bind.normalize_or_zero(), incoming.normalize_or_zero());
    if a == DVec3::ZERO || b == DVec3::ZERO {
        return DMat3::IDENTITY;
    }
    smallest_rotation(a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvenet_geom::mesh::PolyMesh;

    fn square() -> PolyMesh {
        PolyMesh::new(
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            &[4],
            &[0, 1, 2, 3],
        )
        .unwrap()
    }

    #[test]
    fn anchors_follow_an_affine_map_of_the_mesh() {
        let mesh = square();
        let surface = Surface::new(&mesh).unwrap();
        let p = DVec3::new(0.3, 0.7, 0.0);
        let a = Anchor::closest(&surface, p).unwrap();
        assert!((a.at(&mesh.points).unwrap() - p).length() < 1e-12);
        // Barycentric interpolation commutes with affine maps.
        let map = |q: DVec3| DVec3::new(2.0 * q.x + q.y, q.z - 1.0, 3.0 * q.y + 0.5);
        let moved: Vec<Vec3> = mesh
            .points
            .iter()
            .map(|q| map(q.as_dvec3()).as_vec3())
            .collect();
        assert!((a.at(&moved).unwrap() - map(p)).length() < 1e-6);
        let v = Anchor::vertex(2);
        assert_eq!(v.at(&moved).unwrap(), moved[2].as_dvec3());
        assert!(Anchor::vertex(9).at(&moved).is_none());
    }

    #[test]
    fn turn_rotates_the_bind_normal_onto_the_incoming_one() {
        let r = turn(DVec3::Z * 2.0, DVec3::new(0.0, 1.0, 1.0));
        assert!((r * DVec3::Z - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-12);
        assert_eq!(turn(DVec3::ZERO, DVec3::X), DMat3::IDENTITY);
    }
}
