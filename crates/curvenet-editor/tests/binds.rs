//! The bind cache behind the live preview: an edit re-binds only the curvenets whose bind inputs
//! it changed, and whatever sequence of operations led to a state, its frames are those of the
//! stage opened afresh on the pending layers, bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_editor::ops::Request;
use curvenet_editor::view::{Pose, View};
use curvenet_editor::Editor;
use curvenet_eval::BindCache;
use serde_json::{json, Value};
use std::path::Path;

mod common;
use common::{copy_arm, Running};

const ELBOW: &str = "/Arm/ElbowNet";
/// A second profile curvenet on the arm, near the shoulder, clear of the elbow's curves.
const SHOULDER: &str = "/Arm/ShoulderNet";

fn shoulder_net() -> [Value; 2] {
    [
        json!({"op": "create", "curvenet": SHOULDER, "mesh": "/Arm/Mesh"}),
        json!({"op": "draw", "curvenet": SHOULDER, "strokes": [[[0.1, -0.25, 0.0], [0.45, -0.25, 0.0]]]}),
    ]
}

/// Binds made so far per curvenet, from `/api/status`.
fn binds(s: &Running) -> (u64, u64) {
    let (code, status) = s.get("/api/status");
    assert_eq!(code, 200, "{status}");
    let count = |net: &str| status["binds"][net]["binds"].as_u64().unwrap_or(0);
    (count(ELBOW), count(SHOULDER))
}

fn op(s: &Running, op: &Value) {
    let (code, r) = s.post("/api/op", op);
    assert_eq!(code, 200, "{op}: {r}");
    assert!(r["status"]["evalError"].is_null(), "{op}: {r}");
}

#[test]
fn an_edit_re_binds_only_the_curvenets_whose_bind_inputs_it_changed() {
    let dir = copy_arm();
    let s = Running::start(
        dir.path().join("shot.usda"),
        Some(dir.path().join("rig.usda")),
        Some(dir.path().join("anim.usda")),
    );
    assert_eq!(binds(&s), (1, 0), "the elbow binds when the editor opens");
    let [create, draw] = shoulder_net();
    op(&s, &create);
    assert_eq!(binds(&s), (1, 1), "creating binds the new curvenet alone");
    op(&s, &draw);
    assert_eq!(
        binds(&s),
        (1, 2),
        "drawing re-binds the curvenet drawn alone"
    );
    let (_, status) = s.get("/api/status");
    assert!(
        status["binds"][SHOULDER]["lastBindMs"].as_f64().unwrap() >= 0.0,
        "{status}"
    );

    // Neither an envelope nor an animator's key is read by a bind.
    op(
        &s,
        &json!({"op": "set", "curvenet": ELBOW, "values": {"curvenet:envelope": 0.5}}),
    );
    op(
        &s,
        &json!({"op": "adjust", "curvenet": ELBOW, "knot": 13, "time": 24, "translate": [0, 0.05, 0]}),
    );
    assert_eq!(binds(&s), (1, 2), "an envelope or a key re-bound something");

    // A slide re-binds the curvenet it moved a knot of, and only that one.
    op(
        &s,
        &json!({"op": "slide", "curvenet": ELBOW, "knot": 0, "by": [0.1, 0.0, 0.0]}),
    );
    assert_eq!(binds(&s), (2, 2));
    // A setting the bind reads re-binds too.
    op(
        &s,
        &json!({"op": "set", "curvenet": SHOULDER, "values": {"curvenet:samplesPerSpline": 7}}),
    );
    assert_eq!(binds(&s), (2, 3));

    // Undo and redo return to states whose binds the session kept; check evaluates on them.
    for _ in 0..4 {
        assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    }
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    let (code, check) = s.get("/api/check");
    assert_eq!(code, 200, "{check}");
    assert_eq!(binds(&s), (2, 3), "undo, redo or check bound again");
}

/// A small deterministic generator (xorshift64*): the sequences are random but reproducible,
/// and a failure names its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// A value in `[-r, r]`.
    fn within(&mut self, r: f64) -> f64 {
        (self.next() % 2001) as f64 / 1000.0 * r - r
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// One random step: an operation on one of the two curvenets (any the session may refuse), an
/// undo, a redo or a check.
fn random_step(rng: &mut Rng, ed: &mut Editor) -> String {
    let net = *rng.pick(&[ELBOW, SHOULDER]);
    let scene = ed.scene(false).unwrap();
    let knots: Vec<u64> = scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["path"] == net)
        .map(|c| {
            c["knots"]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_u64().unwrap())
                .collect()
        })
        .unwrap_or_default();
    let knot = match knots.is_empty() {
        true => 0,
        false => *rng.pick(&knots),
    };
    let op = match rng.below(10) {
        0 => return format!("undo: {:?}", ed.undo().map_err(|e| e.message)),
        1 => return format!("redo: {:?}", ed.redo().map_err(|e| e.message)),
        // Check evaluates frames on the live evaluator: what it leaves must not show in them.
        9 => return format!("check: {:?}", ed.check().map(|_| ()).map_err(|e| e.message)),
        2 | 3 => json!({"op": "slide", "curvenet": net, "knot": knot,
            "by": [rng.within(0.1), rng.within(0.05), rng.within(0.05)]}),
        4 => json!({"op": "set", "curvenet": net,
            "values": {"curvenet:envelope": *rng.pick(&[0.0, 0.25, 1.0])}}),
        5 => json!({"op": "set", "curvenet": net,
            "values": {"curvenet:samplesPerSpline": *rng.pick(&[4, 5, 6])}}),
        6 => json!({"op": "set", "curvenet": net,
            "values": {"curvenet:restPose": *rng.pick(&["projection", "preceding"])}}),
        7 => json!({"op": "adjust", "curvenet": net, "knot": knot,
            "time": *rng.pick(&[1, 12, 24, 48]),
            "translate": [rng.within(0.05), rng.within(0.05), 0.0]}),
        _ => json!({"op": "set", "curvenet": net,
            "values": {"curvenet:profile:dropoffDistance": *rng.pick(&[0.0, 0.6, 2.0])}}),
    };
    let text = op.to_string();
    let op: Request = serde_json::from_value(op).unwrap();
    format!(
        "{text}: {:?}",
        ed.apply(op).map(|_| ()).map_err(|e| e.message)
    )
}

/// Every frame of the stage, both poses, as the editor serves them.
fn frames(frame: &mut dyn FnMut(f64, Pose) -> Vec<u8>) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for t in 1..=48 {
        for pose in [Pose::Deformed, Pose::Skinning] {
            out.push(frame(f64::from(t), pose));
        }
    }
    out
}

fn assert_like_a_fresh_open(ed: &mut Editor, history: &[String]) {
    let (stage, pending) = ed.pending().unwrap();
    let mut fresh = View::open(&stage, &pending, &mut BindCache::new()).unwrap();
    let live = frames(&mut |t, pose| ed.frame(t, pose).unwrap().to_vec());
    let opened = frames(&mut |t, pose| fresh.frame(t, pose).unwrap().to_vec());
    for (i, (a, b)) in live.iter().zip(&opened).enumerate() {
        assert!(
            a == b,
            "frame {} ({}) differs from a fresh open after:\n{}",
            1 + i / 2,
            ["deformed", "skinning"][i % 2],
            history.join("\n")
        );
    }
    assert_eq!(
        ed.status()["evalError"],
        json!(fresh.eval_error().map(|e| &e.message)),
        "{}",
        history.join("\n")
    );
}

#[test]
fn after_any_sequence_of_operations_every_frame_equals_a_fresh_open_bit_for_bit() {
    for seed in [
        0x9e37_79b9_7f4a_7c15_u64,
        0xd1b5_4a32_d192_ed03,
        0x8cb9_2ba7_2f3d_8dd7,
    ] {
        let dir = copy_arm();
        let root = dir.path();
        let mut ed = Editor::open(
            &root.join("shot.usda"),
            Some(&root.join("rig.usda")),
            Some(&root.join("anim.usda")),
        )
        .unwrap();
        let mut history = vec![format!("seed {seed:#x}")];
        for o in shoulder_net() {
            ed.apply(serde_json::from_value(o).unwrap()).unwrap();
        }
        let mut rng = Rng(seed);
        for _ in 0..10 {
            history.push(random_step(&mut rng, &mut ed));
            assert_like_a_fresh_open(&mut ed, &history);
        }
        // Nothing was written.
        assert_unchanged(root);
    }
}

fn assert_unchanged(dir: &Path) {
    for name in ["rig.usda", "anim.usda", "shot.usda"] {
        assert_eq!(
            std::fs::read(dir.join(name)).unwrap(),
            std::fs::read(common::arm().join(name)).unwrap(),
            "{name} was written"
        );
    }
}
