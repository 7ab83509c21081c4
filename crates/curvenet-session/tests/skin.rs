//! Binding by the skin on the example arm: knots drawn on a skinned mesh start bound by the skin
//! under them, so under `preceding` they stay on the skinned surface at every frame, and where
//! the curves agree with the skin the curvenet adds (almost) nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_eval::{Deformed, Evaluator};
use curvenet_geom::{PolyMesh, Surface};
use curvenet_model::Basis;
use curvenet_session::{Op, OpDetail, Session};
use glam::Vec3;
use std::path::Path;

const NET: &str = "/Arm/SkinNet";

fn arm_copy() -> tempfile::TempDir {
    curvenet_testkit::example_copy("arm")
}

/// A ring of `n` strokes around the arm (radius 0.25 about the x axis) at `x`.
fn ring(x: f32, n: usize) -> Vec<(Vec3, Vec3)> {
    let at = |i: usize| {
        let a = std::f32::consts::TAU * (i as f32 + 0.3) / n as f32;
        Vec3::new(x, 0.25 * a.cos(), 0.25 * a.sin())
    };
    (0..n).map(|i| (at(i), at((i + 1) % n))).collect()
}

/// The session with a `preceding` profile curvenet drawn as a ring at `x`, and what the draw
/// reported. The example's own elbow curvenet is switched off, so the new one layers on
/// skinning alone.
fn drawn_ring(dir: &Path, x: f32) -> (Session, OpDetail) {
    let shot = dir.join("shot.usda");
    let mut s = Session::open(&shot, Some(&dir.join("rig.usda"))).unwrap();
    s.apply(&Op::Set {
        curvenet: "/Arm/ElbowNet".into(),
        values: vec![(
            curvenet_model::Param::Envelope,
            curvenet_model::ParamValue::Float(0.0),
        )],
    })
    .unwrap();
    s.apply(&Op::Create {
        curvenet: NET.into(),
        mesh: "/Arm/Mesh".into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: Some("preceding".into()),
    })
    .unwrap();
    let out = s
        .apply(&Op::Draw {
            curvenet: NET.into(),
            strokes: ring(x, 6),
            options: Default::default(),
        })
        .unwrap();
    (s, out.detail)
}

/// World-space points of `prim` as `frame` deformed them.
fn world(e: &mut Evaluator, prim: &str, time: f64, points: &[Vec3]) -> Vec<Vec3> {
    let xf = e.reader().local_to_world(prim, time).unwrap();
    points
        .iter()
        .map(|p| xf.transform_point3(p.as_dvec3()).as_vec3())
        .collect()
}

/// The largest distance of the curvenet's knots from the skinned mesh, and the largest move the
/// curvenet makes to the mesh, over the stage's frames; both relative to the mesh's diagonal.
fn knot_gap_and_effect(shot: &Path, pending: &[(std::path::PathBuf, String)]) -> (f64, f64) {
    let mut e = Evaluator::open_with_overrides(shot, pending).unwrap();
    let c = e
        .scene()
        .curvenets
        .iter()
        .position(|c| c.path == NET)
        .unwrap();
    let m = e
        .scene()
        .meshes
        .iter()
        .position(|m| m.path == "/Arm/Mesh")
        .unwrap();
    let mesh = e.scene().meshes[m].mesh.clone();
    let knots = e.scene().curvenets[c].curvenet.knots();
    let d = f64::from(mesh.bounds().diagonal());
    let (mut gap, mut effect) = (0.0f64, 0.0f64);
    for t in [1.0, 12.0, 24.0, 36.0, 48.0] {
        let frame = e.evaluate(t).unwrap();
        let posed = frame
            .prims
            .iter()
            .find(|(p, _, _)| *p == Deformed::Curvenet(c))
            .map(|(_, p, _)| p.clone())
            .unwrap();
        let posed = world(&mut e, NET, t, &posed);
        let skinned = e.evaluate_skinning(t).unwrap().swap_remove(m).1;
        let skinned = world(&mut e, "/Arm/Mesh", t, &skinned);
        let surface = Surface::new(&PolyMesh {
            points: skinned,
            ..mesh.clone()
        })
        .unwrap();
        for &k in &knots {
            let hit = surface.closest(posed[k as usize]).unwrap();
            gap = gap.max(f64::from(hit.distance));
        }
        for fx in e.curvenet_effects(t).unwrap() {
            if fx.curvenet == c {
                let most = fx
                    .before
                    .iter()
                    .zip(&fx.after)
                    .map(|(a, b)| f64::from(a.distance(*b)))
                    .fold(0.0, f64::max);
                effect = effect.max(most);
            }
        }
    }
    (gap / d, effect / d)
}

#[test]
fn knots_drawn_on_the_skin_follow_it_and_add_nothing_where_it_agrees() {
    let dir = arm_copy();
    let shot = dir.path().join("shot.usda");
    // Across the elbow, where skinning blends the two joints.
    let (mut s, detail) = drawn_ring(dir.path(), 1.5);
    let OpDetail::Drawn { skin_bound, .. } = &detail else {
        panic!("{detail:?}")
    };
    assert_eq!(
        skin_bound.len(),
        6,
        "every new knot starts bound by the skin"
    );
    let loaded = s.load(NET).unwrap();
    for &k in skin_bound {
        let inf = loaded.net.influences().of_point(k);
        assert!(
            inf.len() == 2,
            "knot {k} blends the elbow's two joints: {inf:?}"
        );
        assert!((inf.iter().map(|(_, w)| w).sum::<f32>() - 1.0).abs() < 1e-6);
        // Its handles turn with it.
        for (spline, end) in loaded.net.splines_at(k).unwrap() {
            let h = loaded.net.handle_of(spline, end).unwrap();
            assert_eq!(loaded.net.influences().of_point(h), inf);
        }
    }
    let (gap, effect) = knot_gap_and_effect(&shot, &s.pending_layers().unwrap());
    eprintln!(
        "elbow, bound by the skin: knots within {gap:.2e} D of the skinned arm, the curvenet \
         rounds it by up to {effect:.2e} D"
    );
    assert!(gap < 1e-3, "knots leave the skinned surface by {gap:.2e} D");
    // Bound rigidly to the upper arm instead, the ring leaves the skin and drags it along.
    let joint = loaded.net.influences().joints[0].clone();
    s.apply(&Op::Bind {
        curvenet: NET.into(),
        knots: skin_bound.clone(),
        joints: vec![(joint, 1.0)],
    })
    .unwrap();
    let (rigid_gap, rigid_effect) = knot_gap_and_effect(&shot, &s.pending_layers().unwrap());
    eprintln!("elbow, bound rigidly: knots within {rigid_gap:.2e} D, the curvenet moves the arm {rigid_effect:.2e} D");
    assert!(rigid_gap > 100.0 * gap.max(1e-6), "{rigid_gap:.2e}");
    assert!(
        effect < 0.1 * rigid_effect,
        "{effect:.2e} against {rigid_effect:.2e}"
    );

    // On the forearm the skin is rigid and the curves agree with it: the curvenet adds nothing.
    let dir = arm_copy();
    let (s, _) = drawn_ring(dir.path(), 2.4);
    let (gap, effect) =
        knot_gap_and_effect(&dir.path().join("shot.usda"), &s.pending_layers().unwrap());
    eprintln!("forearm, bound by the skin: knots within {gap:.2e} D, the curvenet moves the arm {effect:.2e} D");
    assert!(gap < 1e-3 && effect < 1e-4, "{gap:.2e} {effect:.2e}");
}

#[test]
fn bind_skin_rebinds_chosen_knots_and_refuses_a_mesh_without_skin() {
    let dir = arm_copy();
    let (mut s, detail) = drawn_ring(dir.path(), 1.0);
    let OpDetail::Drawn { skin_bound, .. } = detail else {
        panic!()
    };
    s.apply(&Op::Unbind {
        curvenet: NET.into(),
        knots: skin_bound.clone(),
        joints: vec![],
    })
    .unwrap();
    let out = s
        .apply(&Op::BindSkin {
            curvenet: NET.into(),
            knots: vec![skin_bound[0]],
        })
        .unwrap();
    let OpDetail::SkinBound { knots } = &out.detail else {
        panic!("{out:?}")
    };
    assert_eq!(knots.len(), 1);
    let joints = s.load(NET).unwrap().net.influences().joints.clone();
    assert!(!knots[0].1.is_empty());
    assert!(knots[0]
        .1
        .iter()
        .all(|(j, w)| joints.contains(j) && *w > 0.0));
    assert!((knots[0].1.iter().map(|(_, w)| w).sum::<f32>() - 1.0).abs() < 1e-6);
    let json = out.to_json();
    assert_eq!(json["boundFromSkin"], serde_json::json!([skin_bound[0]]));
    // Every knot, when none is named.
    let out = s
        .apply(&Op::BindSkin {
            curvenet: NET.into(),
            knots: vec![],
        })
        .unwrap();
    let OpDetail::SkinBound { knots } = &out.detail else {
        panic!()
    };
    assert_eq!(knots.len(), 6);
    // A mesh nobody skins has nothing to bind by.
    let unskinned = dir.path().join("unskinned.usda");
    std::fs::write(
        &unskinned,
        "#usda 1.0\ndef Xform \"Prop\"\n{\n    def Mesh \"Mesh\"\n    {\n        int[] faceVertexCounts = [4]\n        int[] faceVertexIndices = [0, 1, 2, 3]\n        point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]\n        uniform token subdivisionScheme = \"none\"\n    }\n}\n",
    )
    .unwrap();
    let mut s = Session::open(&unskinned, Some(&dir.path().join("prop_rig.usda"))).unwrap();
    s.apply(&Op::Create {
        curvenet: "/Prop/Net".into(),
        mesh: "/Prop/Mesh".into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: None,
    })
    .unwrap();
    let drawn = s
        .apply(&Op::Draw {
            curvenet: "/Prop/Net".into(),
            strokes: vec![(Vec3::new(0.2, 0.5, 0.0), Vec3::new(0.8, 0.5, 0.0))],
            options: Default::default(),
        })
        .unwrap();
    let OpDetail::Drawn { skin_bound, .. } = &drawn.detail else {
        panic!()
    };
    assert!(
        skin_bound.is_empty(),
        "nothing to bind by: the knots stay unbound"
    );
    let e = s
        .apply(&Op::BindSkin {
            curvenet: "/Prop/Net".into(),
            knots: vec![],
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("/Prop/Net") && e.contains("no skin"), "{e}");
}
