//! Limit surface and refinement against independent answers: a level-6 refinement, the
//! closed-form bicubic B-spline patch, and the shapes sharp creases and boundary rules must give.

use super::*;
use curvenet_geom::glam::DVec3;
use curvenet_testkit as testkit;

fn cc(mesh: PolyMesh) -> SubdivMesh {
    SubdivMesh {
        mesh,
        ..SubdivMesh::default()
    }
}

fn limit(m: &SubdivMesh) -> LimitSurface {
    LimitSurface::new(m, &LimitOptions::default()).unwrap()
}

/// Query points around a mesh: a lattice over its box, pushed out by `margin`.
fn queries(m: &PolyMesh, margin: f32) -> Vec<Vec3> {
    let b = m.bounds();
    let (lo, hi) = (b.min - Vec3::splat(margin), b.max + Vec3::splat(margin));
    let mut q = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                let t = Vec3::new(i as f32, j as f32, k as f32) / 4.0 + Vec3::splat(0.013);
                q.push(lo + (hi - lo) * t);
            }
        }
    }
    q
}

/// The limit surface against a level-6 refinement: every refined vertex lies within `tol` of the
/// limit surface, and from any query point the limit surface is as near as the refined mesh
/// (within `tol`), with the limit normal agreeing with the refined mesh's.
fn matches_level6(m: &SubdivMesh, tol: f32) {
    let ls = limit(m);
    let (fine, _) = refine_uniform(m, 6).unwrap();
    let fine_surface = Surface::new(&fine.mesh).unwrap();
    for p in fine.mesh.points.iter().step_by(97) {
        let at = ls.closest(*p).unwrap();
        assert!(
            at.distance < tol,
            "refined vertex {p} is {} off",
            at.distance
        );
    }
    let b = m.mesh.bounds();
    // Outside the cage's box the nearest point is unique; inside, a point on a symmetry plane
    // has several, and only the distance is well defined.
    for q in queries(&m.mesh, 0.5) {
        let at = ls.closest(q).unwrap();
        let f = fine_surface.closest(q).unwrap();
        if q.cmpge(b.min).all() && q.cmple(b.max).all() {
            assert!(
                (at.distance - f.distance).abs() < tol,
                "{q}: {at:?} vs {f:?}"
            );
            continue;
        }
        assert!(
            (at.distance - f.distance).abs() < tol,
            "{q}: {at:?} vs {f:?}"
        );
        assert!(
            at.position.distance(f.position) < 20.0 * tol.sqrt(),
            "{q}: {at:?} vs {f:?}"
        );
        assert!(at.normal.dot(f.normal) > 0.99, "{q}: {at:?} vs {f:?}");
        assert!((at.normal.length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn cube_limit_matches_a_level_6_refinement() {
    let m = cc(testkit::cube(1));
    matches_level6(&m, 2e-3);
    // The cage is nowhere near: its corners are 0.4 off the limit surface.
    let ls = limit(&m);
    assert!(ls.closest(Vec3::ONE).unwrap().distance > 0.3);
}

#[test]
fn mixed_polygons_and_loop_match_level_6() {
    // A pentagon-and-triangle-capped prism: non-quads go through the level-1 patch mesh.
    let mut points = Vec::new();
    for z in [0.0f32, 1.0] {
        for k in 0..5 {
            let a = k as f32 * std::f32::consts::TAU / 5.0;
            points.push(Vec3::new(a.cos(), a.sin(), z));
        }
    }
    let mut counts: Vec<u32> = vec![5, 5];
    let mut idx: Vec<u32> = vec![4, 3, 2, 1, 0, 5, 6, 7, 8, 9];
    for k in 0..5u32 {
        let n = (k + 1) % 5;
        counts.push(4);
        idx.extend([k, n, n + 5, k + 5]);
    }
    let prism = cc(PolyMesh {
        points,
        face_counts: counts,
        face_indices: idx,
    });
    assert!(limit(&prism).num_patches() == 30);
    matches_level6(&prism, 2e-3);
    let loop_mesh = SubdivMesh {
        mesh: testkit::octahedron(1.0),
        scheme: Scheme::Loop,
        ..SubdivMesh::default()
    };
    matches_level6(&loop_mesh, 2e-3);
}

/// Uniform cubic B-spline basis and its derivative.
fn bspline(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    (
        [
            s * s * s / 6.0,
            (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
            (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
            t * t * t / 6.0,
        ],
        [
            -s * s / 2.0,
            (3.0 * t * t - 4.0 * t) / 2.0,
            (-3.0 * t * t + 2.0 * t + 1.0) / 2.0,
            t * t / 2.0,
        ],
    )
}

#[test]
fn regular_patch_is_the_closed_form_bicubic_b_spline() {
    let height = |i: u32, j: u32| ((i * 7 + j * 3) % 5) as f32 * 0.3 - 0.4;
    let n = 6;
    let m = cc(testkit::Grid::new(n)
        .height(move |x, y| height(x as u32, y as u32))
        .mesh());
    let ls = limit(&m);
    let pt = |i: u32, j: u32| m.mesh.points[(j * (n + 1) + i) as usize].as_dvec3();
    // Face (2, 2): its 4 × 4 neighbourhood of points is interior, so its patch is regular.
    let (fi, fj) = (2u32, 2u32);
    let face = (fj * n + fi) as usize;
    let closed = |u: f64, v: f64| {
        let ((bu, du), (bv, dv)) = (bspline(u), bspline(v));
        let (mut s, mut su, mut sv) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
        for l in 0..4 {
            for k in 0..4 {
                let p = pt(fi + k as u32 - 1, fj + l as u32 - 1);
                s += p * bu[k] * bv[l];
                su += p * du[k] * bv[l];
                sv += p * bu[k] * dv[l];
            }
        }
        (s, su.cross(sv).normalize())
    };
    for (u, v) in [(0.0, 0.0), (0.5, 0.5), (0.1, 0.9), (1.0, 0.3), (0.77, 0.21)] {
        let (s, nrm) = closed(u, v);
        let (p, n) = ls.evaluate(face, u as f32, v as f32).unwrap();
        assert!(p.as_dvec3().distance(s) < 1e-5, "({u}, {v}): {p} vs {s}");
        assert!(
            n.as_dvec3().dot(nrm) > 1.0 - 1e-6,
            "({u}, {v}): {n} vs {nrm}"
        );
        // From off the surface along the normal, the closest point is that point again.
        if (0.05..0.95).contains(&u) && (0.05..0.95).contains(&v) {
            let q = (s + nrm * 0.2).as_vec3();
            let at = ls.closest(q).unwrap();
            assert_eq!(at.cage_face, face);
            assert_eq!(at.patch_face, face);
            assert!(at.position.as_dvec3().distance(s) < 1e-5, "{at:?} vs {s}");
            assert!(
                (f64::from(at.uv[0]) - u).abs() < 1e-4 && (f64::from(at.uv[1]) - v).abs() < 1e-4
            );
            assert!((at.distance - 0.2).abs() < 1e-5);
        }
    }
}

#[test]
fn infinitely_sharp_edges_keep_the_cube() {
    // Every edge of the cube infinitely sharp: each vertex has three sharp edges and becomes a
    // corner, so the limit surface is the cage itself.
    let mut m = cc(testkit::cube(1));
    let mut edges: Vec<[u32; 2]> = m
        .mesh
        .faces()
        .flat_map(|f| (0..4).map(move |k| [f[k].min(f[(k + 1) % 4]), f[k].max(f[(k + 1) % 4])]))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    m.tags.creases = edges
        .iter()
        .map(|&vertices| CreaseEdge {
            vertices,
            sharpness: INFINITELY_SHARP,
        })
        .collect();
    let ls = limit(&m);
    for q in queries(&m.mesh, 0.5) {
        let at = ls.closest(q).unwrap();
        assert!(
            (at.position.abs().max_element() - 1.0).abs() < 1e-4,
            "{q}: {at:?}"
        );
    }
    // Semi-sharp creases sit between the smooth limit and the cage, monotonically.
    let corner_gap = |s: f32| {
        let mut m = m.clone();
        m.tags.creases.iter_mut().for_each(|c| c.sharpness = s);
        limit(&m)
            .closest(Vec3::ONE * 2.0)
            .unwrap()
            .position
            .distance(Vec3::ONE)
    };
    let gaps: Vec<f32> = [0.0, 1.0, 2.0, 10.0]
        .iter()
        .map(|&s| corner_gap(s))
        .collect();
    assert!(gaps.windows(2).all(|w| w[1] < w[0]), "{gaps:?}");
    assert!(gaps[3] < 1e-4, "{gaps:?}");
}

#[test]
fn boundary_interpolation_decides_corners() {
    let grid = || cc(testkit::Grid::new(3).mesh());
    let corner = Vec3::new(-0.5, -0.5, 0.0);
    // edgeAndCorner interpolates the corner vertex; edgeOnly rounds it off; none leaves only the
    // interior face with a limit surface.
    let mut m = grid();
    m.tags.boundary = Boundary::EdgeAndCorner;
    assert!(limit(&m).closest(corner).unwrap().position.length() < 1e-5);
    m.tags.boundary = Boundary::EdgeOnly;
    assert!(limit(&m).closest(corner).unwrap().position.length() > 0.05);
    m.tags.boundary = Boundary::None;
    let ls = limit(&m);
    assert_eq!(ls.closest(corner).unwrap().cage_face, 4);
    // A corner tag sharpens a vertex under edgeOnly too.
    let mut m = grid();
    m.tags.boundary = Boundary::EdgeOnly;
    m.tags.corners = vec![Corner {
        vertex: 0,
        sharpness: INFINITELY_SHARP,
    }];
    assert!(limit(&m).closest(corner).unwrap().position.length() < 1e-5);
}

#[test]
fn refined_mesh_keeps_the_limit_surface() {
    let mut m = cc(testkit::cube(1));
    m.tags.creases = vec![CreaseEdge {
        vertices: [m.mesh.face_indices[0], m.mesh.face_indices[1]],
        sharpness: 2.5,
    }];
    m.tags.corners = vec![Corner {
        vertex: m.mesh.face_indices[2],
        sharpness: 1.5,
    }];
    for level in 0..=3 {
        let (r, cage_faces) = refine_uniform(&m, level).unwrap();
        assert_eq!(
            r.mesh.num_faces(),
            refined_face_count(&m.mesh, m.scheme, level)
        );
        assert_eq!(cage_faces.len(), r.mesh.num_faces());
        assert!(r.mesh.face_counts.iter().all(|&c| c == 4));
    }
    // Level 1 refined twice more is level 3: the carried sharpness is OpenSubdiv's own.
    let (one, _) = refine_uniform(&m, 1).unwrap();
    assert!(one
        .tags
        .creases
        .iter()
        .all(|c| (c.sharpness - 1.5).abs() < 1e-6));
    assert_eq!(one.tags.creases.len(), 2);
    assert_eq!(one.tags.corners.len(), 1);
    let (three, faces3) = refine_uniform(&m, 3).unwrap();
    let (again, _) = refine_uniform(&one, 2).unwrap();
    assert_eq!(three.mesh.face_counts, again.mesh.face_counts);
    // The two refiners number edges, and so refined vertices, differently: compare as sets.
    let worst = three
        .mesh
        .points
        .iter()
        .map(|a| {
            again
                .mesh
                .points
                .iter()
                .map(|b| a.distance(*b))
                .fold(f32::MAX, f32::min)
        })
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "{worst}");
    // And the limit of the refined mesh is the cage's.
    let (a, b) = (limit(&m), limit(&one));
    for q in queries(&m.mesh, 0.3) {
        let (pa, pb) = (a.closest(q).unwrap(), b.closest(q).unwrap());
        // Only the distance: near the cube's symmetry axes it is flat along the surface, so
        // the nearest position is ill-conditioned there. Bfr's approximation of irregular
        // patches differs between the two cages by up to 1.5e-4 next to extraordinary vertices.
        assert!(
            (pa.distance - pb.distance).abs() < 5e-4,
            "{q}: {pa:?} {pb:?}"
        );
    }
    // Each refined face lies inside the cage face it names.
    let cage = Surface::new(&m.mesh).unwrap();
    for (f, verts) in three.mesh.faces().enumerate().step_by(13) {
        let c: Vec3 = verts
            .iter()
            .map(|&v| three.mesh.points[v as usize])
            .sum::<Vec3>()
            / 4.0;
        assert_eq!(cage.closest(c).unwrap().face, faces3[f] as usize);
    }
}

#[test]
fn bad_input_is_an_error() {
    let mut m = cc(testkit::cube(1));
    m.tags.corners = vec![Corner {
        vertex: 99,
        sharpness: 1.0,
    }];
    assert_eq!(
        refine_uniform(&m, 1).unwrap_err(),
        SubdivError::TagOutOfRange { points: 8 }
    );
    let quads = SubdivMesh {
        scheme: Scheme::Loop,
        ..cc(testkit::cube(1))
    };
    assert!(matches!(
        LimitSurface::new(&quads, &LimitOptions::default()),
        Err(SubdivError::LoopNeedsTriangles { face: 0, count: 4 })
    ));
    assert_eq!(
        refine_uniform(&cc(testkit::cube(1)), MAX_LEVEL + 1).unwrap_err(),
        SubdivError::LevelTooDeep(MAX_LEVEL + 1)
    );
    let none = SubdivMesh {
        scheme: Scheme::None,
        ..cc(testkit::cube(1))
    };
    assert_eq!(
        LimitSurface::new(&none, &LimitOptions::default()).unwrap_err(),
        SubdivError::NotSubdivided
    );
    let ls = limit(&cc(testkit::cube(1)));
    assert!(ls.closest(Vec3::NAN).is_err());
    assert!(ls.evaluate(99, 0.5, 0.5).is_err());
    assert!(ls.evaluate(0, 1.5, 0.5).is_err());
}

#[test]
fn authoring_surface_is_the_limit_with_cage_length_scales() {
    let m = cc(testkit::cube(1));
    let (s, warning) = authoring_surface(&m).unwrap();
    assert!(warning.is_none());
    let at = s.closest(Vec3::splat(2.0)).unwrap();
    let exact = limit(&m).closest(Vec3::splat(2.0)).unwrap();
    assert!(at.position.distance(exact.position) < 1e-6);
    // At the cube's corner (an extraordinary vertex, a patch corner) finite differences are
    // one-sided across a singular parameterisation: the normal is good to about 1°.
    let angle = at.smooth_normal.angle_between(Vec3::ONE.normalize());
    assert!(angle < 0.02, "{angle}");
    let off_corner = s.closest(Vec3::new(2.0, 1.0, 0.5)).unwrap();
    let exact = limit(&m).closest(Vec3::new(2.0, 1.0, 0.5)).unwrap();
    assert!(off_corner.smooth_normal.abs_diff_eq(exact.normal, 1e-6));
    // Handles scale with the cage's edges (2), not the tessellation's.
    assert!((s.local_edge_length_at(&at) - 2.0).abs() < 1e-5);
    assert!((s.mean_edge_length() - 2.0).abs() < 1e-5);
}
