//! The benchmark's cylinder and lattice curvenet, shared by `bench_profile` and the test that
//! binds it at 200k vertices (tests/lattice.rs).

use curvenet_geom::mesh::PolyMesh;
use curvenet_model::{Basis, Curvenet};
use curvenet_testkit::Tube;
use glam::Vec3;
use std::f64::consts::TAU;

pub const HEIGHT: f64 = 4.0;

/// Ring heights of the benchmark curvenet.
pub const HEIGHTS: [f64; 5] = [0.433, 1.251, 2.069, 2.887, 3.705];

/// A closed cylinder about z from 0 to HEIGHT: quads around, triangle fans for the caps (one
/// n-gon each would couple every cap vertex with every other in K).
pub fn cylinder(around: usize, rings: usize) -> PolyMesh {
    Tube::new_f64(around as u32, rings as u32)
        .span(0.0, HEIGHT)
        .capped()
}

fn on_cylinder(angle: f64, z: f64) -> Vec3 {
    Vec3::new(angle.cos() as f32, angle.sin() as f32, z as f32)
}

/// Rings at `heights` crossed by `lines` axial lines (none for isolated rings), sharing a knot
/// at every crossing. Angles and heights are offset from the mesh's vertex grid by irrational
/// fractions so no sample lands on an edge.
pub fn lattice(heights: &[f64], lines: usize) -> Curvenet {
    let mut cn = Curvenet::new(Basis::Bezier);
    let phase = 0.1234 * TAU;
    // Arcs per ring: one per line gap, or four quarter arcs for an isolated ring.
    let arcs = lines.max(4);
    let step = TAU / arcs as f64;
    let k = 4.0 / 3.0 * (step / 4.0).tan();
    let mut knot = vec![vec![0u32; arcs]; heights.len()];
    for (r, &z) in heights.iter().enumerate() {
        for (a, slot) in knot[r].iter_mut().enumerate() {
            *slot = cn.points.len() as u32;
            cn.points.push(on_cylinder(phase + step * a as f64, z));
        }
    }
    let push = |cn: &mut Curvenet, a: u32, ha: Vec3, hb: Vec3, b: u32| {
        let i = cn.points.len() as u32;
        cn.points.extend([ha, hb]);
        cn.splines.push([a, i, i + 1, b]);
    };
    for (r, &z) in heights.iter().enumerate() {
        for a in 0..arcs {
            let (a0, a1) = (phase + step * a as f64, phase + step * (a + 1) as f64);
            let tangent = |t: f64| Vec3::new(-t.sin() as f32, t.cos() as f32, 0.0);
            let (p0, p1) = (on_cylinder(a0, z), on_cylinder(a1, z));
            let (i0, i1) = (knot[r][a], knot[r][(a + 1) % arcs]);
            push(
                &mut cn,
                i0,
                p0 + tangent(a0) * k as f32,
                p1 - tangent(a1) * k as f32,
                i1,
            );
        }
    }
    if lines > 0 {
        for pair in knot.windows(2) {
            for (&k0, &k1) in pair[0].iter().zip(&pair[1]) {
                let (p0, p1) = (cn.points[k0 as usize], cn.points[k1 as usize]);
                push(
                    &mut cn,
                    k0,
                    p0.lerp(p1, 1.0 / 3.0),
                    p0.lerp(p1, 2.0 / 3.0),
                    k1,
                );
            }
        }
    }
    cn
}
