//! A session on a copy of the example arm: an operation changes the edit layer and nothing else,
//! and until it is saved (a dry run) nothing on disk changes at all.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_eval::{Deformed, Evaluator};
use curvenet_model::Basis;
use curvenet_session::{Op, Session};
use curvenet_usd::StageReader;
use glam::{DVec3, Vec3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn arm_copy() -> tempfile::TempDir {
    curvenet_testkit::example_copy("arm")
}

/// Every file in `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect()
}

fn changed(before: &BTreeMap<PathBuf, Vec<u8>>, after: &BTreeMap<PathBuf, Vec<u8>>) -> Vec<String> {
    let mut names: Vec<String> = after
        .iter()
        .filter(|(p, b)| before.get(*p) != Some(*b))
        .chain(before.iter().filter(|(p, _)| !after.contains_key(*p)))
        .map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Slides knot 0 of the elbow ring a little and stores it in the session's edit layer.
fn slide(session: &mut Session) {
    let mut loaded = session.load("/Arm/ElbowNet").unwrap();
    let offset = loaded.vector_to_local(Vec3::new(0.05, 0.0, 0.0));
    let surface = loaded.surface.clone();
    loaded.net.slide_knot(&surface, 0, offset).unwrap();
    session.store(&loaded).unwrap();
}

#[test]
fn an_edit_writes_only_the_edit_layer() {
    let dir = arm_copy();
    let (shot, rig) = (dir.path().join("shot.usda"), dir.path().join("rig.usda"));
    let before = snapshot(dir.path());
    let mut session = Session::open(&shot, Some(&rig)).unwrap();
    slide(&mut session);
    // Not saved (what --dry-run does): a diff of the layer, and nothing on disk changed.
    let pending = session.pending_diff().unwrap();
    assert!(pending.contains("points"), "{pending}");
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        Vec::<String>::new()
    );

    let written = session.save().unwrap();
    assert_eq!(written, vec![rig.clone()]);
    assert_eq!(changed(&before, &snapshot(dir.path())), ["rig.usda"]);
    // The edit composes: the knot moved on the stage.
    let old = Session::open(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm/shot.usda"),
        None,
    )
    .unwrap()
    .scene()
    .curvenets[0]
        .curvenet
        .points[0];
    let new = Session::open(&shot, None).unwrap().scene().curvenets[0]
        .curvenet
        .points[0];
    assert!(old.distance(new) > 0.01, "{old} → {new}");
}

#[test]
fn a_new_layer_is_sublayered_into_the_root_on_save_only() {
    let dir = arm_copy();
    let shot = dir.path().join("shot.usda");
    let layer = dir.path().join("rig_fix.usda");
    let before = snapshot(dir.path());
    let mut session = Session::open(&shot, Some(&layer)).unwrap();
    slide(&mut session);
    assert!(!session.pending_diff().unwrap().is_empty());
    drop(session);
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        Vec::<String>::new()
    );

    let mut session = Session::open(&shot, Some(&layer)).unwrap();
    slide(&mut session);
    let written = session.save().unwrap();
    assert_eq!(written, vec![layer.clone(), shot.clone()]);
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        ["rig_fix.usda", "shot.usda"]
    );
    let root = std::fs::read_to_string(&shot).unwrap();
    assert!(root.contains("rig_fix.usda"), "{root}");
}

fn slide_op(by: Vec3) -> Op {
    Op::Slide {
        curvenet: "/Arm/ElbowNet".into(),
        knot: 0,
        by,
    }
}

#[test]
fn the_session_sees_its_own_edits() {
    let dir = arm_copy();
    let (shot, rig) = (dir.path().join("shot.usda"), dir.path().join("rig.usda"));
    let mut session = Session::open(&shot, Some(&rig)).unwrap();
    let start = session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0];
    let out = session.apply(&slide_op(Vec3::new(0.05, 0.0, 0.0))).unwrap();
    let j = out.to_json();
    assert_eq!(j["knot"], 0);
    assert_eq!(j["knots"], 12);
    assert!(j["position"].is_array() && j["splines"].is_number(), "{j}");
    let once = session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0];
    assert!(start.distance(once) > 0.01, "{start} → {once}");
    // A second operation continues from the first, as a second CLI call on the saved layer would.
    session.apply(&slide_op(Vec3::new(0.05, 0.0, 0.0))).unwrap();
    let twice = session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0];
    assert!(once.distance(twice) > 0.01, "{once} → {twice}");
    assert!(session.edited().contains_key("/Arm/ElbowNet"));

    // A refused operation changes neither the layer nor what the session holds.
    let text = session.layer_text().unwrap();
    let refused = Op::Merge {
        curvenet: "/Arm/ElbowNet".into(),
        knots: vec![0, 12],
    };
    let e = session.apply(&refused).unwrap_err().to_string();
    assert!(e.contains("merging would collapse spline"), "{e}");
    assert_eq!(session.layer_text().unwrap(), text);
    assert_eq!(
        session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0],
        twice
    );

    // Created, then deleted: gone for this session, and creatable again.
    let create = Op::Create {
        curvenet: "/Arm/Net2".into(),
        mesh: "/Arm/Mesh".into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: None,
    };
    session.apply(&create).unwrap();
    let again = session.apply(&create).unwrap_err().to_string();
    assert!(again.contains("a curvenet already exists there"), "{again}");
    session
        .apply(&Op::Delete {
            curvenet: "/Arm/Net2".into(),
        })
        .unwrap();
    assert!(session.is_deleted("/Arm/Net2"));
    let gone = session.load("/Arm/Net2").err().unwrap().to_string();
    assert!(gone.contains("deleted in this session"), "{gone}");
    session.apply(&create).unwrap();
    assert!(session.load("/Arm/Net2").is_ok());
}

#[test]
fn the_pending_layers_compose_as_the_saved_stage_would() {
    let dir = arm_copy();
    let shot = dir.path().join("shot.usda");
    // A new layer, so the pending state includes the root with it sublayered.
    let layer = dir.path().join("rig_fix.usda");
    let before = snapshot(dir.path());
    let mut session = Session::open(&shot, Some(&layer)).unwrap();
    session.apply(&slide_op(Vec3::new(0.1, 0.0, 0.0))).unwrap();
    let pending = session.pending_layers().unwrap();
    assert_eq!(pending.len(), 2, "the edit layer and the root");
    let point = |reader: &mut StageReader| {
        let scene = reader.read_scene().unwrap();
        let net = scene
            .curvenets
            .iter()
            .find(|c| c.path == "/Arm/ElbowNet")
            .unwrap();
        net.curvenet.points[0]
    };
    let previewed = point(&mut StageReader::open_with_overrides(&shot, &pending).unwrap());
    let edited = session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0];
    assert_eq!(previewed, edited);
    assert_ne!(previewed, point(&mut StageReader::open(&shot).unwrap()));
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        Vec::<String>::new()
    );
    session.save().unwrap();
    assert_eq!(point(&mut StageReader::open(&shot).unwrap()), previewed);
}

fn adjust(knot: u32, time: f64, translate: Option<DVec3>) -> Op {
    Op::Adjust {
        curvenet: "/Arm/ElbowNet".into(),
        knot,
        time,
        translate,
        rotate: None,
        scale: None,
    }
}

/// The world position of point `i` of the elbow ring, as the evaluator poses it at `time` on
/// the stage with `pending` layers.
fn posed_knot(shot: &Path, pending: &[(PathBuf, String)], i: usize, time: f64) -> DVec3 {
    let mut e = Evaluator::open_with_overrides(shot, pending).unwrap();
    let c = e
        .scene()
        .curvenets
        .iter()
        .position(|c| c.path == "/Arm/ElbowNet")
        .unwrap();
    let frame = e.evaluate(time).unwrap();
    let points = frame
        .prims
        .iter()
        .find(|(d, _, _)| *d == Deformed::Curvenet(c))
        .map(|(_, p, _)| p[i])
        .unwrap();
    let to_world = e.reader().local_to_world("/Arm/ElbowNet", time).unwrap();
    to_world.transform_point3(points.as_dvec3())
}

#[test]
fn an_adjust_writes_only_the_animation_layer_and_a_world_drag_moves_the_knot_by_it() {
    let dir = arm_copy();
    let shot = dir.path().join("shot.usda");
    let anim = dir.path().join("anim_shot.usda");
    let before = snapshot(dir.path());
    let mut session = Session::open(&shot, None)
        .unwrap()
        .with_anim_layer(&anim)
        .unwrap();
    let out = session.apply(&adjust(13, 1.0, Some(DVec3::ZERO))).unwrap();
    assert_eq!(out.to_json()["adjusted"], "/Arm/ElbowNetKnot13Adjust");
    assert_eq!(out.to_json()["created"], true);
    // At frame 24 the elbow is bent: the knot's frame is turned, so a world drag is not the
    // translate it keys, and the knot must still move by exactly the drag.
    let start = posed_knot(&shot, &session.pending_layers().unwrap(), 13, 24.0);
    let drag = DVec3::new(0.0, 0.08, 0.03);
    let mut e = Evaluator::open_with_overrides(&shot, &session.pending_layers().unwrap()).unwrap();
    let frame = e.knot_frame("/Arm/ElbowNet", 13, 24.0).unwrap();
    assert!(
        frame.rotation.angle_between(glam::DQuat::IDENTITY) > 0.5,
        "{frame:?}"
    );
    let key = frame.drag_key(Some(drag), None);
    let local = key.translate.unwrap();
    assert!(
        (local - drag).length() > 0.01,
        "the frame turns the drag: {local}"
    );
    let out = session.apply(&adjust(13, 24.0, Some(local))).unwrap();
    assert_eq!(out.to_json()["created"], false);
    let moved = posed_knot(&shot, &session.pending_layers().unwrap(), 13, 24.0);
    assert!((moved - start - drag).length() < 1e-5, "{start} -> {moved}");
    // Nothing on disk until save; then the animation layer and the root that sublayers it.
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        Vec::<String>::new()
    );
    let written = session.save().unwrap();
    assert_eq!(written.len(), 2, "{written:?}");
    assert_eq!(
        changed(&before, &snapshot(dir.path())),
        ["anim_shot.usda", "shot.usda"]
    );
    let reader = StageReader::open(&shot).unwrap();
    let prim = "/Arm/ElbowNetKnot13Adjust";
    assert_eq!(
        reader.sample_times(prim, "xformOp:translate").unwrap(),
        [1.0, 24.0]
    );
    assert!((posed_knot(&shot, &[], 13, 24.0) - moved).length() < 1e-6);
}

#[test]
fn a_key_on_an_adjustment_the_animation_layer_has_adds_a_sample() {
    let dir = arm_copy();
    let shot = dir.path().join("shot_wire.usda");
    let mut session = Session::open(&shot, None)
        .unwrap()
        .with_anim_layer(&dir.path().join("anim_wire.usda"))
        .unwrap();
    let out = session
        .apply(&adjust(0, 30.0, Some(DVec3::new(0.0, 0.05, 0.0))))
        .unwrap();
    assert_eq!(out.to_json()["adjusted"], "/Arm/ElbowTopAdjust");
    session.save().unwrap();
    let reader = StageReader::open(&shot).unwrap();
    let times = reader
        .sample_times("/Arm/ElbowTopAdjust", "xformOp:translate")
        .unwrap();
    assert_eq!(times, [1.0, 24.0, 30.0, 48.0]);
}

#[test]
fn refused_adjusts_say_why_in_one_line_and_change_nothing() {
    let dir = arm_copy();
    let shot = dir.path().join("shot_wire.usda");
    let no_anim = Session::open(&shot, None)
        .unwrap()
        .apply(&adjust(13, 1.0, Some(DVec3::X)))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        no_anim.ends_with(curvenet_session::NO_ANIM_LAYER),
        "{no_anim}"
    );
    // anim.usda is weaker than anim_wire.usda, which keys knot 0's translate.
    let mut session = Session::open(&shot, None)
        .unwrap()
        .with_anim_layer(&dir.path().join("anim.usda"))
        .unwrap();
    let text = session.anim_layer_text().unwrap();
    let nan = DVec3::new(f64::NAN, 0.0, 0.0);
    let mut op = adjust(13, 1.0, Some(DVec3::X));
    if let Op::Adjust { curvenet, .. } = &mut op {
        *curvenet = "/Arm/Nope".into();
    }
    for (op, says) in [
        (
            adjust(4, 1.0, Some(DVec3::X)),
            "point 4 is not a knot: it is the start tangent handle of spline 0",
        ),
        (
            adjust(99, 1.0, Some(DVec3::X)),
            "point 99 is out of range for 40 points",
        ),
        (
            adjust(13, f64::INFINITY, Some(DVec3::X)),
            "adjust: time inf is not a finite time code",
        ),
        (
            adjust(13, 1.0, Some(nan)),
            "adjust: translate NaN,0,0: expected three finite numbers",
        ),
        (
            adjust(13, 1.0, None),
            "adjust: nothing to key (give translate, rotate or scale)",
        ),
        (op, "/Arm/Nope: no such curvenet on the stage"),
        (
            adjust(0, 30.0, Some(DVec3::Y)),
            "/Arm/ElbowTopAdjust.xformOp:translate: a layer stronger than",
        ),
    ] {
        let e = session.apply(&op).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(says), "{e}\nshould say: {says}");
        assert!(!e.contains('\n'), "{e}");
        assert_eq!(session.anim_layer_text().unwrap(), text, "{says}");
        assert_eq!(session.pending_diff().unwrap(), "", "{says}");
    }
    let rig = dir.path().join("rig.usda");
    let same = Session::open(&shot, Some(&rig))
        .unwrap()
        .with_anim_layer(&rig)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        same.contains("the animation layer must be another layer"),
        "{same}"
    );
}
