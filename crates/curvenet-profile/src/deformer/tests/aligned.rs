//! The deformer on curves that meet the mesh's own elements: along edges, through vertices,
//! on an edge loop of a curved tube.

use super::*;

/// A cross centred on the grid vertex (0.5, 0.5) with arms of `arm` along the grid lines.
fn edge_cross(arm: f32) -> Curvenet {
    let mut b = crate::analysis::fixtures::NetBuilder::default();
    let centre = Vec3::new(0.5, 0.5, 0.0);
    let c = b.knot(centre);
    for d in [Vec3::X, Vec3::Y, -Vec3::X, -Vec3::Y] {
        let k = b.knot(centre + d * arm);
        b.line(c, k);
    }
    b.build()
}

/// A diagonal through grid vertices (along edges on the triangle grid) with a T off it at the
/// vertex (0.5, 0.5).
fn diagonal_tee() -> Curvenet {
    let mut b = crate::analysis::fixtures::NetBuilder::default();
    let c = b.knot(Vec3::new(0.5, 0.5, 0.0));
    for q in [
        Vec3::new(0.2, 0.2, 0.0),
        Vec3::new(0.8, 0.8, 0.0),
        Vec3::new(0.8, 0.3, 0.0),
    ] {
        let k = b.knot(q);
        b.line(c, k);
    }
    b.build()
}

#[test]
fn curves_along_edges_and_through_vertices_keep_identity_and_rigid_motion() {
    for (name, mesh) in meshes() {
        for (net, cn) in [
            ("edge cross", edge_cross(0.3)),
            ("diagonal tee", diagonal_tee()),
        ] {
            let d = bind(&mesh, &cn);
            let dd = diagonal(&mesh);
            let on_curve = (0..d.num_vertices())
                .filter(|&v| d.solver().vertex_role(v) == Some(crate::solve::VertexRole::Curve))
                .count();
            assert!(
                on_curve >= 10,
                "{name} {net}: {on_curve} vertices on the curvenet"
            );
            let err = max_distance(&run(&d, &cn.points), &mesh.points) / dd;
            let motion = rigid();
            let out = run(&d, &pose(&cn, &motion));
            let rigid_err = max_distance(&out, &pose_points(&mesh.points, &motion)) / dd;
            eprintln!(
                "{name} {net}: {on_curve} vertices on the curvenet; identity {err:.3e} D, \
                 rigid {rigid_err:.3e} D"
            );
            assert!(err < 1e-6, "{name} {net}: {err:e} D");
            assert!(rigid_err < 1e-4, "{name} {net}: {rigid_err:e} D");
        }
    }
}

#[test]
fn folding_along_an_edge_line_creases_there() {
    let x0 = 0.5;
    let fold_at = |p: DVec3| {
        if p.x < x0 {
            DVec3::new(x0, p.y, p.z + (x0 - p.x))
        } else {
            p
        }
    };
    for (name, mesh) in meshes() {
        let cn = edge_cross(0.3);
        let d = bind(&mesh, &cn);
        let out = run(&d, &pose(&cn, fold_at));
        let cell = 1.0 / 20.0;
        let (mut left, mut right) = (DVec3::ZERO, DVec3::ZERO);
        for (n, c) in face_normals(&mesh, &out) {
            let dy = (c.y - 0.5).abs();
            let dx = c.x - x0;
            if !(0.08..=0.22).contains(&dy) || !(0.4 * cell..=2.0 * cell).contains(&dx.abs()) {
                continue;
            }
            if dx < 0.0 {
                left += n.as_dvec3();
            } else {
                right += n.as_dvec3();
            }
        }
        let standing = left
            .angle_between(DVec3::X)
            .min(left.angle_between(-DVec3::X))
            .to_degrees();
        let flat = right
            .angle_between(DVec3::Z)
            .min(right.angle_between(-DVec3::Z))
            .to_degrees();
        // The vertices on the fold line stay on it: the crease is the edge line itself.
        let on_line = mesh
            .points
            .iter()
            .zip(&out)
            .filter(|(r, _)| r.x == 0.5 && (r.y - 0.5).abs() < 0.25)
            .map(|(r, o)| o.as_dvec3().distance(r.as_dvec3()))
            .fold(0.0, f64::max);
        eprintln!(
            "edge-line crease {name}: folded side {standing:.2}° off vertical, other \
             {flat:.2}° off flat; fold-line vertices moved {on_line:.3e}"
        );
        assert!(
            standing < 10.0 && flat < 10.0,
            "{name}: {standing}°, {flat}°"
        );
        assert!(on_line < 1e-6, "{name}: {on_line}");
    }
}

/// As the arm example: a ring drawn on an edge loop of a tube (a circle through the loop's
/// vertices, bulging off its edges between them) and a line along the tube's vertex line meeting
/// it at a mesh vertex, 4-valent.
/// The curvenet of [`a_ring_on_an_edge_loop_of_a_tube_binds_and_keeps_identity`].
fn tube_edge_loop() -> Curvenet {
    tube_ring_and_line(0.0, 1.0, 0.45, 1.6)
}

#[test]
fn a_ring_on_an_edge_loop_of_a_tube_binds_and_keeps_identity() {
    let mesh = cylinder(24, 12, 1.0, 2.0);
    let cn = tube_edge_loop();
    let d = bind(&mesh, &cn);
    // The loop's 24 vertices and the vertex line's between z = 0.45 and 1.6 are the curvenet's.
    let on_curve = (0..d.num_vertices())
        .filter(|&v| d.solver().vertex_role(v) == Some(crate::solve::VertexRole::Curve))
        .count();
    let dd = diagonal(&mesh);
    let err = max_distance(&run(&d, &cn.points), &mesh.points) / dd;
    let motion = rigid();
    let out = run(&d, &pose(&cn, &motion));
    let rigid_err = max_distance(&out, &pose_points(&mesh.points, &motion)) / dd;
    eprintln!(
        "edge-loop ring: {on_curve} vertices on the curvenet, {} cut faces for {}; identity \
         {err:.3e} D, rigid {rigid_err:.3e} D",
        d.bind_report().cut_faces,
        mesh.num_faces()
    );
    assert_eq!(on_curve, 24 + 6, "{on_curve}");
    assert!(err < 1e-6, "{err:e} D");
    assert!(rigid_err < 1e-4, "{rigid_err:e} D");
}

/// Layered on a rigidly moved copy of a curved mesh with the curvenet moved alike, `preceding`
/// is the identity there: the corners off their chords keep their offsets on the incoming
/// surface.
#[test]
fn preceding_identity_on_a_moved_tube() {
    let mesh = cylinder(24, 12, 1.0, 2.0);
    let motion = rigid();
    let incoming = pose_points(&mesh.points, &motion);
    for (net, cn) in [
        ("tube cross", tube_cross()),
        ("edge loop", tube_edge_loop()),
    ] {
        let d = bind(&mesh, &cn);
        let mut out = vec![Vec3::ZERO; d.num_vertices()];
        d.deform_layered(
            &pose(&cn, &motion),
            &incoming,
            RestMode::Preceding,
            &mut out,
        )
        .unwrap();
        let err = max_distance(&out, &incoming) / diagonal(&mesh);
        eprintln!("preceding identity, moved tube, {net}: {err:.3e} D");
        assert!(err < 1e-6, "{net}: {err:e} D");
    }
}

/// Rings on random edge loops of the tube (knots on the loop's vertices or between them) with an
/// axial line meeting them, along a vertex line or through the middle of facets: each binds and
/// keeps identity and rigid motion.
#[test]
fn rings_on_random_edge_loops_of_a_tube() {
    let mesh = cylinder(24, 12, 1.0, 2.0);
    let dd = diagonal(&mesh);
    let mut rng = curvenet_testkit::Rng::lcg(0x0123_4567);
    let step = std::f32::consts::TAU / 24.0;
    for trial in 0..12 {
        let ring = 2 + (rng.next_f64() * 8.0) as usize;
        let z = 2.0 * ring as f32 / 12.0;
        let on_vertex = trial % 2 == 0;
        let a = if on_vertex {
            step * (rng.next_f64() * 24.0).floor() as f32
        } else {
            step * (rng.next_f64() * 24.0) as f32
        };
        let cn = tube_ring_and_line(a, z, (z - 0.55).max(0.05), (z + 0.55).min(1.95));
        let what = format!("trial {trial}: loop {ring}, angle {a}, knot on a vertex {on_vertex}");
        let d = ProfileDeformer::bind(&mesh, &cn, &unlimited())
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let on_curve = (0..d.num_vertices())
            .filter(|&v| d.solver().vertex_role(v) == Some(crate::solve::VertexRole::Curve))
            .count();
        let err = max_distance(&run(&d, &cn.points), &mesh.points) / dd;
        let motion = rigid();
        let out = run(&d, &pose(&cn, &motion));
        let rigid_err = max_distance(&out, &pose_points(&mesh.points, &motion)) / dd;
        eprintln!(
            "{what}: {on_curve} curve vertices; identity {err:.3e} D, rigid {rigid_err:.3e} D"
        );
        assert!(on_curve >= 24, "{what}: {on_curve}");
        assert!(err < 1e-6, "{what}: {err:e} D");
        assert!(rigid_err < 1e-4, "{what}: {rigid_err:e} D");
    }
}

/// Under a bend, the mesh vertices the edge cross runs through land on the posed curves (the
/// polyline of posed samples): the curvenet wins there.
#[test]
fn vertices_on_the_curvenet_follow_the_posed_curves() {
    for (name, mesh) in meshes() {
        let cn = edge_cross(0.3);
        let d = bind(&mesh, &cn);
        let dd = diagonal(&mesh);
        for r in [0.4, 1.0] {
            let posed_pool = pose(&cn, wrap(r));
            let out = run(&d, &posed_pool);
            let posed = d.posed_samples(&posed_pool).unwrap();
            let mut worst = 0.0f64;
            let mut count = 0;
            for (v, o) in out.iter().enumerate() {
                if d.solver().vertex_role(v) != Some(crate::solve::VertexRole::Curve) {
                    continue;
                }
                count += 1;
                let o = o.as_dvec3();
                let mut near = f64::INFINITY;
                for cs in &d.sampling().curves {
                    let range = cs.range();
                    for j in range.start..range.end - 1 {
                        let (a, b) = (posed[j], posed[j + 1]);
                        let e = b - a;
                        let t = ((o - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                        near = near.min(o.distance(a + e * t));
                    }
                }
                worst = worst.max(near);
            }
            eprintln!(
                "{name}, wrap radius {r}: {count} curve vertices, farthest {:.3e} D from the \
                 posed curves",
                worst / dd
            );
            assert!(count >= 20, "{name}: {count}");
            assert!(worst / dd < 1e-4, "{name}: {:e} D", worst / dd);
        }
    }
}

/// The arm example (examples/arm/make_arm.py): a tube along x, 36 rings × 24 sides, radius 0.25,
/// length 3, with its ElbowNet — a ring of four quarter arcs on the edge loop at x = 1.5 (knots
/// on loop vertices) and two splines along the vertex line y = +0.25, z = 0 meeting the ring at
/// its top knot, a mesh vertex: 4-valent.
fn arm() -> (PolyMesh, Curvenet) {
    let (length, radius, rings, sides) = (3.0f64, 0.25f64, 36usize, 24usize);
    let mut points = Vec::new();
    for r in 0..=rings {
        let x = length * r as f64 / rings as f64;
        for s in 0..sides {
            let a = std::f64::consts::TAU * s as f64 / sides as f64;
            points.push(DVec3::new(x, radius * a.cos(), radius * a.sin()).as_vec3());
        }
    }
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    for r in 0..rings {
        for s in 0..sides {
            let (a, b) = ((r * sides + s) as i32, (r * sides + (s + 1) % sides) as i32);
            counts.push(4);
            indices.extend([a, a + sides as i32, b + sides as i32, b]);
        }
    }
    let mesh = PolyMesh::new(points, &counts, &indices).unwrap();
    let mut b = crate::analysis::fixtures::NetBuilder::default();
    let k = 4.0 / 3.0 * (std::f64::consts::PI / 8.0).tan();
    let knot_at = |a: f64| DVec3::new(1.5, radius * a.cos(), radius * a.sin());
    let angles = [0.0, 0.5, 1.0, 1.5].map(|q| q * std::f64::consts::PI);
    let knots: Vec<u32> = angles
        .iter()
        .map(|&a| b.knot(knot_at(a).as_vec3()))
        .collect();
    for q in 0..4 {
        let (a0, a1) = (angles[q], angles[q] + std::f64::consts::FRAC_PI_2);
        let t0 = DVec3::new(0.0, -a0.sin() * radius * k, a0.cos() * radius * k);
        let t1 = DVec3::new(0.0, a1.sin() * radius * k, -a1.cos() * radius * k);
        let (p0, p1) = (knot_at(a0), knot_at(a1));
        b.curve(
            knots[q],
            (p0 + t0).as_vec3(),
            (p1 + t1).as_vec3(),
            knots[(q + 1) % 4],
        );
    }
    let top = |x: f64| DVec3::new(x, radius, 0.0).as_vec3();
    let (start, end) = (b.knot(top(0.6)), b.knot(top(2.4)));
    b.curve(start, top(0.9), top(1.2), knots[0]);
    b.curve(knots[0], top(1.8), top(2.1), end);
    (mesh, b.build())
}

#[test]
fn the_arm_example_binds_keeps_identity_and_bends() {
    let (mesh, cn) = arm();
    let d = bind(&mesh, &cn);
    let dd = diagonal(&mesh);
    let on_curve = (0..d.num_vertices())
        .filter(|&v| d.solver().vertex_role(v) == Some(crate::solve::VertexRole::Curve))
        .count();
    let report = d.bind_report();
    let err = max_distance(&run(&d, &cn.points), &mesh.points) / dd;
    let motion = rigid();
    let rigid_err = max_distance(
        &run(&d, &pose(&cn, &motion)),
        &pose_points(&mesh.points, &motion),
    ) / dd;
    eprintln!(
        "arm: {} samples, {} cut faces for {}, {on_curve} vertices on the curvenet; identity \
         {err:.3e} D, rigid {rigid_err:.3e} D",
        report.samples,
        report.cut_faces,
        mesh.num_faces()
    );
    // The loop's 24 vertices and the top line's 21 between x = 0.6 and 2.4 (ring spacing 1/12),
    // one of them the loop's.
    assert_eq!(on_curve, 24 + 21 - 1, "{on_curve}");
    assert!(err < 1e-6, "{err:e} D");
    assert!(rigid_err < 1e-4, "{rigid_err:e} D");

    // Bend the elbow: the forearm side of the top line turns 60° about z through the elbow and
    // the ring half as far, as the example's skinning weights do at x = 1.5.
    let turn = |angle: f64| {
        let q = glam::DQuat::from_rotation_z(angle);
        let elbow = DVec3::new(1.5, 0.0, 0.0);
        move |p: DVec3| elbow + q * (p - elbow)
    };
    let (full, half) = (turn(60f64.to_radians()), turn(30f64.to_radians()));
    let posed: Vec<Vec3> = cn
        .points
        .iter()
        .map(|p| {
            let p = p.as_dvec3();
            if p.x > 1.5 + 1e-3 {
                full(p)
            } else if p.x > 1.5 - 1e-3 {
                half(p)
            } else {
                p
            }
            .as_vec3()
        })
        .collect();
    let out = run(&d, &posed);
    assert!(out.iter().all(|p| p.is_finite()));
    // The mesh vertices on the top line (which lies on the surface, no offsets) land on the
    // posed line.
    let posed_samples = d.posed_samples(&posed).unwrap();
    let (mut worst, mut count) = (0.0f64, 0);
    for (v, (o, r)) in out.iter().zip(&mesh.points).enumerate() {
        let on_line = (r.y - 0.25).abs() < 1e-6 && r.z.abs() < 1e-6;
        if d.solver().vertex_role(v) != Some(crate::solve::VertexRole::Curve) || !on_line {
            continue;
        }
        let o = o.as_dvec3();
        let near = posed_samples
            .windows(2)
            .map(|w| {
                let e = w[1] - w[0];
                let t = ((o - w[0]).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                o.distance(w[0] + e * t)
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(near);
        count += 1;
    }
    assert_eq!(count, 21);
    // Beyond the curvenet the tube is free (nothing pins it; in the example the skinning of the
    // preceding rest pose does): its ends take a blend of the ring's and the line's turns.
    let (mut shoulder, mut wrist) = (0.0f64, 0.0f64);
    for (o, r) in out.iter().zip(&mesh.points) {
        let (o, r) = (o.as_dvec3(), r.as_dvec3());
        if r.x < 0.1 {
            shoulder = shoulder.max(o.distance(r));
        }
        if r.x > 2.9 {
            wrist = wrist.max(o.distance(full(r)));
        }
    }
    eprintln!(
        "arm, elbow bent 60°: top-line vertices {:.3e} D off the posed line; free ends: shoulder \
         moved {:.3e} D, wrist {:.3e} D off the forearm's turn",
        worst / dd,
        shoulder / dd,
        wrist / dd
    );
    assert!(worst / dd < 1e-4, "{:e} D", worst / dd);
}
