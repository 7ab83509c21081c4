//! `check` on rigs a user makes on the example arm: a ring drawn at the wrist with the defaults
//! (knots bound by the skin, the derived reach) is clean; the same ring with its reach lifted and
//! its knots bound rigidly to the shoulder moves the whole arm, and check says so, naming the
//! curvenet and the setting; unbound knots on a skinned mesh are named too.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_check::check_with_overrides;
use curvenet_model::{Basis, Param, ParamValue};
use curvenet_session::{Op, OpDetail, Session};
use glam::Vec3;

const NET: &str = "/Arm/WristNet";

fn arm_copy() -> tempfile::TempDir {
    curvenet_testkit::example_copy("arm")
}

fn findings(s: &Session) -> Vec<(String, Option<String>, Option<String>, String)> {
    let report = check_with_overrides(s.stage_path(), &s.pending_layers().unwrap()).unwrap();
    report
        .findings
        .into_iter()
        .map(|f| (f.code.to_string(), f.prim, f.property, f.message))
        .collect()
}

#[test]
fn check_names_a_curvenet_that_reaches_too_far_and_knots_bound_to_nothing() {
    let dir = arm_copy();
    let shot = dir.path().join("shot.usda");
    let mut s = Session::open(&shot, Some(&dir.path().join("rig.usda"))).unwrap();
    s.apply(&Op::Create {
        curvenet: NET.into(),
        mesh: "/Arm/Mesh".into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: Some("preceding".into()),
    })
    .unwrap();
    let at = |i: usize| {
        let a = std::f32::consts::TAU * (i as f32 + 0.3) / 6.0;
        Vec3::new(2.7, 0.25 * a.cos(), 0.25 * a.sin())
    };
    let out = s
        .apply(&Op::Draw {
            curvenet: NET.into(),
            strokes: (0..6).map(|i| (at(i), at((i + 1) % 6))).collect(),
            options: Default::default(),
        })
        .unwrap();
    let OpDetail::Drawn { skin_bound, .. } = out.detail else {
        panic!()
    };
    let clean = findings(&s);
    assert!(clean.is_empty(), "the defaults are clean: {clean:?}");

    s.apply(&Op::Set {
        curvenet: NET.into(),
        values: vec![(
            Param::ProfileDropoffDistance,
            ParamValue::Float(f32::INFINITY),
        )],
    })
    .unwrap();
    s.apply(&Op::Bind {
        curvenet: NET.into(),
        knots: skin_bound.clone(),
        joints: vec![("shoulder".into(), 1.0)],
    })
    .unwrap();
    let warned = findings(&s);
    let far: Vec<_> = warned.iter().filter(|f| f.0 == "reaches-too-far").collect();
    assert_eq!(far.len(), 1, "{warned:?}");
    let (_, prim, property, message) = far[0];
    assert_eq!(prim.as_deref(), Some(NET));
    assert_eq!(
        property.as_deref(),
        Some("curvenet:profile:dropoffDistance")
    );
    assert!(
        message.contains("% of /Arm/Mesh's points") && message.contains("largest move"),
        "{message}"
    );
    // The same rig with the derived reach back: what lies beyond it cannot move, nothing to say.
    s.apply(&Op::Set {
        curvenet: NET.into(),
        values: vec![(Param::ProfileDropoffDistance, ParamValue::Float(0.0))],
    })
    .unwrap();
    let held = findings(&s);
    assert!(!held.iter().any(|f| f.0 == "reaches-too-far"), "{held:?}");

    s.apply(&Op::Unbind {
        curvenet: NET.into(),
        knots: skin_bound[..2].to_vec(),
        joints: vec![],
    })
    .unwrap();
    let unbound = findings(&s);
    let f: Vec<_> = unbound.iter().filter(|f| f.0 == "unbound-knots").collect();
    assert_eq!(f.len(), 1, "{unbound:?}");
    assert!(
        f[0].3.starts_with("2 of 6 knots are bound to nothing"),
        "{}",
        f[0].3
    );
    assert!(f[0].3.contains("--from-skin"), "{}", f[0].3);
}
