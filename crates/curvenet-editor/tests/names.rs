//! The create panel's proposal and the bind panel's joint search over HTTP, on CesiumMan (a
//! character this project did not write) and the example arm: what the panels then send is
//! what the CLI and Python take.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

mod common;
use common::{enc, repo, Running};

const ROOT: &str = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";
const FOOT: &str = "Skeleton_torso_joint_1/leg_joint_L_1/leg_joint_L_2/leg_joint_L_3/leg_joint_L_5";

/// A shot layer over CesiumMan in `dir` (the asset itself is never edited).
fn cesium_shot(dir: &Path) -> PathBuf {
    let asset = common::asset("CesiumMan.usdz");
    let shot = dir.join("shot.usda");
    let text = format!(
        "#usda 1.0\n(\n    subLayers = [\n        @{}@\n    ]\n)\n",
        asset.canonicalize().unwrap().display()
    );
    std::fs::write(&shot, text).unwrap();
    shot
}

fn start(stage: PathBuf, layer: PathBuf) -> Running {
    Running::start(stage, Some(layer), None)
}

impl Running {
    fn joints(&self, net: &str, q: &str) -> Value {
        let (status, v) = self.get(&format!("/api/joints?curvenet={}&q={}", enc(net), enc(q)));
        assert_eq!(status, 200, "{v}");
        v
    }
}

#[test]
fn on_cesium_man_the_create_panel_proposes_a_free_name_under_the_skel_root() {
    let dir = tempfile::tempdir().unwrap();
    let ed = start(cesium_shot(dir.path()), dir.path().join("rig.usda"));
    let mesh = format!("{ROOT}/Cesium_Man_2");
    let (status, p) = ed.get(&format!("/api/new-curvenet?mesh={}", enc(&mesh)));
    assert_eq!(status, 200, "{p}");
    assert_eq!(p["path"], format!("{ROOT}/Curvenet1"));
    assert_eq!(p["skelRoot"], ROOT);
    assert_eq!(p["restPose"], "preceding", "the mesh is skinned");
    // The proposal creates as it is; the next one is numbered past it.
    let (status, r) = ed.post(
        "/api/op",
        &json!({"op": "create", "curvenet": p["path"], "mesh": mesh, "restPose": p["restPose"]}),
    );
    assert_eq!(status, 200, "{r}");
    let (_, next) = ed.get(&format!("/api/new-curvenet?mesh={}", enc(&mesh)));
    assert_eq!(next["path"], format!("{ROOT}/Curvenet2"));
    // Undo gives the name back.
    ed.post("/api/undo", &json!({}));
    let (_, again) = ed.get(&format!("/api/new-curvenet?mesh={}", enc(&mesh)));
    assert_eq!(again["path"], format!("{ROOT}/Curvenet1"));
    let (status, e) = ed.get("/api/new-curvenet?mesh=%2FNope");
    assert_eq!(status, 422);
    assert!(
        e["error"].as_str().unwrap().contains("/Nope: no such mesh"),
        "{e}"
    );
    let (status, _) = ed.get("/api/new-curvenet");
    assert_eq!(status, 400);
}

#[test]
fn on_cesium_man_the_joint_search_finds_a_leaf_name_and_bind_takes_it() {
    let dir = tempfile::tempdir().unwrap();
    let ed = start(cesium_shot(dir.path()), dir.path().join("rig.usda"));
    let mesh = format!("{ROOT}/Cesium_Man_2");
    let net = format!("{ROOT}/Curvenet1");
    let (status, r) = ed.post(
        "/api/op",
        &json!({"op": "create", "curvenet": net, "mesh": mesh}),
    );
    assert_eq!(status, 200, "{r}");
    // Every joint for an empty search, in the skeleton's order.
    let all = ed.joints(&net, "");
    assert_eq!(all["count"], 19);
    assert!(all["resolved"].is_null() && all["error"].is_null(), "{all}");
    // The foot's own name: its full path, first, and what binding it would take.
    let found = ed.joints(&net, "leg_joint_L_5");
    assert_eq!(found["matches"], json!([FOOT]));
    assert_eq!(found["resolved"], FOOT);
    // Half a name lists the joints it begins; it binds nothing.
    let typing = ed.joints(&net, "leg_joint_L");
    let matches: Vec<&str> = typing["matches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    assert_eq!(matches.len(), 4, "{matches:?}");
    assert!(matches.iter().all(|m| m.contains("/leg_joint_L_")));
    assert!(typing["resolved"].is_null());
    let why = typing["error"].as_str().unwrap();
    assert!(why.starts_with("unknown joint \"leg_joint_L\""), "{why}");
    // A part of a component is not a suffix: unknown, naming the joint it looks like.
    let part = ed.joints(&net, "joint_L_5");
    assert!(part["resolved"].is_null());
    assert!(part["error"].as_str().unwrap().contains(FOOT), "{part}");
    // Draw on the mesh, then bind by the leaf name: the answer and the layer name the full path.
    let (_, scene) = ed.get("/api/scene");
    let m = scene["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["path"] == mesh)
        .unwrap();
    let xf: Vec<f64> = m["xform"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let xf = glam::DMat4::from_cols_slice(&xf);
    let pts = m["points"].as_array().unwrap();
    let idx = m["faceVertexIndices"].as_array().unwrap();
    let world = |i: &Value| {
        let i = 3 * i.as_u64().unwrap() as usize;
        let p = glam::DVec3::new(
            pts[i].as_f64().unwrap(),
            pts[i + 1].as_f64().unwrap(),
            pts[i + 2].as_f64().unwrap(),
        );
        xf.transform_point3(p).to_array()
    };
    let (status, r) = ed.post(
        "/api/op",
        &json!({"op": "draw", "curvenet": net, "strokes": [[world(&idx[300]), world(&idx[301])]]}),
    );
    assert_eq!(status, 200, "{r}");
    let (_, scene) = ed.get("/api/scene?meshes=0");
    let knots = scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["path"] == net.as_str())
        .unwrap()["knots"]
        .clone();
    assert_eq!(knots.as_array().unwrap().len(), 2, "{knots}");
    let (status, r) = ed.post(
        "/api/op",
        &json!({"op": "bind", "curvenet": net, "knots": knots, "joints": [{"joint": "leg_joint_L_5"}]}),
    );
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["result"]["joints"], json!([[FOOT, 1.0]]));
    // An unknown name is refused with the library's message, as the CLI prints it.
    let (status, r) = ed.post(
        "/api/op",
        &json!({"op": "bind", "curvenet": net, "knots": knots, "joints": [{"joint": "joint_L_5"}]}),
    );
    assert_eq!(status, 422);
    let e = r["error"].as_str().unwrap();
    assert!(
        e.contains("unknown joint \"joint_L_5\"") && e.contains(FOOT),
        "{e}"
    );
    let (status, _) = ed.get("/api/joints");
    assert_eq!(status, 400);
    let (status, _) = ed.get("/api/joints?curvenet=%2FNope&q=x");
    assert_eq!(status, 422);
}

#[test]
fn on_the_arm_the_proposal_is_a_free_name_under_arm_and_a_leaf_finds_its_joint() {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(repo().join("examples/arm")).unwrap() {
        let p = entry.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
        }
    }
    let ed = start(dir.path().join("shot.usda"), dir.path().join("rig.usda"));
    let (_, p) = ed.get("/api/new-curvenet?mesh=%2FArm%2FMesh");
    assert_eq!(p["path"], "/Arm/Curvenet1");
    assert_eq!(p["restPose"], "preceding");
    let found = ed.joints("/Arm/ElbowNet", "wrist");
    assert_eq!(found["matches"], json!(["shoulder/elbow/wrist"]));
    assert_eq!(found["resolved"], "shoulder/elbow/wrist");
    // A full path that is also a suffix comes first and is what it names.
    let elbow = ed.joints("/Arm/ElbowNet", "shoulder/elbow");
    assert_eq!(elbow["matches"][0], "shoulder/elbow");
    assert_eq!(elbow["resolved"], "shoulder/elbow");
}
