//! The benchmark's lattice curvenet binds on the 200k-vertex cylinder of `bench_profile -- 200k`.
//! One of its samples lies on an edge a hair farther than the snapping tolerance from a vertex in
//! space but nearer in its face's plane; the cut's walk took the chord from it as passing that
//! vertex and went on past its target (`TraceLost`) until a vertex that close to a chord's end
//! stopped counting as passed.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

#[path = "../examples/common/lattice.rs"]
mod lattice;

use curvenet_profile::deformer::{DeformerOptions, ProfileDeformer, Reach};
use glam::Vec3;

#[test]
fn the_lattice_binds_on_a_200k_cylinder_and_keeps_its_rest_pose() {
    let mesh = lattice::cylinder(580, 345);
    let cn = lattice::lattice(&lattice::HEIGHTS, 6);
    let options = DeformerOptions {
        reach: Reach::Unlimited,
        ..DeformerOptions::default()
    };
    let deformer = ProfileDeformer::bind(&mesh, &cn, &options).unwrap();
    // The curvenet posed as drawn: every vertex stays where it is.
    let mut out = vec![Vec3::ZERO; deformer.num_vertices()];
    deformer.deform(&cn.points, &mut out).unwrap();
    let worst = mesh
        .points
        .iter()
        .zip(&out)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5, "the rest pose moved a vertex by {worst}");
}
