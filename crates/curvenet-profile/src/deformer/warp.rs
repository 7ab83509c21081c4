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

    /// The anchored point on a copy of the mesh with vertex positions `points`; `None` if a
    /// vertex it weighs is out of range.
    pub fn at(&self, points: &[Vec3]) -> Option<DVec3> {
        let mut weighed = self
            .vertices
            .iter()
            .zip(self.weights)
            .filter(|(_, w)| *w != 0.0);
        weighed
            .all(|(v, _)| (*v as usize) < points.len())
            .then(|| self.on(points))
    }

    /// [`Anchor::at`] on a copy of the mesh the anchor was made on (every vertex in range).
    pub(crate) fn on(&self, points: &[Vec3]) -> DVec3 {
        let mut out = DVec3::ZERO;
        for (v, w) in self.vertices.iter().zip(self.weights) {
            // Skipped, not multiplied by zero: an unused vertex must not turn the point into NaN.
            if w != 0.0 {
                out += points[*v as usize].as_dvec3() * w;
            }
        }
        out
    }

    /// The geometric normal (unnormalised) of the anchoring triangle on `points`; zero for a
    /// vertex anchor or a degenerate triangle, `None` if a vertex is out of range.
    pub fn normal(&self, points: &[Vec3]) -> Option<DVec3> {
        self.vertices
            .iter()
            .all(|v| (*v as usize) < points.len())
            .then(|| self.triangle_normal(points))
    }

    /// [`Anchor::normal`] on a copy of the mesh the anchor was made on.
    pub(crate) fn triangle_normal(&self, points: &[Vec3]) -> DVec3 {
        let [a, b, c] = self.vertices.map(|v| points[v as usize].as_dvec3());
        (b - a).cross(c - a)
    }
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

    #[test]
    fn anchors_follow_an_affine_map_of_the_mesh() {
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let map = |q: DVec3| DVec3::new(2.0 * q.x + q.y, q.z - 1.0, 3.0 * q.y + 0.5);
        let moved: Vec<Vec3> = points.iter().map(|q| map(q.as_dvec3()).as_vec3()).collect();
        // A face point, an edge point and a vertex, as the cut gives them.
        let face = Anchor::from_location(&SurfaceLocation::Face {
            face: 0,
            vertices: [0, 1, 2],
            barycentric: [0.3, 0.5, 0.2],
        });
        let p =
            points[0].as_dvec3() * 0.3 + points[1].as_dvec3() * 0.5 + points[2].as_dvec3() * 0.2;
        assert!((face.at(&points).unwrap() - p).length() < 1e-12);
        // Barycentric interpolation commutes with affine maps.
        assert!((face.at(&moved).unwrap() - map(p)).length() < 1e-6);
        let edge = Anchor::from_location(&SurfaceLocation::Edge {
            edge: [1, 2],
            s: 0.25,
        });
        let q = points[1].as_dvec3().lerp(points[2].as_dvec3(), 0.25);
        assert!((edge.at(&moved).unwrap() - map(q)).length() < 1e-6);
        assert_eq!(
            edge.normal(&points),
            Some(DVec3::ZERO),
            "an edge anchor has no triangle"
        );
        let v = Anchor::from_location(&SurfaceLocation::Vertex(2));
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
