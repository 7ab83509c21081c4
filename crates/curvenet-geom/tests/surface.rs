//! Closest points, normals and length scales of a [`Surface`] on planes, spheres, mixed polygons
//! and broken input.

use curvenet_geom::glam::Vec3;
use curvenet_geom::{MeshError, PolyMesh, Surface, SurfaceError, SurfacePoint};

/// An `n × n` grid of unit quads in the plane z = 0, from the origin.
fn grid(n: u32) -> PolyMesh {
    curvenet_testkit::Grid::new(n).mesh()
}

/// A UV sphere of radius `r` (quads, with triangle fans at the poles).
fn sphere(r: f32, seg: u32, rings: u32) -> PolyMesh {
    let mut points = vec![Vec3::new(0.0, 0.0, -r)];
    for j in 1..rings {
        let phi = std::f32::consts::PI * (j as f32 / rings as f32) - std::f32::consts::FRAC_PI_2;
        for i in 0..seg {
            let th = std::f32::consts::TAU * i as f32 / seg as f32;
            points.push(r * Vec3::new(phi.cos() * th.cos(), phi.cos() * th.sin(), phi.sin()));
        }
    }
    points.push(Vec3::new(0.0, 0.0, r));
    let top = points.len() as u32 - 1;
    let ring = |j: u32, i: u32| 1 + (j - 1) * seg + i % seg;
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    for i in 0..seg {
        counts.push(3);
        indices.extend([0, ring(1, i + 1), ring(1, i)]);
    }
    for j in 1..rings - 1 {
        for i in 0..seg {
            counts.push(4);
            indices.extend([
                ring(j, i),
                ring(j, i + 1),
                ring(j + 1, i + 1),
                ring(j + 1, i),
            ]);
        }
    }
    for i in 0..seg {
        counts.push(3);
        indices.extend([ring(rings - 1, i), ring(rings - 1, i + 1), top]);
    }
    PolyMesh {
        points,
        face_counts: counts,
        face_indices: indices,
    }
}

fn assert_unit(n: Vec3) {
    assert!((n.length() - 1.0).abs() < 1e-5, "{n:?} is not unit");
}

fn reproduces(s: &Surface, sp: &SurfacePoint) -> Vec3 {
    let t = s.triangles()[sp.triangle];
    (0..3)
        .map(|k| s.points()[t[k] as usize] * sp.barycentric[k])
        .sum()
}

#[test]
fn closest_point_on_a_plane() {
    let s = Surface::new(&grid(4)).unwrap();
    assert!((s.mean_edge_length() - 1.0).abs() < 1e-6);
    assert_eq!(s.triangles().len(), 32);
    for &(x, y, h) in &[
        (0.3, 0.6, 0.5),
        (2.5, 1.25, -2.0),
        (3.99, 3.99, 1e-3),
        (2.0, 2.0, 1.0),
    ] {
        let sp = s.closest(Vec3::new(x, y, h)).unwrap();
        assert!(
            sp.position.abs_diff_eq(Vec3::new(x, y, 0.0), 1e-5),
            "{sp:?}"
        );
        assert!((sp.distance - f32::abs(h)).abs() < 1e-5);
        assert!(sp.normal.abs_diff_eq(Vec3::Z, 1e-6));
        assert!(sp.smooth_normal.abs_diff_eq(Vec3::Z, 1e-6));
        // The polygon is the unit square containing (x, y).
        let f = sp.face;
        let corner = s.points()[s.face(f).unwrap()[0] as usize];
        assert!(
            x >= corner.x - 1e-5 && x <= corner.x + 1.0 + 1e-5,
            "{f} {corner}"
        );
        assert!(y >= corner.y - 1e-5 && y <= corner.y + 1.0 + 1e-5);
        assert_eq!(s.triangle_faces()[sp.triangle] as usize, f);
        assert!(reproduces(&s, &sp).abs_diff_eq(sp.position, 1e-5));
        assert!((sp.barycentric.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
    // Beyond the border the closest point is on the boundary.
    let sp = s.closest(Vec3::new(-1.0, 2.0, 0.0)).unwrap();
    assert!(sp.position.abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-5));
    assert!((sp.distance - 1.0).abs() < 1e-5);
}

#[test]
fn closest_point_on_a_sphere() {
    let r = 2.0;
    let s = Surface::new(&sphere(r, 48, 24)).unwrap();
    // The polygons' chords sag by at most r (1 - cos(π / 24)).
    let sag = r * (1.0 - (std::f32::consts::PI / 24.0).cos()) + 1e-4;
    for &d in &[
        Vec3::new(1.0, 0.3, 0.2),
        Vec3::new(-0.2, 0.1, 1.0),
        Vec3::new(0.0, -1.0, -0.7),
        Vec3::new(0.05, 0.02, -1.0),
    ] {
        let dir = d.normalize();
        for scale in [0.5, 1.5, 3.0] {
            let sp = s.closest(dir * r * scale).unwrap();
            assert!((sp.position.length() - r).abs() <= sag, "{sp:?}");
            assert!(sp.position.normalize().dot(dir) > 0.995);
            assert_unit(sp.normal);
            assert_unit(sp.smooth_normal);
            // Outward winding: both normals point away from the centre.
            assert!(sp.normal.dot(dir) > 0.95);
            assert!(sp.smooth_normal.dot(dir) > 0.99);
            assert!(reproduces(&s, &sp).abs_diff_eq(sp.position, 1e-4));
            assert!((sp.distance - sp.position.distance(dir * r * scale)).abs() < 1e-5);
        }
    }
    for n in s.vertex_normals() {
        assert_unit(*n);
    }
}

#[test]
fn mixed_polygons_map_triangles_to_their_face() {
    // A triangle, a quad and a pentagon side by side in z = 0.
    let points = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
        Vec3::new(3.5, 0.5, 0.0),
        Vec3::new(3.0, 1.0, 0.0),
    ];
    let mesh = PolyMesh::new(points, &[3, 4, 5], &[0, 1, 2, 1, 4, 5, 3, 4, 6, 7, 8, 5]).unwrap();
    let s = Surface::new(&mesh).unwrap();
    assert_eq!(s.triangle_faces(), &[0, 1, 1, 2, 2, 2]);
    for (p, face) in [
        (Vec3::new(0.2, 0.2, 1.0), 0),
        (Vec3::new(1.5, 0.5, 1.0), 1),
        (Vec3::new(3.2, 0.5, -1.0), 2),
    ] {
        let sp = s.closest(p).unwrap();
        assert_eq!(sp.face, face);
        assert!(sp.normal.abs_diff_eq(Vec3::Z, 1e-6));
    }
    assert!((s.face_area(2).unwrap() - 1.25).abs() < 1e-6);
    assert!(matches!(
        s.face_area(3),
        Err(SurfaceError::FaceOutOfRange { face: 3, faces: 3 })
    ));
}

#[test]
fn degenerate_faces_give_finite_unit_normals() {
    // The grid with its middle row of quads collapsed to zero height: those quads have no
    // area, and their vertices are shared with proper quads on both sides.
    let mut mesh = grid(3);
    for i in 0..4 {
        mesh.points[8 + i] = mesh.points[4 + i];
    }
    // Plus one isolated polygon with no area at all, far away.
    let base = mesh.points.len() as u32;
    mesh.points.extend([Vec3::splat(10.0); 3]);
    mesh.face_counts.push(3);
    mesh.face_indices.extend([base, base + 1, base + 2]);
    let s = Surface::new(&mesh).unwrap();
    for f in 0..s.num_faces() {
        assert_unit(s.face_normal(f).unwrap());
    }
    for f in 3..6 {
        assert!(s.face_normal(f).unwrap().abs_diff_eq(Vec3::Z, 1e-6));
    }
    for n in s.vertex_normals() {
        assert_unit(*n);
    }
    for p in [
        Vec3::new(1.5, 1.0, 0.3),
        Vec3::splat(10.0),
        Vec3::new(0.5, 1.0, -1.0),
    ] {
        let sp = s.closest(p).unwrap();
        assert_unit(sp.normal);
        assert_unit(sp.smooth_normal);
        assert!(sp.barycentric.iter().all(|b| b.is_finite()));
        assert!(sp.position.is_finite());
    }
}

#[test]
fn local_edge_length_follows_the_mesh_resolution() {
    // Fine quads (edge 0.25) on the left half, unit quads on the right half.
    let mut points = Vec::new();
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    let mut quad = |pts: &mut Vec<Vec3>, x: f32, y: f32, e: f32| {
        let b = pts.len() as u32;
        pts.extend([
            Vec3::new(x, y, 0.0),
            Vec3::new(x + e, y, 0.0),
            Vec3::new(x + e, y + e, 0.0),
            Vec3::new(x, y + e, 0.0),
        ]);
        counts.push(4);
        indices.extend([b, b + 1, b + 2, b + 3]);
    };
    quad(&mut points, 0.0, 0.0, 0.25);
    quad(&mut points, 10.0, 0.0, 1.0);
    let s = Surface::new(&PolyMesh {
        points,
        face_counts: counts,
        face_indices: indices,
    })
    .unwrap();
    assert!((s.local_edge_length(0).unwrap() - 0.25).abs() < 1e-6);
    assert!((s.local_edge_length(1).unwrap() - 1.0).abs() < 1e-6);
    assert!((s.mean_edge_length() - 0.625).abs() < 1e-6);
    let g = Surface::new(&grid(4)).unwrap();
    let mut scaled = grid(4);
    for p in &mut scaled.points {
        *p *= 100.0;
    }
    let gs = Surface::new(&scaled).unwrap();
    for f in 0..16 {
        let (a, b) = (
            g.local_edge_length(f).unwrap(),
            gs.local_edge_length(f).unwrap(),
        );
        assert!((b / a - 100.0).abs() < 1e-3);
    }
    assert!((gs.bounds().diagonal() / g.bounds().diagonal() - 100.0).abs() < 1e-3);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut m = grid(1);
    m.face_indices[2] = 99;
    assert!(matches!(
        Surface::new(&m),
        Err(SurfaceError::Mesh(MeshError::IndexOutOfRange { .. }))
    ));
    let mut m = grid(1);
    m.face_counts = vec![2];
    assert!(matches!(Surface::new(&m), Err(SurfaceError::Mesh(_))));
    let mut m = grid(1);
    m.points[0].x = f32::NAN;
    assert!(matches!(Surface::new(&m), Err(SurfaceError::Mesh(_))));
    assert_eq!(
        Surface::new(&PolyMesh::default()).unwrap_err(),
        SurfaceError::NoArea
    );
    let flat = PolyMesh {
        points: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        face_counts: vec![3],
        face_indices: vec![0, 1, 2],
    };
    assert_eq!(Surface::new(&flat).unwrap_err(), SurfaceError::NoArea);
    let s = Surface::new(&grid(2)).unwrap();
    assert!(matches!(
        s.closest(Vec3::new(f32::NAN, 0.0, 0.0)),
        Err(SurfaceError::NonFiniteQuery(_))
    ));
    assert!(matches!(
        s.closest(Vec3::new(f32::INFINITY, 0.0, 0.0)),
        Err(SurfaceError::NonFiniteQuery(_))
    ));
    assert!(s.local_edge_length(4).is_err());
    // Finite but enormous queries answer (or fail) without panicking.
    for p in [
        Vec3::new(1e30, 0.0, 0.0),
        Vec3::splat(f32::MAX),
        Vec3::splat(-f32::MAX),
    ] {
        if let Ok(sp) = s.closest(p) {
            assert!(sp.position.is_finite());
        }
    }
}
