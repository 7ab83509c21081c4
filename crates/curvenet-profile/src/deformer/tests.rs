use super::fixtures::*;
use super::*;
use curvenet_geom::surface::Surface;

mod aligned;

/// Bound with no reach limit: these are the method's own properties (the derived reach has
/// tests of its own).
fn bind(mesh: &PolyMesh, cn: &Curvenet) -> ProfileDeformer {
    ProfileDeformer::bind(mesh, cn, &unlimited()).unwrap_or_else(|e| panic!("bind failed: {e}"))
}

fn run(d: &ProfileDeformer, posed: &[Vec3]) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; d.num_vertices()];
    d.deform(posed, &mut out)
        .unwrap_or_else(|e| panic!("deform failed: {e}"));
    out
}

fn meshes() -> Vec<(&'static str, PolyMesh)> {
    vec![
        ("quads 20", grid(20, Tess::Quads)),
        ("triangles 20", grid(20, Tess::Triangles)),
    ]
}

#[test]
fn identity_pose_reproduces_the_rest_mesh() {
    for (name, mesh) in meshes() {
        for (net, cn) in [("cross", cross(0.3)), ("tee", tee(0.3, 0.25))] {
            let d = bind(&mesh, &cn);
            let out = run(&d, &cn.points);
            let err = max_distance(&out, &mesh.points) / diagonal(&mesh);
            eprintln!("identity {name} {net}: {err:.3e} D");
            assert!(err < 1e-6, "{name} {net}: {err:e} D");
        }
    }
}

/// On the tube `cylinder(24, 12, 1, 2)`: an axial line through the middle of a facet and a ring,
/// crossing at one knot — generic positions, so every crossing corner stands off its chord.
fn tube_cross() -> Curvenet {
    tube_ring_and_line(std::f32::consts::TAU * 3.43 / 24.0, 1.037, 0.45, 1.6)
}

#[test]
fn identity_on_a_cylinder() {
    let mesh = cylinder(24, 12, 1.0, 2.0);
    let cn = tube_cross();
    let d = bind(&mesh, &cn);
    let out = run(&d, &cn.points);
    let err = max_distance(&out, &mesh.points) / diagonal(&mesh);
    eprintln!("identity cylinder: {err:.3e} D");
    // Exact up to rounding: crossing corners off their samples' chord carry their offsets.
    assert!(err < 1e-6, "{err:e} D");
    let motion = rigid();
    let posed = pose(&cn, &motion);
    let out = run(&d, &posed);
    let expected = pose_points(&mesh.points, &motion);
    let rigid_err = max_distance(&out, &expected) / diagonal(&mesh);
    eprintln!("rigid cylinder: {rigid_err:.3e} D");
    assert!(rigid_err < 1e-4, "{rigid_err:e} D");
}

fn pose_points(points: &[Vec3], f: impl Fn(DVec3) -> DVec3) -> Vec<Vec3> {
    points.iter().map(|p| f(p.as_dvec3()).as_vec3()).collect()
}

#[test]
fn rigid_motion_moves_the_mesh_rigidly() {
    for (name, mesh) in meshes() {
        let cn = cross(0.3);
        let d = bind(&mesh, &cn);
        let motion = rigid();
        let out = run(&d, &pose(&cn, &motion));
        let expected = pose_points(&mesh.points, &motion);
        let err = max_distance(&out, &expected) / diagonal(&mesh);
        eprintln!("rigid {name}: {err:.3e} D");
        assert!(err < 1e-4, "{name}: {err:e} D");
    }
}

/// The deformed mesh evaluated where each (non-island) rest sample was bound — its face's fan
/// triangle at the binding's barycentric coordinates — against the posed sample's target
/// q + F·offset (= q here: the rest samples lie on the plane). Returns the largest distance over
/// D for samples farther than two mean edge lengths from every anchor (a curve's free end), and
/// for those nearer.
fn curve_reproduction(mesh: &PolyMesh, d: &ProfileDeformer, posed_pool: &[Vec3]) -> (f64, f64) {
    let out = run(d, posed_pool);
    let surface = Surface::new(mesh).unwrap();
    let posed = d.posed_samples(posed_pool).unwrap();
    let bindings = d.projected_samples();
    let mut anchors = Vec::new();
    for (curve, cs) in d.topology().curves.iter().zip(&d.sampling().curves) {
        let range = cs.range();
        if curve.start == analysis::CurveEnd::Anchor {
            anchors.push(d.rest_samples()[range.start]);
        }
        if curve.end == analysis::CurveEnd::Anchor {
            anchors.push(d.rest_samples()[range.end - 1]);
        }
    }
    let near = 2.0 * f64::from(mesh.mean_edge_length());
    let (mut interior, mut tips): (f64, f64) = (0.0, 0.0);
    for ((b, q), rest) in bindings.iter().zip(&posed).zip(d.rest_samples()) {
        if b.island {
            continue;
        }
        let tri = surface.triangles()[b.triangle];
        let p: DVec3 = (0..3)
            .map(|i| out[tri[i] as usize].as_dvec3() * b.barycentric[i])
            .sum();
        let target = *q; // F·offset vanishes: the offsets are zero on the plane.
        assert!(b.offset.length() < 1e-9);
        let e = p.distance(target);
        if anchors.iter().any(|a| a.distance(*rest) < near) {
            tips = tips.max(e);
        } else {
            interior = interior.max(e);
        }
    }
    (interior / diagonal(mesh), tips / diagonal(mesh))
}

#[test]
fn bent_curves_are_reproduced_by_the_mesh() {
    for (name, mesh) in meshes() {
        let cn = cross(0.3);
        let d = bind(&mesh, &cn);
        for r in [0.4, 1.0] {
            let posed = pose(&cn, wrap(r));
            let (interior, tips) = curve_reproduction(&mesh, &d, &posed);
            eprintln!(
                "curve reproduction {name}, wrap radius {r}: {interior:.3e} D beyond two edge \
                 lengths from the anchors, {tips:.3e} D nearer"
            );
            assert!(interior < 1e-3, "{name}: {interior:e} D");
            assert!(tips < 2e-2, "{name}: {tips:e} D");
        }
    }
}

/// Sums of the normals of the faces left and right of the vertical arms through [`CENTRE`]: away
/// from the junction and the arms' ends (0.08 to 0.22 from it along y), `dx` from the arms.
fn beside_the_vertical_arms(
    normals: &[(Vec3, DVec3)],
    dx: std::ops::RangeInclusive<f64>,
) -> (DVec3, DVec3) {
    let x0 = f64::from(CENTRE.x);
    let (mut left, mut right) = (DVec3::ZERO, DVec3::ZERO);
    for (n, c) in normals {
        let dy = (c.y - f64::from(CENTRE.y)).abs();
        if !(0.08..=0.22).contains(&dy) || !dx.contains(&(c.x - x0).abs()) {
            continue;
        }
        if c.x < x0 {
            left += n.as_dvec3();
        } else {
            right += n.as_dvec3();
        }
    }
    (left, right)
}

#[test]
fn folding_one_side_makes_a_crease() {
    for (name, mesh) in meshes() {
        let cn = cross(0.3);
        let d = bind(&mesh, &cn);
        let posed = pose(&cn, fold);
        let out = run(&d, &posed);
        let normals = face_normals(&mesh, &out);
        // Between half a cell and two cells from the vertical curve.
        let cell = 1.0 / 20.0;
        let (left, right) = beside_the_vertical_arms(&normals, 0.5 * cell..=2.0 * cell);
        let angle = left.angle_between(right).to_degrees();
        eprintln!("crease {name}: {angle:.2}° (left {left:?}, right {right:?})");
        assert!(angle > 60.0, "{name}: {angle}°");
        // The folded side stands up (normal along ±x), the other stays flat: a hinge, not a bow.
        let standing = left
            .angle_between(DVec3::X)
            .min(left.angle_between(-DVec3::X));
        let flat = right
            .angle_between(DVec3::Z)
            .min(right.angle_between(-DVec3::Z));
        let (standing, flat) = (standing.to_degrees(), flat.to_degrees());
        eprintln!(
            "crease {name}: folded side {standing:.2}° off vertical, other {flat:.2}° off flat"
        );
        assert!(
            standing < 10.0 && flat < 10.0,
            "{name}: {standing}°, {flat}°"
        );
    }
}

/// The largest distance from a vertex of `a` whose rest position passes `keep` to the surface `b`.
fn one_way(a: &PolyMesh, rest: &PolyMesh, b: &PolyMesh, keep: impl Fn(Vec3) -> bool) -> f64 {
    let s = Surface::new(b).unwrap();
    a.points
        .iter()
        .zip(&rest.points)
        .filter(|(_, r)| keep(**r))
        .map(|(p, _)| f64::from(s.closest(*p).unwrap().distance))
        .fold(0.0, f64::max)
}

/// Paper Fig. 8: one curvenet and pose on three tessellations of the unit square. Whole meshes
/// agree within 1e-2 D (symmetric closest-point distance over vertices) for a moderate bend;
/// for a strong bend the region the curvenet spans (its bounding square) agrees within 1e-2 D,
/// while the free region beyond the curves' anchors differs more (reported, not asserted).
#[test]
fn resolution_independence() {
    let cn = cross(0.3);
    let tessellations = [
        ("quads 20", grid(20, Tess::Quads)),
        ("quads 40", grid(40, Tess::Quads)),
        ("triangles 20", grid(20, Tess::Triangles)),
    ];
    let dd = diagonal(&tessellations[0].1);
    let spanned = |r: Vec3| (r.x - CENTRE.x).abs() <= 0.3 && (r.y - CENTRE.y).abs() <= 0.3;
    for (radius, whole_limit) in [(1.0, Some(1e-2)), (0.4, None)] {
        let posed = pose(&cn, wrap(radius));
        let deformed: Vec<PolyMesh> = tessellations
            .iter()
            .map(|(_, mesh)| with_points(mesh, &run(&bind(mesh, &cn), &posed)))
            .collect();
        for i in 0..deformed.len() {
            for j in i + 1..deformed.len() {
                let (a, b) = (&deformed[i], &deformed[j]);
                let (ra, rb) = (&tessellations[i].1, &tessellations[j].1);
                let whole = symmetric_distance(a, b) / dd;
                let region = one_way(a, ra, b, spanned).max(one_way(b, rb, a, spanned)) / dd;
                let (na, nb) = (tessellations[i].0, tessellations[j].0);
                eprintln!(
                    "resolution, wrap radius {radius}, {na} vs {nb}: whole {whole:.3e} D, \
                     curvenet region {region:.3e} D"
                );
                assert!(region < 1e-2, "{na} vs {nb}: {region:e} D");
                if let Some(limit) = whole_limit {
                    assert!(whole < limit, "{na} vs {nb}: {whole:e} D");
                }
            }
        }
    }
}

#[test]
fn errors_name_their_stage() {
    let mesh = grid(20, Tess::Quads);
    // A curve far off the surface fails in the cut.
    let mut cn = cross(0.3);
    for p in &mut cn.points {
        p.z += 0.5;
    }
    let e = ProfileDeformer::bind(&mesh, &cn, &DeformerOptions::default()).unwrap_err();
    assert_eq!(e.stage(), "cut", "{e}");
    assert!(e.to_string().starts_with("cut: "), "{e}");
    // A spline index outside the pool fails in the analysis.
    let mut cn = cross(0.3);
    cn.splines.push([0, 1, 2, 99]);
    let e = ProfileDeformer::bind(&mesh, &cn, &DeformerOptions::default()).unwrap_err();
    assert_eq!(e.stage(), "analysis", "{e}");
    // A posed pool of the wrong size is refused, not indexed.
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let mut out = vec![Vec3::ZERO; d.num_vertices()];
    let e = d.deform(&cn.points[1..], &mut out).unwrap_err();
    assert_eq!(e.stage(), "input", "{e}");
    let e = d.deform(&cn.points, &mut out[1..]).unwrap_err();
    assert_eq!(e.stage(), "input", "{e}");
    // A posed curve with a zero-length segment fails in the frames.
    let posed = vec![CENTRE; cn.points.len()];
    let e = d.deform(&posed, &mut out).unwrap_err();
    assert_eq!(e.stage(), "frames", "{e}");
}

/// A T cannot hinge: the side without the stem takes its normal from the stem side's two
/// corners (the near-parallel fallback), so folding the stem turns both sides alike.
#[test]
fn a_tee_folds_both_sides_together() {
    let mesh = grid(20, Tess::Quads);
    let cn = tee(0.3, 0.25);
    let d = bind(&mesh, &cn);
    let posed = pose(&cn, fold);
    let out = run(&d, &posed);
    let (left, right) = beside_the_vertical_arms(&face_normals(&mesh, &out), 0.025..=0.1);
    let angle = left.angle_between(right).to_degrees();
    let tilt = right.angle_between(DVec3::Z).to_degrees();
    eprintln!("tee fold: sides differ by {angle:.2}°, the stemless side tilts {tilt:.2}°");
    assert!(angle < 30.0, "{angle}°");
}

/// A small closed loop inside one face is an island: it binds, its samples are flagged, and it
/// has no effect on the mesh (its isolated-curve frames take the posed-normal fallback).
#[test]
fn islands_bind_and_do_nothing() {
    let mesh = grid(20, Tess::Quads);
    let mut b = crate::analysis::fixtures::NetBuilder::default();
    let c = b.knot(CENTRE);
    for d in [Vec3::X, Vec3::Y, -Vec3::X, -Vec3::Y] {
        let k = b.knot(CENTRE + d * 0.3);
        b.line(c, k);
    }
    // A triangle inside the face [0.8, 0.85] × [0.2, 0.25].
    let p = [
        Vec3::new(0.812, 0.213, 0.0),
        Vec3::new(0.838, 0.217, 0.0),
        Vec3::new(0.824, 0.239, 0.0),
    ];
    let k: Vec<u32> = p.iter().map(|&q| b.knot(q)).collect();
    b.line(k[0], k[1]);
    b.line(k[1], k[2]);
    b.line(k[2], k[0]);
    let with_island = b.build();
    let d = bind(&mesh, &with_island);
    let islands = d.projected_samples().iter().filter(|s| s.island).count();
    assert!(islands >= 3, "{islands} island samples");
    let plain = bind(&mesh, &cross(0.3));

    // Any pose of the cross gives the same mesh, whatever the island does.
    let cross_pose = pose(&cross(0.3), wrap(0.5));
    let mut posed = pose(&with_island, |q| q * 1.3 + DVec3::Z);
    posed[..cross_pose.len()].copy_from_slice(&cross_pose);
    let a = run(&d, &posed);
    let b = run(&plain, &cross_pose);
    let err = max_distance(&a, &b) / diagonal(&mesh);
    eprintln!("island: {islands} island samples; mesh differs by {err:.3e} D");
    assert!(err < 1e-6, "{err:e} D");
}

/// A mesh component no curve reaches is held at rest.
#[test]
fn unreached_components_stay_at_rest() {
    let grid_mesh = grid(20, Tess::Quads);
    let mesh = with_separate_face(
        &grid_mesh,
        &[
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.5, 0.0, 0.0),
            Vec3::new(2.5, 0.5, 0.0),
            Vec3::new(2.0, 0.5, 0.0),
        ],
    );
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    assert_eq!(d.bind_report().held_vertices, 4);
    let motion = rigid();
    let out = run(&d, &pose(&cn, &motion));
    let n = grid_mesh.points.len();
    let moved = max_distance(&out[..n], &pose_points(&grid_mesh.points, &motion));
    let held = max_distance(&out[n..], &mesh.points[n..]);
    eprintln!(
        "held: reached component {:.3e} D off rigid, held component {held:e} off rest",
        moved / diagonal(&mesh)
    );
    assert!(moved / diagonal(&mesh) < 1e-4);
    assert_eq!(held, 0.0);
}

#[test]
fn pose_frames_are_the_rest_frames_turned_with_the_pose() {
    let mesh = grid(20, Tess::Quads);
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let (samples, frames) = d.pose_frames(&cn.points, None).unwrap();
    assert_eq!(samples.len(), d.rest_samples().len());
    let rest = d.rest_frames();
    assert_eq!(frames.curves.len(), rest.curves.len());
    use crate::frames::SegmentFrame;
    let pairs = |a: &Frames, b: &Frames| -> Vec<(SegmentFrame, SegmentFrame)> {
        a.curves
            .iter()
            .zip(&b.curves)
            .flat_map(|(x, y)| x.segments.iter().copied().zip(y.segments.iter().copied()))
            .collect()
    };
    for (posed, at_rest) in pairs(&frames, rest) {
        assert!((posed.left.normal - at_rest.left.normal).length() < 1e-9);
        assert!((posed.right.width - at_rest.right.width).abs() < 1e-9);
    }
    // A rigid motion turns every side normal and tangent with it: R v = f(v) - f(0).
    let motion = rigid();
    let turn = |v: DVec3| motion(v) - motion(DVec3::ZERO);
    let (_, moved) = d.pose_frames(&pose(&cn, &motion), None).unwrap();
    for (posed, at_rest) in pairs(&moved, rest) {
        assert!((posed.tangent - turn(at_rest.tangent)).length() < 1e-5);
        assert!((posed.left.normal - turn(at_rest.left.normal)).length() < 1e-5);
        assert!((posed.right.normal - turn(at_rest.right.normal)).length() < 1e-5);
    }
    // Folding one side turns that side's frames and not the other's: the hinge.
    let (_, folded) = d.pose_frames(&pose(&cn, fold), None).unwrap();
    let hinge = pairs(&folded, rest)
        .iter()
        .any(|(p, _)| p.left.normal.angle_between(p.right.normal) > 1.0);
    assert!(hinge, "no segment's sides differ after the fold");
}
