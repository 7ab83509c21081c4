//! The editor on a character asset as handed over (CesiumMan.usdz): it opens as it is, the
//! preview and check read the pending edit through the stage file Save then writes beside the
//! layer, and the asset is never rewritten — through undo past the save and a second save.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use serde_json::json;
use std::path::{Path, PathBuf};

mod common;
use common::Running;

const ROOT: &str = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";

fn asset_copy(dir: &Path) -> PathBuf {
    let asset = dir.join("CesiumMan.usdz");
    std::fs::copy(common::asset("CesiumMan.usdz"), &asset).unwrap();
    asset
}

impl Running {
    fn has_net(&self, net: &str) -> bool {
        let (status, scene) = self.get("/api/scene?meshes=0");
        assert_eq!(status, 200, "{scene}");
        scene["curvenets"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["path"] == net)
    }
}

#[test]
fn save_on_a_usdz_writes_the_layer_and_a_stage_file_beside_it_and_never_the_asset() {
    let dir = tempfile::tempdir().unwrap();
    let asset = asset_copy(dir.path());
    let bytes = std::fs::read(&asset).unwrap();
    let rig = dir.path().join("rig.usda");
    let stage_file = dir.path().join("rig.stage.usda");
    let s = Running::start(asset.clone(), Some(rig.clone()), None);
    let (_, status) = s.get("/api/status");
    assert!(
        status["editStage"]
            .as_str()
            .unwrap()
            .ends_with("rig.stage.usda"),
        "{status}"
    );

    let net = format!("{ROOT}/LegNet");
    let create = json!({"op": "create", "curvenet": net, "mesh": format!("{ROOT}/Cesium_Man_2")});
    let (status, r) = s.post("/api/op", &create);
    assert_eq!(status, 200, "{r}");
    // The preview and the check read the pending edit through the stage file, unwritten.
    assert!(s.has_net(&net));
    let (status, check) = s.get("/api/check");
    assert_eq!(status, 200, "{check}");
    assert!(!stage_file.exists() && !rig.exists());

    let (status, saved) = s.post("/api/save", &json!({}));
    assert_eq!(status, 200, "{saved}");
    let message = saved["saved"]["message"].as_str().unwrap();
    assert!(message.contains("rig.stage.usda to see"), "{message}");
    let written = saved["saved"]["written"].as_array().unwrap();
    assert_eq!(written.len(), 2, "{saved}");
    assert!(stage_file.exists() && rig.exists());
    assert_eq!(
        std::fs::read(&asset).unwrap(),
        bytes,
        "the asset is not rewritten"
    );
    let text = std::fs::read_to_string(&stage_file).unwrap();
    assert!(
        text.contains("@./rig.usda@") && text.contains("@./CesiumMan.usdz@"),
        "{text}"
    );

    // Undo past the save rebuilds the session from the files as first read; the stage file
    // stays, and a second save writes only the layer.
    let (status, r) = s.post("/api/undo", &json!({}));
    assert_eq!(status, 200, "{r}");
    assert!(!s.has_net(&net));
    let (status, r) = s.post("/api/save", &json!({}));
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["saved"]["written"].as_array().unwrap().len(), 1, "{r}");
    assert_eq!(std::fs::read_to_string(&stage_file).unwrap(), text);
    let (status, r) = s.post("/api/redo", &json!({}));
    assert_eq!(status, 200, "{r}");
    assert!(s.has_net(&net));
    assert_eq!(std::fs::read(&asset).unwrap(), bytes);
}
