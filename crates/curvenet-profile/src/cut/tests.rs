use super::*;
use crate::deformer::fixtures::{grid, Tess};
use crate::sampling::{CurveSamples, Sample, Sampling};
use crate::solve::{Corner, CornerSource, ProfileSolver, SolveOptions};
use glam::{DMat3, DVec2, DVec3, Vec3};
use std::collections::HashSet;

mod aligned;

const N: usize = 8;

/// A polyline curve: `(points, closed, start knot, end knot)`.
type Poly = (Vec<DVec3>, bool, Option<u32>, Option<u32>);

fn p(x: f64, y: f64) -> DVec3 {
    DVec3::new(x, y, 0.0)
}

/// `count` samples evenly from `a` to `b`.
fn line(a: DVec3, b: DVec3, count: usize) -> Vec<DVec3> {
    (0..count)
        .map(|k| a.lerp(b, k as f64 / (count - 1) as f64))
        .collect()
}

/// A curvenet made of polylines: `(points, closed, start knot, end knot)`.
fn sampling(curves: &[Poly]) -> (Sampling, Vec<DVec3>) {
    let mut out = Vec::new();
    let mut positions = Vec::new();
    for (pts, closed, start, end) in curves {
        let n = pts.len();
        let samples = (0..n)
            .map(|k| Sample {
                spline: 0,
                t: k as f64 / (n - 1) as f64,
                knot: if k == 0 {
                    *start
                } else if k == n - 1 && !closed {
                    *end
                } else {
                    None
                },
            })
            .collect();
        out.push(CurveSamples {
            samples,
            closed: *closed,
            first: positions.len(),
        });
        positions.extend(pts.iter().copied());
    }
    (
        Sampling {
            segments_per_spline: vec![1],
            curves: out,
        },
        positions,
    )
}

type Case = (&'static str, Vec<Poly>);

fn cases() -> Vec<Case> {
    let circle: Vec<DVec3> = (0..48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0 + 0.1;
            p(0.487 + 0.31 * a.cos(), 0.513 + 0.31 * a.sin())
        })
        .collect();
    let c = p(0.521, 0.447);
    vec![
        (
            "straight, dense",
            vec![(
                line(p(0.031, 0.217), p(0.963, 0.741), 40),
                false,
                Some(0),
                Some(1),
            )],
        ),
        (
            "straight, sparse (segments across several faces)",
            vec![(
                line(p(0.031, 0.217), p(0.963, 0.741), 4),
                false,
                Some(0),
                Some(1),
            )],
        ),
        (
            "crack ending inside a face",
            vec![(
                line(p(0.113, 0.523), p(0.547, 0.461), 12),
                false,
                Some(0),
                Some(1),
            )],
        ),
        (
            "closed loop",
            vec![(circle.clone(), true, Some(0), Some(0))],
        ),
        (
            "sparse closed loop",
            vec![(
                circle.iter().step_by(8).copied().collect(),
                true,
                Some(0),
                Some(0),
            )],
        ),
        (
            "T-junction at a knot inside a face",
            vec![
                (line(c, p(0.093, 0.451), 15), false, Some(100), Some(101)),
                (line(c, p(0.953, 0.439), 15), false, Some(100), Some(102)),
                (line(c, p(0.517, 0.933), 15), false, Some(100), Some(103)),
            ],
        ),
        (
            "diagonal, generic positions",
            vec![(
                line(p(0.0713, 0.0291), p(0.9387, 0.9613), 33),
                false,
                Some(0),
                Some(1),
            )],
        ),
    ]
}

fn vector_area(xs: impl Iterator<Item = DVec3> + Clone) -> DVec3 {
    let v: Vec<DVec3> = xs.collect();
    (0..v.len())
        .map(|i| 0.5 * v[i].cross(v[(i + 1) % v.len()]))
        .sum()
}

fn diagonal(mesh: &PolyMesh) -> f64 {
    f64::from(mesh.bounds().diagonal())
}

/// Tiling, positivity, validity, corner locations, sources and offsets, and both sides of every
/// segment.
fn check_binding(what: &str, mesh: &PolyMesh, sampling: &Sampling, b: &Cut) {
    check_cut(what, mesh, sampling, b);
    check_sides(what, sampling, b);
}

/// All of [`check_binding`] but the two sides (a curve on the mesh boundary has one).
fn check_cut(what: &str, mesh: &PolyMesh, sampling: &Sampling, b: &Cut) {
    let cut = &b.mesh;
    cut.validate().unwrap();
    assert_eq!(cut.num_faces(), b.face_origin.len(), "{what}");
    assert_eq!(cut.num_constraints, 2 * sampling.len(), "{what}");
    let points: Vec<DVec3> = mesh.points.iter().map(|p| p.as_dvec3()).collect();
    let inputs: Vec<Vec<u32>> = mesh.faces().map(|f| f.to_vec()).collect();
    let mut per_face = vec![DVec3::ZERO; inputs.len()];
    for f in 0..cut.num_faces() {
        let corners = cut.face(f).unwrap();
        assert!(
            corners.len() >= 3,
            "{what}: cut face {f} has {} corners",
            corners.len()
        );
        let a = vector_area(corners.iter().map(|c| c.rest));
        let origin = b.face_origin[f];
        let input = vector_area(inputs[origin].iter().map(|&v| points[v as usize]));
        assert!(
            a.dot(input.normalize()) > 1e-12,
            "{what}: cut face {f} (of {origin}) has area {a:?} in its face's plane"
        );
        per_face[origin] += a;
    }
    let mut total = DVec3::ZERO;
    let mut input_total = DVec3::ZERO;
    for (f, face) in inputs.iter().enumerate() {
        let input = vector_area(face.iter().map(|&v| points[v as usize]));
        assert!(
            (per_face[f] - input).length() <= 1e-9 * input.length(),
            "{what}: input face {f}: cut area {:?} vs {input:?}",
            per_face[f]
        );
        total += per_face[f];
        input_total += input;
    }
    assert!(
        (total - input_total).length() <= 1e-9 * input_total.length(),
        "{what}"
    );

    // Every corner is where its location says, and carries its offset from its chord.
    let d = diagonal(mesh);
    assert_eq!(b.corner_locations.len(), cut.corners.len(), "{what}");
    let rest = b.rest_targets();
    let mut vertex_kinds: std::collections::HashMap<u32, (bool, bool)> = Default::default();
    for (c, loc) in cut.corners.iter().zip(&b.corner_locations) {
        let at = loc.position(&points).unwrap();
        assert!(
            (at - c.rest).length() <= 1e-9 * d,
            "{what}: corner {c:?} is not at its location {loc:?} ({at})"
        );
        match c.source {
            CornerSource::Vertex(v) => {
                assert_eq!(*loc, SurfaceLocation::Vertex(v), "{what}");
                vertex_kinds.entry(v).or_default().0 = true;
            }
            CornerSource::Constraint { a, b: bb, t } => {
                let chord = rest[a as usize].lerp(rest[bb as usize], t);
                assert!(
                    (c.rest - chord - c.offset).length() <= 1e-12 * d.max(1.0),
                    "{what}: corner {c:?}: offset does not reach its rest position"
                );
                if let SurfaceLocation::Vertex(v) = *loc {
                    assert_eq!(c.on_vertex, Some(v), "{what}: {c:?}");
                    vertex_kinds.entry(v).or_default().1 = true;
                } else {
                    assert_eq!(c.on_vertex, None, "{what}: {c:?}");
                }
            }
        }
    }
    // The curvenet wins at a vertex it passes: no vertex has corners of both kinds.
    for (v, (plain, on_curve)) in vertex_kinds {
        assert!(
            !(plain && on_curve),
            "{what}: vertex {v} has both kinds of corner"
        );
    }
    for s in &b.samples {
        // On the plane only snapping moves a sample, by at most ε.
        if mesh.points.iter().all(|p| p.z == 0.0) {
            assert!(s.offset.length() <= b.tolerance * (1.0 + 1e-9), "{what}");
        }
        let at = s.location.position(&points).unwrap();
        assert!((at - s.surface).length() <= 1e-9 * d, "{what}: {s:?}");
    }
}

/// Both sides of every segment, and of every crossing, are read by some corner.
fn check_sides(what: &str, sampling: &Sampling, b: &Cut) {
    let cut = &b.mesh;
    let mut pairs: HashSet<(u32, u32)> = HashSet::new();
    let mut crossing_sides: HashSet<(u32, u32, u64)> = HashSet::new();
    for c in &cut.corners {
        if let CornerSource::Constraint { a, b, t } = c.source {
            pairs.insert((a, b));
            crossing_sides.insert((a, b, t.to_bits()));
        }
    }
    let has = |k: usize| pairs.contains(&(k as u32, k as u32));
    for curve in &sampling.curves {
        let n = curve.samples.len();
        for j in 0..curve.segment_count() {
            let (a, bb) = (curve.first + j, curve.first + (j + 1) % n);
            if b.samples[a].island {
                continue;
            }
            for side in 0..2 {
                let (ca, cb) = (2 * a + side, 2 * bb + side);
                assert!(
                    has(ca) || has(cb) || pairs.contains(&(ca as u32, cb as u32)),
                    "{what}: segment {a}–{bb} has no corner on side {side}"
                );
            }
        }
    }
    for x in &b.crossings {
        for side in 0..2u32 {
            let key = (2 * x.a as u32 + side, 2 * x.b as u32 + side, x.t.to_bits());
            assert!(
                crossing_sides.contains(&key),
                "{what}: crossing {x:?} side {side}"
            );
        }
        assert!(x.t > 0.0 && x.t < 1.0);
    }
}

fn solve(b: &Cut, f: DMat3, x_c: &[DVec3]) -> Vec<DVec3> {
    let solver = ProfileSolver::new(&b.mesh, &SolveOptions::default()).unwrap();
    let mut ws = solver.workspace().unwrap();
    let f_c = vec![f; b.mesh.num_constraints];
    solver.deform(&f_c, x_c, None, &mut ws).unwrap();
    ws.positions().to_vec()
}

fn check_solver(what: &str, mesh: &PolyMesh, b: &Cut) {
    let d = diagonal(mesh);
    let rest = b.rest_targets();
    let got = solve(b, DMat3::IDENTITY, &rest);
    for (v, (x, r)) in got.iter().zip(&b.mesh.vertex_rest).enumerate() {
        assert!(
            (*x - *r).length() <= 1e-6 * d,
            "{what}: identity moved vertex {v}: {x} vs {r}"
        );
    }
    let rot = DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let t = DVec3::new(0.3, -0.2, 0.5);
    let x_c: Vec<DVec3> = rest.iter().map(|x| rot * *x + t).collect();
    let got = solve(b, rot, &x_c);
    for (v, (x, r)) in got.iter().zip(&b.mesh.vertex_rest).enumerate() {
        let want = rot * *r + t;
        assert!(
            (*x - want).length() <= 1e-4 * d,
            "{what}: rigid motion: vertex {v}: {x} vs {want}"
        );
    }
}

#[test]
fn every_case_binds_tiles_and_solves_on_every_mesh() {
    for kind in [Tess::Quads, Tess::Triangles, Tess::Mixed] {
        let mesh = grid(N, kind);
        for (name, curves) in cases() {
            let what = format!("{kind:?}, {name}");
            let (s, pos) = sampling(&curves);
            let b = bind(&mesh, &s, &pos, &BindOptions::default())
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(!b.crossings.is_empty(), "{what}: nothing was crossed");
            assert!(
                b.mesh.num_faces() > mesh.num_faces(),
                "{what}: nothing was cut"
            );
            assert!(b.samples.iter().all(|s| !s.island), "{what}");
            check_binding(&what, &mesh, &s, &b);
            check_solver(&what, &mesh, &b);
        }
    }
}

#[test]
fn a_crack_gives_duplicated_corners_with_both_sides() {
    let mesh = grid(N, Tess::Quads);
    // The tip at (0.547, 0.461) lies in cell (4, 3); one interior sample there too.
    let (s, pos) = sampling(&[(
        line(p(0.113, 0.523), p(0.547, 0.461), 12),
        false,
        None,
        None,
    )]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    let tip = 11usize;
    let tip_face = b.samples[tip].face;
    let cut_faces: Vec<usize> = (0..b.mesh.num_faces())
        .filter(|&f| b.face_origin[f] == tip_face)
        .collect();
    // A crack does not split its face: one cut face, walking down one side and back up the other.
    assert_eq!(cut_faces.len(), 1);
    let corners = b.mesh.face(cut_faces[0]).unwrap();
    let constraints: Vec<u32> = corners
        .iter()
        .filter_map(|c| match c.source {
            CornerSource::Constraint { a, .. } => Some(a),
            CornerSource::Vertex(_) => None,
        })
        .collect();
    assert!(constraints.iter().any(|a| a % 2 == 0) && constraints.iter().any(|a| a % 2 == 1));
    // The sample before the tip appears twice, once per side, at the same position.
    let before: Vec<&Corner> = corners
        .iter()
        .filter(
            |c| matches!(c.source, CornerSource::Constraint { a, b, .. } if a == b && a / 2 == 10),
        )
        .collect();
    assert_eq!(before.len(), 2);
    assert_eq!(before[0].rest, before[1].rest);
    assert_ne!(before[0].source, before[1].source);
}

#[test]
fn sides_follow_the_surface_normal() {
    // A curve walking +x on a +z surface has its left (N × t = +y) above it.
    let mesh = grid(N, Tess::Quads);
    let (s, pos) = sampling(&[(
        line(p(0.0503, 0.4301), p(0.9497, 0.4301), 10),
        false,
        None,
        None,
    )]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    let tips = [b.samples[0].face, b.samples[9].face];
    for f in 0..b.mesh.num_faces() {
        if tips.contains(&b.face_origin[f]) {
            continue; // a crack's face lies on both sides
        }
        let corners = b.mesh.face(f).unwrap();
        let centre: DVec3 = corners.iter().map(|c| c.rest).sum::<DVec3>() / corners.len() as f64;
        for c in corners {
            if let CornerSource::Constraint { a, .. } = c.source {
                let left = a % 2 == 0;
                assert_eq!(left, centre.y > 0.4301, "face {f}: corner {c:?}");
            }
        }
    }
}

#[test]
fn islands_inside_one_face_are_removed() {
    let mesh = grid(N, Tess::Quads);
    let (s, pos) = sampling(&[
        (line(p(0.53, 0.53), p(0.58, 0.56), 4), false, None, None),
        (
            line(p(0.031, 0.217), p(0.963, 0.741), 20),
            false,
            None,
            None,
        ),
    ]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    assert!(b.samples[..4].iter().all(|s| s.island));
    assert!(b.samples[4..].iter().all(|s| !s.island));
    for c in &b.mesh.corners {
        if let CornerSource::Constraint { a, b, .. } = c.source {
            assert!(a >= 8 && b >= 8, "an island constraint is used");
        }
    }
    check_binding("island", &mesh, &s, &b);
    check_solver("island", &mesh, &b);
}

fn unsupported(mesh: &PolyMesh, curves: &[Poly]) -> &'static str {
    let (s, pos) = sampling(curves);
    match bind(mesh, &s, &pos, &BindOptions::default()) {
        Err(CutError::Unsupported { what, .. }) => what,
        other => panic!("expected Unsupported, got {other:?}"),
    }
}

#[test]
fn ill_posed_configurations_are_refused() {
    let mesh = grid(N, Tess::Quads);
    // Two curves crossing without a shared knot, inside faces...
    let what = unsupported(
        &mesh,
        &[
            (line(p(0.1031, 0.31), p(0.9017, 0.71), 9), false, None, None),
            (
                line(p(0.1187, 0.6913), p(0.8893, 0.3317), 9),
                false,
                None,
                None,
            ),
        ],
    );
    assert!(what.contains("cross"), "{what}");
    // ...at a mesh vertex, (0.5, 0.5)...
    let what = unsupported(
        &mesh,
        &[
            (line(p(0.2, 0.2), p(0.8, 0.8), 7), false, None, None),
            (line(p(0.2, 0.8), p(0.8, 0.2), 7), false, None, None),
        ],
    );
    assert!(what.contains("vertex"), "{what}");
    // ...or running along one grid line over a shared stretch.
    let what = unsupported(
        &mesh,
        &[
            (line(p(0.1, 0.5), p(0.6, 0.5), 11), false, None, None),
            (line(p(0.4, 0.5), p(0.9, 0.5), 11), false, None, None),
        ],
    );
    assert!(what.contains("vertex") || what.contains("edge"), "{what}");
    // A curve inside a non-convex face: an L-shaped hexagon in a 2 × 2 grid's corner.
    let points: Vec<Vec3> = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
        (2.0, 2.0),
    ]
    .iter()
    .map(|&(x, y)| Vec3::new(x, y, 0.0))
    .collect();
    let l_mesh = PolyMesh::new(points, &[6, 4], &[0, 1, 2, 3, 4, 5, 3, 2, 6, 4]).unwrap();
    let what = unsupported(
        &l_mesh,
        &[(line(p(0.3, 1.7), p(1.7, 0.3), 6), false, None, None)],
    );
    assert!(what.contains("non-convex"), "{what}");
}

#[test]
fn a_sample_off_the_surface_is_named() {
    let mesh = grid(N, Tess::Quads);
    let mut pts = line(p(0.1031, 0.31), p(0.9017, 0.71), 9);
    pts[5].z = 0.2;
    let (s, pos) = sampling(&[(pts, false, None, None)]);
    match bind(&mesh, &s, &pos, &BindOptions::default()) {
        Err(CutError::TooFar { sample, curve, .. }) => assert_eq!((sample, curve), (5, 0)),
        other => panic!("{other:?}"),
    }
    // Within the tolerance the offset is kept.
    let mut pts = line(p(0.1031, 0.31), p(0.9017, 0.71), 9);
    pts[5].z = 1e-3;
    let (s, pos) = sampling(&[(pts, false, None, None)]);
    let b = bind(&mesh, &s, &pos, &BindOptions::default()).unwrap();
    assert!((b.samples[5].offset - DVec3::new(0.0, 0.0, -1e-3)).length() < 1e-9);
    // Wrong counts are refused.
    assert!(matches!(
        bind(&mesh, &s, &pos[1..], &BindOptions::default()),
        Err(CutError::PositionCount { .. })
    ));
}

#[test]
fn the_planar_projection_helpers_agree() {
    let mesh = grid(2, Tess::Quads);
    let points: Vec<DVec3> = mesh.points.iter().map(|p| p.as_dvec3()).collect();
    let g = FaceGeom::new(&[0, 1, 4, 3], &points);
    assert!(g.convex && g.planar);
    let a: f64 = (0..4)
        .map(|k| {
            let (a, b): (DVec2, DVec2) = g.edge2(k);
            0.5 * a.perp_dot(b)
        })
        .sum();
    assert!((a - 0.25).abs() < 1e-12);
}
