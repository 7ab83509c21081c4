//! Resolution independence of the profile deformer (paper Fig. 8) over tessellations of one
//! curved surface, one of them a Catmull-Clark refinement by OpenSubdiv: the rig names no
//! vertex, so one curvenet and one pose must give the same deformed surface on all of them.
//! In a build without OpenSubdiv (no `curvenet-subdiv/opensubdiv` feature) the refinement is
//! skipped, saying so, and the other three tessellations are still compared.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_geom::{PolyMesh, Surface};
use curvenet_model::{Basis, Curvenet};
use curvenet_profile::deformer::{DeformerOptions, ProfileDeformer, Reach};
use curvenet_subdiv::{refine_uniform, Scheme, SubdivError, SubdivMesh};
use glam::{DVec3, Vec3};

/// Radius of the cylinder the patch lies on.
const R: f64 = 1.5;
/// Parameters (s along the curved direction, t along the axis) of the curvenet's centre knot,
/// off every grid line of the tessellations below.
const S0: f64 = 0.5023;
const T0: f64 = 0.5031;
const ARM: f64 = 0.3;

/// The point of the cylinder patch at parameters (s, t) ∈ [0, 1]².
fn at(s: f64, t: f64) -> DVec3 {
    let a = (s - 0.5) / R;
    DVec3::new(R * a.sin(), t, R * (1.0 - a.cos()))
}

/// An n × n grid of the patch: quads, or each quad split into two triangles.
fn patch(n: usize, triangles: bool) -> PolyMesh {
    let mut points = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            points.push(at(i as f64 / n as f64, j as f64 / n as f64).as_vec3());
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as i32;
    let (mut counts, mut indices) = (Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            if triangles {
                counts.extend([3, 3]);
                indices.extend([q[0], q[1], q[2], q[0], q[2], q[3]]);
            } else {
                counts.push(4);
                indices.extend(q);
            }
        }
    }
    PolyMesh::new(points, &counts, &indices).unwrap()
}

/// A cross on the patch: two straight arms along the axis and two circular arcs around it
/// (Bézier arcs, handle ratio 4/3 tan(θ/4)), meeting at the centre knot.
fn cross() -> Curvenet {
    let mut cn = Curvenet::new(Basis::Bezier);
    cn.points.push(at(S0, T0).as_vec3());
    for sign in [1.0, -1.0] {
        let end = at(S0, T0 + sign * ARM);
        let base = cn.points.len() as u32;
        let c = at(S0, T0);
        cn.points
            .extend([c.lerp(end, 1.0 / 3.0), c.lerp(end, 2.0 / 3.0), end].map(|p| p.as_vec3()));
        cn.splines.push([0, base, base + 1, base + 2]);
    }
    let theta = ARM / R;
    let k = 4.0 / 3.0 * (theta / 4.0).tan() * R;
    for sign in [1.0, -1.0] {
        let a0 = (S0 - 0.5) / R;
        let a1 = a0 + sign * theta;
        let tangent = |a: f64| DVec3::new(a.cos(), 0.0, a.sin()) * sign;
        let (p0, p1) = (at(S0, T0), at(S0 + sign * ARM, T0));
        let base = cn.points.len() as u32;
        cn.points
            .extend([p0 + tangent(a0) * k, p1 - tangent(a1) * k, p1].map(|p| p.as_vec3()));
        cn.splines.push([0, base, base + 1, base + 2]);
    }
    cn
}

/// The pose: the half t > T0 bends up around a cylinder of radius `r` across the axis.
fn bend(r: f64) -> impl Fn(DVec3) -> DVec3 {
    move |p| {
        if p.y <= T0 {
            return p;
        }
        let a = (p.y - T0) / r;
        DVec3::new(p.x, T0 + r * a.sin(), p.z + r * (1.0 - a.cos()))
    }
}

/// The largest distance from a vertex of `a` whose rest position lies in the region the
/// curvenet spans to the surface `b`.
fn one_way(a: &PolyMesh, rest: &PolyMesh, b: &PolyMesh) -> f64 {
    let s = Surface::new(b).unwrap();
    a.points
        .iter()
        .zip(&rest.points)
        .filter(|(_, r)| {
            let s_of = 0.5 + R * (f64::from(r.x) / R).asin();
            (s_of - S0).abs() <= ARM && (f64::from(r.y) - T0).abs() <= ARM
        })
        .map(|(p, _)| f64::from(s.closest(*p).unwrap().distance))
        .fold(0.0, f64::max)
}

#[test]
fn one_rig_on_four_tessellations_including_a_catmull_clark_level() {
    let cage = patch(16, false);
    let mut tessellations = vec![
        ("quads 16", cage.clone()),
        ("triangles 16", patch(16, true)),
    ];
    let refined = refine_uniform(
        &SubdivMesh {
            mesh: cage.clone(),
            scheme: Scheme::CatmullClark,
            ..SubdivMesh::default()
        },
        1,
    );
    let name = "Catmull-Clark level 1 of quads 16";
    match refined {
        Ok((refined, _)) => tessellations.push((name, refined.mesh)),
        Err(SubdivError::NotBuilt) => eprintln!(
            "skipped: {name} (built without OpenSubdiv; run with --features curvenet-subdiv/opensubdiv)"
        ),
        Err(e) => panic!("{name}: {e}"),
    }
    tessellations.push(("quads 64", patch(64, false)));
    let cn = cross();
    let motion = bend(0.6);
    let posed: Vec<Vec3> = cn
        .points
        .iter()
        .map(|p| motion(p.as_dvec3()).as_vec3())
        .collect();
    let d = f64::from(cage.bounds().diagonal());
    let deformed: Vec<PolyMesh> = tessellations
        .iter()
        .map(|(name, mesh)| {
            // The bend moves the whole patch: the method's own behaviour, with no reach limit.
            let options = DeformerOptions {
                reach: Reach::Unlimited,
                ..DeformerOptions::default()
            };
            let deformer = ProfileDeformer::bind(mesh, &cn, &options)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut out = vec![Vec3::ZERO; mesh.points.len()];
            deformer.deform(&posed, &mut out).unwrap();
            PolyMesh {
                points: out,
                ..mesh.clone()
            }
        })
        .collect();
    // The pose does something: the bent half leaves its rest place.
    let moved = deformed[0]
        .points
        .iter()
        .zip(&cage.points)
        .map(|(p, q)| f64::from(p.distance(*q)))
        .fold(0.0, f64::max);
    assert!(moved > 0.05 * d, "{moved}");
    for i in 0..deformed.len() {
        for j in i + 1..deformed.len() {
            let (ra, rb) = (&tessellations[i].1, &tessellations[j].1);
            let gap = one_way(&deformed[i], ra, &deformed[j]).max(one_way(
                &deformed[j],
                rb,
                &deformed[i],
            )) / d;
            let (na, nb) = (tessellations[i].0, tessellations[j].0);
            eprintln!("{na} vs {nb}: {gap:.3e} D over the curvenet's region");
            assert!(gap < 1e-2, "{na} vs {nb}: {gap:e} D");
        }
    }
}
