use super::*;
use curvenet_geom::PolyMesh;
use glam::{DVec3, Vec3};
use std::collections::HashSet;

/// Newell's normal of every face (not normalised).
fn normals(m: &PolyMesh) -> Vec<(Vec3, Vec3)> {
    m.faces()
        .map(|f| {
            let p = |k: usize| m.points[f[k % f.len()] as usize];
            let n = (0..f.len()).map(|k| p(k).cross(p(k + 1))).sum::<Vec3>();
            let c = (0..f.len()).map(p).sum::<Vec3>() / f.len() as f32;
            (n, c)
        })
        .collect()
}

/// Every directed edge has its reverse: closed and consistently wound.
fn is_closed(m: &PolyMesh) -> bool {
    let edges: HashSet<(u32, u32)> = m
        .faces()
        .flat_map(|f| (0..f.len()).map(move |k| (f[k], f[(k + 1) % f.len()])))
        .collect();
    edges.iter().all(|&(a, b)| edges.contains(&(b, a)))
}

/// Signed volume (positive for outward winding).
fn volume(m: &PolyMesh) -> f32 {
    m.faces()
        .map(|f| {
            let p = |k: usize| m.points[f[k] as usize];
            (1..f.len() - 1)
                .map(|k| p(0).dot(p(k).cross(p(k + 1))) / 6.0)
                .sum::<f32>()
        })
        .sum()
}

#[test]
fn grids_tile_the_square_counter_clockwise() {
    for (tess, faces, corners) in [
        (Tess::Quads, 64, 256),
        (Tess::Triangles, 128, 384),
        // Rows 0, 3, 6 quads; 1, 4, 7 triangles; 2, 5 four hexagons each.
        (
            Tess::Mixed,
            3 * 8 + 3 * 16 + 2 * 4,
            3 * 32 + 3 * 48 + 2 * 24,
        ),
    ] {
        let m = Grid::new(8).extent(-1.0, 1.0).tess(tess).mesh();
        assert_eq!(m.points.len(), 81);
        assert_eq!(
            (m.face_counts.len(), m.face_indices.len()),
            (faces, corners)
        );
        let area: f32 = normals(&m).iter().map(|(n, _)| n.z / 2.0).sum();
        assert!(normals(&m).iter().all(|(n, _)| n.z > 0.0), "{tess:?}");
        assert!((area - 4.0).abs() < 1e-5, "{tess:?}: {area}");
    }
    let m = Grid::new(10)
        .extent(-5.0, 5.0)
        .height(|x, y| x * x + y)
        .mesh();
    for j in 0..=10 {
        for i in 0..=10 {
            let (p, q) = (m.points[j * 11 + i], m.points[j * 11 + 10 - i]);
            assert_eq!((p.x, p.y, p.z), (-q.x, q.y, p.x * p.x + p.y));
        }
    }
    assert_eq!(Grid::new(3).mesh().points[15], Vec3::new(3.0, 3.0, 0.0));
}

#[test]
fn tubes_face_outwards_about_either_axis() {
    for axis in [Axis::Y, Axis::Z] {
        let t = Tube::new(12, 4).axis(axis).span(-1.0, 1.0).radius(2.0);
        let m = t.mesh();
        assert_eq!((m.points.len(), m.face_counts.len()), (60, 48));
        for (n, c) in normals(&m) {
            let radial = match axis {
                Axis::Y => Vec3::new(c.x, 0.0, c.z),
                Axis::Z => Vec3::new(c.x, c.y, 0.0),
            };
            assert!(n.dot(radial) > 0.0, "{axis:?}");
        }
        let closed = t.capped();
        assert!(is_closed(&closed) && !is_closed(&m), "{axis:?}");
        // A 12-gon prism of circumradius 2 and height 2.
        let want = 0.5 * 12.0 * 4.0 * (std::f32::consts::TAU / 12.0).sin() * 2.0;
        assert!((volume(&closed) - want).abs() < 1e-4, "{axis:?}");
    }
}

#[test]
fn mirrored_tubes_are_exactly_symmetric() {
    for staggered in [false, true] {
        let t = Tube::new(10, 3).axis(Axis::Y).span(-1.0, 1.0).mirror_x();
        let t = if staggered { t.staggered() } else { t };
        let p = t.points();
        let set: HashSet<[u32; 3]> = p.iter().map(|p| p.to_array().map(f32::to_bits)).collect();
        for q in &p {
            let m = Vec3::new(-q.x, q.y, q.z);
            // −0.0 and 0.0 differ in bits but are the same point.
            assert!(
                q.x == 0.0 || set.contains(&m.to_array().map(f32::to_bits)),
                "{q}"
            );
        }
    }
    // Odd rings turned by half a quad.
    let p = Tube::new(4, 1).staggered().points();
    assert!(p[4].abs_diff_eq(Vec3::new(0.5f32.sqrt(), 0.5f32.sqrt(), 1.0), 1e-6));
}

#[test]
fn double_precision_tubes_round_last() {
    let t = Tube::new_f64(7, 3)
        .span(0.0, 3.0)
        .profile(|z| 1.0 + 0.1 * z);
    let p: Vec<DVec3> = t.points();
    assert_eq!(p[7 * 3], DVec3::new(1.3, 0.0, 3.0));
    assert_eq!(
        t.mesh().points,
        p.iter().map(|p| p.as_vec3()).collect::<Vec<_>>()
    );
    let explicit = Tube::new_f64(7, 0).heights([0.0, 0.5, 3.0]).points();
    assert_eq!(explicit[7].z, 0.5);
    assert_eq!(t.quads()[7], [7, 8, 15, 14]);
}

#[test]
fn cages_are_closed_and_outward() {
    for (m, points, faces, vol) in [
        (cube(1), 8, 6, 8.0),
        (cube(3), 56, 54, 8.0),
        (octahedron(2.0), 6, 8, 4.0 / 3.0 * 8.0),
    ] {
        assert!(is_closed(&m));
        assert_eq!((m.points.len(), m.face_counts.len()), (points, faces));
        assert!((volume(&m) - vol).abs() < 1e-4, "{}", volume(&m));
    }
}

#[test]
fn rng_is_deterministic_and_in_range() {
    let draw = |mut r: Rng| (0..1000).map(|_| r.next_u64()).collect::<Vec<_>>();
    assert_eq!(draw(Rng::new(7)), draw(Rng::new(7)));
    assert_ne!(draw(Rng::new(7)), draw(Rng::new(8)));
    assert_ne!(draw(Rng::new(7)), draw(Rng::lcg(7)));
    // Zero is xorshift's fixed point: it must not give a constant stream.
    assert!(draw(Rng::new(0)).windows(2).all(|w| w[0] != w[1]));
    for mut r in [Rng::new(3), Rng::lcg(3)] {
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for _ in 0..10_000 {
            let (a, b) = (r.range_f32(-2.0, 3.0), r.range_f64(-2.0, 3.0));
            assert!((-2.0..3.0).contains(&a) && (-2.0..3.0).contains(&b));
            assert!((0.0..1.0).contains(&r.next_f32()) && (0.0..1.0).contains(&r.next_f64()));
            let v = r.dvec3(-1.0, 1.0);
            assert!(v.abs().max_element() <= 1.0);
            (lo, hi) = (lo.min(b), hi.max(b));
        }
        // Uniform enough to cover the range.
        assert!(lo < -1.99 && hi > 2.99, "{lo} {hi}");
    }
}
