//! A [`Surface`] with an exact surface behind its tessellation answers on the exact surface.

use curvenet_geom::glam::Vec3;
use curvenet_geom::{ExactPoint, ExactSurface, Surface, SurfacePoint};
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

#[test]
fn closest_points_land_on_the_exact_surface_with_its_normal() {
    let mesh = curvenet_testkit::octahedron(2.0);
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
