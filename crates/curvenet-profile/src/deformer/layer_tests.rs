//! The deformer layered on a mesh that earlier deformers moved (`deform_layered`).

use super::fixtures::*;
use super::*;

/// Bound with no reach limit: these are the method's own properties (the derived reach has
/// tests of its own).
fn bind(mesh: &PolyMesh, cn: &Curvenet) -> ProfileDeformer {
    ProfileDeformer::bind(mesh, cn, &unlimited()).unwrap_or_else(|e| panic!("bind failed: {e}"))
}

fn layered(d: &ProfileDeformer, posed: &[Vec3], incoming: &[Vec3], mode: RestMode) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; d.num_vertices()];
    d.deform_layered(posed, incoming, mode, &mut out)
        .unwrap_or_else(|e| panic!("deform failed: {e}"));
    out
}

fn moved(points: &[Vec3], f: impl Fn(DVec3) -> DVec3) -> Vec<Vec3> {
    points.iter().map(|p| f(p.as_dvec3()).as_vec3()).collect()
}

/// On the bind mesh itself, both rest poses are the plain deformer.
#[test]
fn layered_on_the_bind_mesh_is_the_plain_deformer() {
    let mesh = grid(20, Tess::Quads);
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let posed = pose(&cn, wrap(1.0));
    let mut plain = vec![Vec3::ZERO; mesh.points.len()];
    d.deform(&posed, &mut plain).unwrap();
    for mode in [RestMode::Projection, RestMode::Preceding] {
        let out = layered(&d, &posed, &mesh.points, mode);
        let err = max_distance(&out, &plain) / diagonal(&mesh);
        eprintln!("{mode:?} on the bind mesh: {err:.3e} D from deform");
        assert!(err < 1e-6, "{mode:?}: {err:e} D");
    }
}

/// Layered on a rigidly moved copy of the mesh with the curvenet moved alike, `preceding` is the
/// identity there, and a pose on top moves the mesh as the same pose does at rest, moved.
#[test]
fn preceding_is_equivariant_under_a_rigid_incoming_motion() {
    for tess in [Tess::Quads, Tess::Triangles] {
        let mesh = grid(20, tess);
        let cn = cross(0.3);
        let d = bind(&mesh, &cn);
        let motion = rigid();
        let incoming = moved(&mesh.points, &motion);
        let out = layered(&d, &pose(&cn, &motion), &incoming, RestMode::Preceding);
        let identity = max_distance(&out, &incoming) / diagonal(&mesh);
        let posed_rest = pose(&cn, wrap(1.0));
        let mut at_rest = vec![Vec3::ZERO; mesh.points.len()];
        d.deform(&posed_rest, &mut at_rest).unwrap();
        let posed_moved: Vec<Vec3> = moved(&posed_rest, &motion);
        let out = layered(&d, &posed_moved, &incoming, RestMode::Preceding);
        let equivariant = max_distance(&out, &moved(&at_rest, &motion)) / diagonal(&mesh);
        eprintln!("{tess:?}: identity {identity:.3e} D, equivariance {equivariant:.3e} D");
        assert!(identity < 1e-6, "{tess:?}: {identity:e} D");
        assert!(equivariant < 1e-4, "{tess:?}: {equivariant:e} D");
    }
}

/// A bent incoming surface with the curvenet bent alike: `preceding` keeps the bend — it moves
/// the mesh no more than the posed samples stand off the warped rest samples (a Bézier through
/// bent control points is not quite the bent curve) — while `projection` ignores the incoming
/// surface wherever the curvenet reaches and deforms from the drawn pose.
#[test]
fn preceding_keeps_what_came_before_and_projection_replaces_it() {
    let mesh = grid(20, Tess::Quads);
    let dd = diagonal(&mesh);
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    for radius in [1.0, 4.0] {
        let bend = wrap(radius);
        let incoming = moved(&mesh.points, &bend);
        let posed = pose(&cn, &bend);
        let out = layered(&d, &posed, &incoming, RestMode::Preceding);
        let kept = max_distance(&out, &incoming) / dd;
        let warped = d.warped_rest(&incoming).unwrap();
        let mismatch = d
            .posed_samples(&posed)
            .unwrap()
            .iter()
            .zip(&warped.positions)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max)
            / dd;
        let projected = max_distance(
            &layered(&d, &posed, &incoming, RestMode::Projection),
            &incoming,
        ) / dd;
        eprintln!(
            "bent by radius {radius}: preceding keeps it within {kept:.3e} D (posed samples \
             {mismatch:.3e} D off the warped ones); projection {projected:.3e} D from it"
        );
        assert!(
            kept <= 1.1 * mismatch + 1e-6,
            "{kept:e} D vs {mismatch:e} D"
        );
        assert!(projected > 5.0 * kept, "{projected:e} vs {kept:e} D");
    }
    let bend = wrap(1.0);
    let incoming = moved(&mesh.points, &bend);
    // Projection with the curvenet left as drawn is the identity from the drawn pose.
    let replaced = max_distance(
        &layered(&d, &cn.points, &incoming, RestMode::Projection),
        &mesh.points,
    ) / dd;
    // Preceding with the curvenet left flat pulls the bent surface back along the curves.
    let pulled = max_distance(
        &layered(&d, &cn.points, &incoming, RestMode::Preceding),
        &incoming,
    ) / dd;
    eprintln!("projection at the drawn pose {replaced:.3e} D from rest; preceding under a flat curvenet moves {pulled:.3e} D");
    assert!(replaced < 1e-6, "{replaced:e} D");
    assert!(pulled > 1e-2, "{pulled:e} D");
}

/// Components no curve reaches take the incoming positions in both modes.
#[test]
fn unreached_components_take_the_incoming_positions() {
    let grid_mesh = grid(10, Tess::Triangles);
    let mesh = with_separate_face(
        &grid_mesh,
        &[
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.5, 0.0, 0.0),
            Vec3::new(2.5, 0.5, 0.0),
        ],
    );
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let incoming = moved(&mesh.points, rigid());
    let n = grid_mesh.points.len();
    for mode in [RestMode::Projection, RestMode::Preceding] {
        let out = layered(&d, &cn.points, &incoming, mode);
        assert_eq!(&out[n..], &incoming[n..], "{mode:?}");
    }
}

#[test]
fn incoming_points_must_match_the_mesh() {
    let mesh = grid(6, Tess::Quads);
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let mut out = vec![Vec3::ZERO; mesh.points.len()];
    let err = d
        .deform_layered(&cn.points, &mesh.points[1..], RestMode::Preceding, &mut out)
        .unwrap_err();
    assert_eq!(err.stage(), "input");
    assert!(err.to_string().contains("incoming points"), "{err}");
}

/// With a reach, vertices beyond it keep their incoming positions exactly, those near the
/// curves still follow them, and the mesh in between stays in one piece.
#[test]
fn a_reach_pins_what_lies_beyond_it() {
    let mesh = grid(20, Tess::Quads);
    let dd = diagonal(&mesh);
    let cn = cross(0.3);
    let reach = 0.15;
    let d = ProfileDeformer::bind(
        &mesh,
        &cn,
        &DeformerOptions {
            reach: Reach::Distance(reach),
            ..DeformerOptions::default()
        },
    )
    .unwrap();
    let free = bind(&mesh, &cn);
    assert!(d.bind_report().pinned_vertices > mesh.points.len() / 4);
    let posed = pose(&cn, wrap(0.5));
    let samples = d.rest_samples().to_vec();
    let far = |p: Vec3| samples.iter().all(|s| s.distance(p.as_dvec3()) > reach);
    for (what, incoming) in [
        ("rest", mesh.points.clone()),
        ("moved", moved(&mesh.points, rigid())),
    ] {
        let out = layered(&d, &posed, &incoming, RestMode::Projection);
        let unlimited = layered(&free, &posed, &incoming, RestMode::Projection);
        let (mut pinned_moved, mut free_far_moved) = (0.0f64, 0.0f64);
        for (i, p) in mesh.points.iter().enumerate() {
            if far(*p) {
                pinned_moved = pinned_moved.max(f64::from(out[i].distance(incoming[i])));
                free_far_moved = free_far_moved.max(f64::from(unlimited[i].distance(incoming[i])));
            }
        }
        eprintln!(
            "{what}: beyond the reach, pinned vertices move {pinned_moved:e}, unlimited ones {:.3e} D",
            free_far_moved / dd
        );
        assert_eq!(pinned_moved, 0.0, "{what}");
        assert!(
            free_far_moved > 1e-2 * dd,
            "{what}: the reach is what holds them"
        );
    }
    // Near the curves the pose still reaches the mesh as it does without a reach, and the
    // mesh in between fades to the pinned region without tearing (no edge stretched far).
    let mut a = vec![Vec3::ZERO; mesh.points.len()];
    d.deform(&posed, &mut a).unwrap();
    let mut b = vec![Vec3::ZERO; mesh.points.len()];
    free.deform(&posed, &mut b).unwrap();
    let near = |p: Vec3| samples.iter().any(|s| s.distance(p.as_dvec3()) < 0.01);
    let (mut with_reach, mut without, mut near_count) = (0.0f64, 0.0f64, 0);
    for (i, p) in mesh.points.iter().enumerate() {
        if near(*p) {
            near_count += 1;
            with_reach = with_reach.max(f64::from(a[i].distance(*p)));
            without = without.max(f64::from(b[i].distance(*p)));
        }
    }
    let stretch = mesh
        .faces()
        .flat_map(|f| (0..f.len()).map(move |k| (f[k] as usize, f[(k + 1) % f.len()] as usize)))
        .map(|(u, v)| a[u].distance(a[v]) / mesh.points[u].distance(mesh.points[v]))
        .fold(0.0f32, f32::max);
    eprintln!(
        "reach: {near_count} vertices on the curves move {:.3e} D ({:.3e} D without a reach); \
         worst edge stretch {stretch:.2}",
        with_reach / dd,
        without / dd
    );
    assert!(
        near_count > 0 && with_reach > 0.5 * without,
        "{with_reach} vs {without}"
    );
    assert!(stretch < 2.0, "{stretch}");
    assert!(a.iter().all(|p| p.is_finite()));
}

/// A grid cut along a seam (the column x = 0.7 duplicated for the faces on its right, as glTF
/// exports split vertices along UV seams): the cross over it binds, is the identity at rest, and
/// the seam stays closed when posed.
#[test]
fn a_curvenet_across_a_seam_binds_and_keeps_it_closed() {
    let base = grid(20, Tess::Quads);
    let n = 20usize;
    let col = 14usize;
    let mut points = base.points.clone();
    let mut copy_of = std::collections::HashMap::new();
    for j in 0..=n {
        let v = j * (n + 1) + col;
        copy_of.insert(v as u32, points.len() as u32);
        points.push(base.points[v]);
    }
    let mut indices = Vec::new();
    for (f, face) in base.faces().enumerate() {
        let right = f % n >= col;
        indices.extend(face.iter().map(|&v| {
            let v = if right {
                *copy_of.get(&v).unwrap_or(&v)
            } else {
                v
            };
            v as i32
        }));
    }
    let counts: Vec<i32> = base.face_counts.iter().map(|&c| c as i32).collect();
    let mesh = PolyMesh::new(points, &counts, &indices).unwrap();
    let cn = cross(0.3);
    let d = bind(&mesh, &cn);
    let mut out = vec![Vec3::ZERO; mesh.points.len()];
    d.deform(&cn.points, &mut out).unwrap();
    let identity = max_distance(&out, &mesh.points) / diagonal(&mesh);
    d.deform(&pose(&cn, wrap(0.5)), &mut out).unwrap();
    let open = copy_of
        .iter()
        .map(|(&a, &b)| out[a as usize].distance(out[b as usize]))
        .fold(0.0f32, f32::max);
    eprintln!("seam: identity {identity:.3e} D, posed seam gap {open:e}");
    assert!(identity < 1e-6, "{identity:e} D");
    assert_eq!(open, 0.0);
    assert!(max_distance(&out, &mesh.points) > 1e-2 * diagonal(&mesh));
}

/// A ring on a long tube (a limb), layered on an incoming bend of the whole tube with the default
/// options: vertices beyond the derived reach — half the ring's extent, about 0.7 of its diameter,
/// along the tube — come out exactly as they came in, bit for bit, while the ring pulled out
/// reshapes the tube around it.
#[test]
fn the_derived_reach_keeps_a_ring_to_its_part_of_a_limb() {
    let mesh = cylinder(24, 60, 1.0, 12.0);
    let cn = tube_ring_and_line(0.3, 6.0, 5.9, 6.5);
    let d = ProfileDeformer::bind(&mesh, &cn, &DeformerOptions::default()).unwrap();
    let field = ReachField::new(&cn, Reach::Auto, f64::from(mesh.mean_edge_length()), 1.0).unwrap();
    let reach = field.max_radius();
    // The line shares the ring's knot: one part, in a 2 × 2 × 0.6 box.
    assert!(
        (reach - 0.5 * (8.0f64 + 0.36).sqrt()).abs() < 0.05,
        "reach {reach}"
    );
    assert!(d.bind_report().pinned_vertices > mesh.points.len() / 2);
    let bend = |p: DVec3| {
        let a = 0.04 * p.z;
        DVec3::new(
            p.x * a.cos() + p.z * a.sin(),
            p.y,
            -p.x * a.sin() + p.z * a.cos(),
        )
    };
    let incoming = moved(&mesh.points, bend);
    // The posed ring: the bend, then pushed out by 30 % where it crosses the line.
    let posed: Vec<Vec3> = cn
        .points
        .iter()
        .map(|p| {
            let q = p.as_dvec3();
            let out = DVec3::new(q.x, q.y, 0.0) * 1.3 + DVec3::Z * q.z;
            bend(out).as_vec3()
        })
        .collect();
    let out = layered(&d, &posed, &incoming, RestMode::Preceding);
    let samples = d.rest_samples().to_vec();
    let distance = |p: Vec3| {
        samples
            .iter()
            .map(|s| s.distance(p.as_dvec3()))
            .fold(f64::INFINITY, f64::min)
    };
    let (mut beyond, mut near_moved) = (0usize, 0.0f64);
    for (i, p) in mesh.points.iter().enumerate() {
        let r = distance(*p);
        if r > reach {
            beyond += 1;
            assert_eq!(
                out[i].to_array().map(f32::to_bits),
                incoming[i].to_array().map(f32::to_bits),
                "vertex {i}, {r:.3} from the curves (reach {reach:.3})"
            );
        } else if r < 0.1 {
            near_moved = near_moved.max(f64::from(out[i].distance(incoming[i])));
        }
    }
    eprintln!(
        "derived reach {reach:.3}: {beyond} of {} vertices beyond it exactly as they came in; \
         near the ring they move up to {near_moved:.3}",
        mesh.points.len()
    );
    assert!(beyond > mesh.points.len() / 2);
    assert!(near_moved > 0.2, "the ring reshapes the tube: {near_moved}");
}

/// A curvenet whose curves cover the whole mesh reaches all of it by default: nothing is pinned,
/// and its pose moves every vertex as the unlimited deformer does.
#[test]
fn a_curvenet_covering_the_mesh_deforms_all_of_it_by_default() {
    let mesh = grid(20, Tess::Quads);
    let cn = cross(0.45);
    let d = ProfileDeformer::bind(&mesh, &cn, &DeformerOptions::default()).unwrap();
    assert_eq!(d.bind_report().pinned_vertices, 0);
    let free = bind(&mesh, &cn);
    let posed = pose(&cn, wrap(0.5));
    let (a, b) = (
        layered(&d, &posed, &mesh.points, RestMode::Projection),
        layered(&free, &posed, &mesh.points, RestMode::Projection),
    );
    assert_eq!(a, b, "the default is the unlimited deformer here");
    assert!(max_distance(&a, &mesh.points) > 1e-2 * diagonal(&mesh));
}
