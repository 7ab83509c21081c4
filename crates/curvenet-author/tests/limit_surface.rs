//! Drawing on a coarse cube cage: with `catmullClark` the knots land on the rounded limit
//! surface the renderer shows; with `none` they stay on the cage's faces. In a build without
//! OpenSubdiv the catmullClark case falls back to the cage, with a warning.

// The helper below is test code too; clippy.toml only exempts `#[test]` functions.
#![allow(clippy::unwrap_used)]
use curvenet_author::{BoundCurvenet, Options};
use curvenet_geom::glam::Vec3;
use curvenet_model::Basis;
use curvenet_subdiv::{authoring_surface, Scheme, SubdivMesh, OPENSUBDIV};
use curvenet_testkit::cube;

fn knots_after_drawing(scheme: Scheme) -> (Vec<Vec3>, Option<String>) {
    let m = SubdivMesh {
        mesh: cube(1),
        scheme,
        ..SubdivMesh::default()
    };
    let (surface, warning) = authoring_surface(&m).unwrap();
    let mut net = BoundCurvenet::new(Basis::Bezier, vec![]).unwrap();
    // A stroke across the +z face, from near one corner to near the opposite one.
    let strokes = [(Vec3::new(-0.8, -0.8, 1.05), Vec3::new(0.8, 0.8, 1.05))];
    net.draw(&surface, &strokes, &Options::default()).unwrap();
    let c = net.curvenet();
    let knots = c.splines[0]
        .iter()
        .step_by(3)
        .map(|&i| c.points[i as usize])
        .collect();
    (knots, warning)
}

#[test]
fn catmull_clark_knots_sit_on_the_limit_surface_and_none_on_the_cage() {
    let (cage, warning) = knots_after_drawing(Scheme::None);
    assert!(warning.is_none());
    for k in &cage {
        assert!((k.z - 1.0).abs() < 1e-5, "{k} is not on the cage's +z face");
    }
    let (smooth, warning) = knots_after_drawing(Scheme::CatmullClark);
    if !OPENSUBDIV {
        assert!(warning.unwrap().contains("no OpenSubdiv"));
        assert_eq!(smooth, cage);
        return;
    }
    assert!(warning.is_none());
    // The cube's Catmull-Clark limit surface is rounded: near the corners it falls well inside
    // the cage (the limit of a cube corner is at 5/9 of it) and at the face centre it stays
    // below the face (z = 0.75 ... 0.85 for this cage).
    let limit = curvenet_subdiv::LimitSurface::new(
        &SubdivMesh {
            mesh: cube(1),
            ..SubdivMesh::default()
        },
        &Default::default(),
    )
    .unwrap();
    for k in &smooth {
        assert!(k.z < 0.95, "{k} sits on the cage");
        assert!(
            limit.closest(*k).unwrap().distance < 1e-5,
            "{k} is off the limit surface"
        );
    }
}
