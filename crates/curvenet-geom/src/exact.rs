//! An exact surface behind a tessellation: the hook that lets a [`Surface`] answer with points on
//! a smooth surface (a subdivision limit surface) rather than on its triangles.
//!
//! A [`Surface`] built with [`Surface::with_exact`] finds the closest point of its tessellation
//! first (BVH, as always) and hands it to the [`ExactSurface`] as the starting guess; the exact
//! surface moves it onto itself and supplies the true normal. Everything that takes a `&Surface`
//! (the authoring operations) then lands on the exact surface without knowing it exists. The
//! trait lives here, not with its implementation, so this crate needs nothing of OpenSubdiv.
//!
//! Length scales follow the *control* mesh, not the tessellation: handle sizes and snapping
//! thresholds are multiples of the local edge length, and a tessellation 4× finer than the cage
//! the artist modelled would shrink every handle 4×.
//!
//! [`Surface`]: crate::Surface
//! [`Surface::with_exact`]: crate::Surface::with_exact

use crate::SurfacePoint;
use glam::Vec3;

/// A point moved onto the exact surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactPoint {
    pub position: Vec3,
    /// Unit normal of the exact surface at `position`, on the side the tessellation's winding
    /// gives.
    pub normal: Vec3,
}

/// A smooth surface that a [`crate::Surface`]'s tessellation approximates.
pub trait ExactSurface: Send + Sync + std::fmt::Debug {
    /// The exact surface's closest point to `query`, starting from `near`, the tessellation's
    /// closest point (its `face` and `barycentric` locate it on the tessellation). `None` when
    /// it cannot improve on `near`; the surface then answers with the tessellation's point.
    fn project(&self, query: Vec3, near: &SurfacePoint) -> Option<ExactPoint>;

    /// The local edge length of the control mesh where tessellation polygon `face` lies.
    fn local_edge_length(&self, face: usize) -> Option<f32>;

    /// The area of the control-mesh polygon tessellation polygon `face` belongs to.
    fn face_area(&self, face: usize) -> Option<f32>;

    /// The control mesh's mean edge length.
    fn mean_edge_length(&self) -> f32;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PolyMesh, Surface};
    use std::sync::Arc;

    /// A sphere about the origin: the exact surface behind an octahedron.
    #[derive(Debug)]
    struct Sphere(f32);

    impl ExactSurface for Sphere {
        fn project(&self, query: Vec3, near: &SurfacePoint) -> Option<ExactPoint> {
            let n = query.try_normalize().unwrap_or(near.normal);
            Some(ExactPoint {
                position: n * self.0,
                normal: n,
            })
        }
        fn local_edge_length(&self, _face: usize) -> Option<f32> {
            Some(self.0)
        }
        fn face_area(&self, _face: usize) -> Option<f32> {
            Some(self.0 * self.0)
        }
        fn mean_edge_length(&self) -> f32 {
            self.0
        }
    }

    fn octahedron(r: f32) -> PolyMesh {
        let points = vec![
            Vec3::X * r,
            Vec3::Y * r,
            -Vec3::X * r,
            -Vec3::Y * r,
            Vec3::Z * r,
            -Vec3::Z * r,
        ];
        let faces: [i32; 24] = [
            0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 1, 0, 5, 2, 1, 5, 3, 2, 5, 0, 3, 5,
        ];
        PolyMesh::new(points, &[3; 8], &faces).unwrap()
    }

    #[test]
    fn closest_points_land_on_the_exact_surface_with_its_normal() {
        let mesh = octahedron(2.0);
        let plain = Surface::new(&mesh).unwrap();
        let exact = Surface::with_exact(&mesh, Arc::new(Sphere(2.0))).unwrap();
        assert!(plain.exact().is_none() && exact.exact().is_some());
        let q = Vec3::new(1.0, 1.0, 1.0) * 3.0;
        let (a, b) = (plain.closest(q).unwrap(), exact.closest(q).unwrap());
        // The octahedron's face centre is at distance 2/√3 from the origin; the sphere's at 2.
        assert!((a.position.length() - 2.0 / 3f32.sqrt()).abs() < 1e-5);
        assert!((b.position.length() - 2.0).abs() < 1e-5);
        assert!(b.normal.abs_diff_eq(q.normalize(), 1e-6));
        assert_eq!(b.normal, b.smooth_normal);
        assert!((b.distance - q.distance(b.position)).abs() < 1e-5);
        // The tessellation still says where on the triangles the point is.
        assert_eq!(a.face, b.face);
        assert_eq!(a.barycentric, b.barycentric);
        // Length scales come from the exact surface's control mesh.
        assert_eq!(exact.local_edge_length_at(&b), 2.0);
        assert_eq!(exact.face_area(b.face).unwrap(), 4.0);
        assert_eq!(exact.mean_edge_length(), 2.0);
        assert!(exact.face_area(8).is_err());
    }
}
