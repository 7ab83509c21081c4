//! Curves that meet the mesh's own elements: along edges, through vertices, with samples and
//! knots on them, on the boundary.

use super::*;

/// Cases on the 8 × 8 grids (grid lines at multiples of 1/8): `(name, curves)`.
fn aligned_cases() -> Vec<Case> {
    let c = p(0.5, 0.5);
    // A square along grid lines; its left side x = 3/8 runs through the hexagon row's flat
    // corners on the mixed mesh, where there is no edge.
    let corners = [
        p(0.375, 0.25),
        p(0.75, 0.25),
        p(0.75, 0.625),
        p(0.375, 0.625),
    ];
    let square: Vec<DVec3> = (0..4)
        .flat_map(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            (0..6).map(move |j| a.lerp(b, j as f64 / 6.0))
        })
        .collect();
    vec![
        (
            "along a grid line, ending inside edges",
            vec![(line(p(0.1, 0.5), p(0.9, 0.5), 17), false, None, None)],
        ),
        (
            "along a grid line, boundary to boundary",
            vec![(line(p(0.0, 0.375), p(1.0, 0.375), 17), false, None, None)],
        ),
        (
            "diagonal through grid vertices",
            vec![(line(p(0.03, 0.03), p(0.97, 0.97), 21), false, None, None)],
        ),
        (
            "samples on edge interiors",
            vec![(line(p(0.31, 0.125), p(0.47, 0.875), 7), false, None, None)],
        ),
        (
            "closed loop along an edge loop",
            vec![(square, true, Some(0), Some(0))],
        ),
        (
            "3-valent knot on a vertex, generic arms",
            vec![
                (line(c, p(0.093, 0.451), 15), false, Some(100), Some(101)),
                (line(c, p(0.953, 0.439), 15), false, Some(100), Some(102)),
                (line(c, p(0.517, 0.933), 15), false, Some(100), Some(103)),
            ],
        ),
        (
            "3-valent knot on a vertex, arms along grid lines",
            vec![
                (line(c, p(0.85, 0.5), 8), false, Some(100), Some(101)),
                (line(c, p(0.15, 0.5), 8), false, Some(100), Some(102)),
                (line(c, p(0.5, 0.85), 8), false, Some(100), Some(103)),
            ],
        ),
        (
            "4-valent knot on a vertex, arms along grid lines",
            vec![
                (line(c, p(0.85, 0.5), 8), false, Some(100), Some(101)),
                (line(c, p(0.5, 0.85), 8), false, Some(100), Some(102)),
                (line(c, p(0.15, 0.5), 8), false, Some(100), Some(103)),
                (line(c, p(0.5, 0.15), 8), false, Some(100), Some(104)),
            ],
        ),
        (
            "curve entering through a vertex, leaving through edges",
            vec![(
                vec![p(0.25, 0.25), p(0.3431, 0.3017), p(0.4413, 0.3529)],
                false,
                None,
                None,
            )],
        ),
    ]
}

/// The vertices (by index) a binding puts on the curvenet.
fn curve_vertices(b: &Cut) -> Vec<u32> {
    let mut out: Vec<u32> = b.mesh.corners.iter().filter_map(|c| c.on_vertex).collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[test]
fn aligned_cases_bind_tile_and_solve_on_every_mesh() {
    for kind in [Tess::Quads, Tess::Triangles, Tess::Mixed] {
        let mesh = grid(N, kind);
        for (name, curves) in aligned_cases() {
            let what = format!("{kind:?}, {name}");
            let (s, pos) = sampling(&curves);
            let b = bind(&mesh, &s, &pos, &BindOptions::default())
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(b.samples.iter().all(|s| !s.island), "{what}");
            assert!(
                b.mesh
                    .corners
                    .iter()
                    .any(|c| matches!(c.source, CornerSource::Constraint { .. })),
                "{what}: nothing was cut"
            );
            check_binding(&what, &mesh, &s, &b);
            check_solver(&what, &mesh, &b);
            let count = |f: &dyn Fn(&SurfaceLocation) -> bool| {
                b.samples.iter().filter(|x| f(&x.location)).count()
            };
            let vertex = |l: &SurfaceLocation| matches!(l, SurfaceLocation::Vertex(_));
            let edge = |l: &SurfaceLocation| matches!(l, SurfaceLocation::Edge { .. });
            let through = b.crossings.iter().filter(|x| vertex(&x.location)).count();
            eprintln!(
                "{what}: samples on vertices {}, on edges {}; crossings {} ({through} at vertices); \
                 curve vertices {}; faces {} -> {}",
                count(&vertex),
                count(&edge),
                b.crossings.len(),
                curve_vertices(&b).len(),
                mesh.num_faces(),
                b.mesh.num_faces()
            );
        }
    }
}

#[test]
fn a_curve_along_edges_cuts_along_them_and_owns_their_vertices() {
    let mesh = grid(N, Tess::Quads);
    let (s, pos) = sampling(&[(line(p(0.1, 0.5), p(0.9, 0.5), 17), false, None, None)]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    // Nothing new inside faces: the faces are the input's, their corners re-sourced.
    assert_eq!(b.mesh.num_faces(), mesh.num_faces());
    // Samples on vertices and on edge interiors, crossings at the vertices between samples.
    let on_vertex = b
        .samples
        .iter()
        .filter(|x| matches!(x.location, SurfaceLocation::Vertex(_)))
        .count();
    let on_edge = b
        .samples
        .iter()
        .filter(|x| matches!(x.location, SurfaceLocation::Edge { .. }))
        .count();
    assert!(on_vertex >= 3 && on_edge >= 10, "{on_vertex} {on_edge}");
    assert!(b
        .crossings
        .iter()
        .all(|x| matches!(x.location, SurfaceLocation::Vertex(_))));
    assert!(!b.crossings.is_empty());
    // The grid vertices strictly inside x ∈ (0.1, 0.9) on y = 0.5 are the curve's.
    let row = 4 * (N + 1);
    let expected: Vec<u32> = (1..N).map(|i| (row + i) as u32).collect();
    assert_eq!(curve_vertices(&b), expected);
    let solver = ProfileSolver::new(&b.mesh, &SolveOptions::default()).unwrap();
    for &v in &expected {
        assert_eq!(
            solver.vertex_role(v as usize),
            Some(crate::solve::VertexRole::Curve)
        );
    }
    // Faces above the line read the left side (N × t = +y for a curve walking +x), below the right.
    for f in 0..b.mesh.num_faces() {
        let corners = b.mesh.face(f).unwrap();
        let centre: DVec3 = corners.iter().map(|c| c.rest).sum::<DVec3>() / corners.len() as f64;
        for c in corners {
            if let CornerSource::Constraint { a, .. } = c.source {
                let tip = a / 2 == 0 || a / 2 == 16;
                if !tip {
                    assert_eq!(a % 2 == 0, centre.y > 0.5, "face {f}: {c:?}");
                }
            }
        }
    }
}

#[test]
fn a_curve_through_a_hexagon_flat_corner_splits_it() {
    // On the mixed mesh's hexagon row (y ∈ [2/8, 3/8]) the line x = 3/8 has no edge: the curve
    // enters the hexagon at one flat corner (a vertex) and leaves at the other.
    let mesh = grid(N, Tess::Mixed);
    let (s, pos) = sampling(&[(line(p(0.375, 0.05), p(0.375, 0.95), 19), false, None, None)]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    check_binding("hexagon", &mesh, &s, &b);
    let hexagons: Vec<usize> = mesh
        .faces()
        .enumerate()
        .filter(|(_, f)| f.len() == 6)
        .map(|(i, _)| i)
        .collect();
    let split: Vec<usize> = hexagons
        .iter()
        .copied()
        .filter(|&h| b.face_origin.iter().filter(|&&o| o == h).count() == 2)
        .collect();
    assert_eq!(split.len(), 2, "hexagons split: {split:?}");
}

#[test]
fn a_curve_along_the_boundary_binds_one_sided() {
    for kind in [Tess::Quads, Tess::Triangles, Tess::Mixed] {
        let mesh = grid(N, kind);
        let what = format!("{kind:?}, boundary");
        let (s, pos) = sampling(&[(line(p(0.1, 0.0), p(0.9, 0.0), 17), false, None, None)]);
        let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        check_cut(&what, &mesh, &s, &b);
        check_solver(&what, &mesh, &b);
        // Only the left side (inside the mesh, +y) is read, except at the tips on the edge.
        for c in &b.mesh.corners {
            if let CornerSource::Constraint { a, .. } = c.source {
                if a / 2 != 0 && a / 2 != 16 {
                    assert_eq!(a % 2, 0, "{what}: {c:?}");
                }
            }
        }
    }
}

#[test]
fn a_crack_ending_on_an_edge_reads_one_side_beyond_its_tip() {
    // The tip (0.5, 0.3) lies on the vertical edge x = 4/8; the curve comes from the left.
    let mesh = grid(N, Tess::Quads);
    let (s, pos) = sampling(&[(line(p(0.2031, 0.2717), p(0.5, 0.3), 9), false, None, None)]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    assert!(matches!(
        b.samples[8].location,
        SurfaceLocation::Edge { .. }
    ));
    check_binding("crack on an edge", &mesh, &s, &b);
    check_solver("crack on an edge", &mesh, &b);
}

/// Distance between segments ab and cd in the plane z = 0 (zero where they cross).
fn leg_distance(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let orient = |p: DVec3, q: DVec3, r: DVec3| (q - p).truncate().perp_dot((r - p).truncate());
    if orient(a, b, c) * orient(a, b, d) < 0.0 && orient(c, d, a) * orient(c, d, b) < 0.0 {
        return 0.0;
    }
    let point = |q: DVec3, s: DVec3, e: DVec3| {
        let v = e - s;
        let t = ((q - s).dot(v) / v.length_squared()).clamp(0.0, 1.0);
        q.distance(s + v * t)
    };
    point(a, c, d)
        .min(point(b, c, d))
        .min(point(c, a, b))
        .min(point(d, a, b))
}

/// How close a polyline comes to itself: the least distance between two legs that are not
/// neighbours, and zero where a leg turns straight back onto the previous one.
fn self_distance(corners: &[DVec3]) -> f64 {
    let mut least = f64::INFINITY;
    let legs = corners.len() - 1;
    for i in 0..legs {
        for j in i + 2..legs {
            let d = leg_distance(corners[i], corners[i + 1], corners[j], corners[j + 1]);
            least = least.min(d);
        }
        if i + 2 <= legs {
            let (u, v) = (corners[i] - corners[i + 1], corners[i + 2] - corners[i + 1]);
            if u.normalize().dot(v.normalize()) > 1.0 - 1e-12 {
                least = 0.0;
            }
        }
    }
    least
}

/// Random polylines with their corners snapped to grid vertices or grid lines as often as not:
/// every one that keeps clear of itself binds — tiling, with valid sources and an exact
/// identity — and every one that crosses or retraces itself is refused as unsupported; there
/// is no internal failure.
#[test]
fn random_snapped_polylines_bind_unless_they_cross_themselves() {
    let mut rng = curvenet_testkit::Rng::lcg(0x5eed_cafe);
    let (mut bound, mut refused) = (0, 0);
    for kind in [Tess::Quads, Tess::Triangles, Tess::Mixed] {
        let mesh = grid(N, kind);
        for trial in 0..150 {
            let snap = |x: f64| (x * N as f64).round() / N as f64;
            let mut corners: Vec<DVec3> = Vec::new();
            let count = 2 + (rng.next_f64() * 3.0) as usize;
            for _ in 0..count {
                let (x, y) = (0.05 + 0.9 * rng.next_f64(), 0.05 + 0.9 * rng.next_f64());
                let r = rng.next_f64();
                let q = if r < 0.4 {
                    p(snap(x), snap(y))
                } else if r < 0.6 {
                    p(snap(x), y)
                } else if r < 0.8 {
                    p(x, snap(y))
                } else {
                    p(x, y)
                };
                if corners.last().is_none_or(|l| l.distance(q) > 0.05) {
                    corners.push(q);
                }
            }
            if corners.len() < 2 {
                continue;
            }
            let clearance = self_distance(&corners);
            if clearance > 1e-6 && clearance < 1e-3 {
                continue; // a near miss: either answer is defensible
            }
            let mut pts = Vec::new();
            for w in corners.windows(2) {
                let n = 2 + (w[0].distance(w[1]) / 0.04) as usize;
                let seg = line(w[0], w[1], n);
                pts.extend_from_slice(&seg[..n - 1]);
            }
            pts.extend(corners.last().copied());
            let what = format!("{kind:?}, trial {trial}: {corners:?}");
            let (s, pos) = sampling(&[(pts, false, None, None)]);
            match bind(&mesh, &s, &pos, &BindOptions::default()) {
                Ok(b) => {
                    assert!(clearance >= 1e-3, "{what}: crosses itself yet binds");
                    check_binding(&what, &mesh, &s, &b);
                    check_solver(&what, &mesh, &b);
                    bound += 1;
                }
                Err(CutError::Unsupported { what: why, .. }) => {
                    assert!(clearance <= 1e-6, "{what}: refused: {why}");
                    refused += 1;
                }
                Err(e) => panic!("{what}: {e}"),
            }
        }
    }
    eprintln!("random snapped polylines: {bound} bound, {refused} refused (crossing themselves)");
    assert!(
        bound > 300 && refused > 10,
        "{bound} bound, {refused} refused"
    );
}

/// A surface of revolution about z, `around` × `rings` planar trapezoids, radius
/// 1 + 0.4 sin(1.5 z) for z ∈ [0, 2]: every face tilted differently.
fn lathe(around: usize, rings: usize) -> PolyMesh {
    curvenet_testkit::Tube::new_f64(around as u32, rings as u32)
        .span(0.0, 2.0)
        .profile(|z| 1.0 + 0.4 * (1.5 * z).sin())
        .mesh()
}

/// On the lathe: rings drawn through an edge loop's vertices (bulging off its edges between
/// them) and slanted arcs in generic positions all bind — tiling, valid, identity exact on the
/// curved surface — with no internal failure.
#[test]
fn curves_on_a_curved_surface_of_revolution_bind_and_keep_identity() {
    let (around, rings) = (16, 10);
    let mesh = lathe(around, rings);
    let radius = |z: f64| 1.0 + 0.4 * (1.5 * z).sin();
    let mut rng = curvenet_testkit::Rng::lcg(0xabcd_ef01);
    for trial in 0..16 {
        let ring = 2 + (rng.next_f64() * 6.0) as usize;
        let z0 = 2.0 * ring as f64 / rings as f64;
        let start = rng.next_f64() * std::f64::consts::TAU;
        let (pts, closed, what) = if trial % 2 == 0 {
            // A full ring on edge loop `ring`, 64 samples.
            let pts: Vec<DVec3> = (0..64)
                .map(|k| {
                    let a = start + std::f64::consts::TAU * k as f64 / 64.0;
                    DVec3::new(radius(z0) * a.cos(), radius(z0) * a.sin(), z0)
                })
                .collect();
            (pts, true, format!("trial {trial}: ring on loop {ring}"))
        } else {
            // A slanted arc, off every loop, a third of the way round.
            let rise = 0.2 + 0.5 * rng.next_f64();
            let pts: Vec<DVec3> = (0..40)
                .map(|k| {
                    let u = k as f64 / 39.0;
                    let a = start + std::f64::consts::TAU / 3.0 * u;
                    let z = z0 - 0.1 + rise * u + 0.0123;
                    DVec3::new(radius(z) * a.cos(), radius(z) * a.sin(), z)
                })
                .collect();
            (
                pts,
                false,
                format!("trial {trial}: slanted arc from loop {ring}"),
            )
        };
        let (s, pos) = sampling(&[(pts, closed, Some(0), if closed { Some(0) } else { Some(1) })]);
        let b = bind(&mesh, &s, &pos, &BindOptions::default())
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        check_cut(&what, &mesh, &s, &b);
        check_sides(&what, &s, &b);
        check_solver(&what, &mesh, &b);
        let through = b
            .crossings
            .iter()
            .filter(|x| matches!(x.location, SurfaceLocation::Vertex(_)))
            .count();
        eprintln!(
            "lathe, {what}: {} crossings ({through} at vertices), {} curve vertices",
            b.crossings.len(),
            curve_vertices(&b).len()
        );
    }
}
