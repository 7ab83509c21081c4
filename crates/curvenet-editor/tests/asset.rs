//! The editor on a character asset as handed over (CesiumMan.usdz): it opens as it is, the
//! preview and check read the pending edit through the stage file Save then writes beside the
//! layer, and the asset is never rewritten — through undo past the save and a second save.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_editor::{Config, Server, TOKEN_HEADER};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const ROOT: &str = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";

fn asset_copy(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/CesiumMan.usdz");
    assert!(
        src.exists(),
        "test asset {} is missing (the shared/ folder sits beside the repository)",
        src.display()
    );
    let asset = dir.join("CesiumMan.usdz");
    std::fs::copy(&src, &asset).unwrap();
    asset
}

struct Running {
    port: u16,
    token: String,
    agent: ureq::Agent,
}

impl Running {
    fn start(stage: PathBuf, layer: PathBuf) -> Running {
        let (port, token) = Server::spawn(Config {
            stage,
            layer: Some(layer),
            anim_layer: None,
            port: 0,
        })
        .unwrap();
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into();
        Running { port, token, agent }
    }

    fn call(&self, path: &str, body: Option<&Value>) -> (u16, Value) {
        let url = format!("http://127.0.0.1:{}{path}", self.port);
        let mut r = match body {
            None => self
                .agent
                .get(&url)
                .header(TOKEN_HEADER, &self.token)
                .call(),
            Some(b) => self
                .agent
                .post(&url)
                .header(TOKEN_HEADER, &self.token)
                .header("Content-Type", "application/json")
                .send(b.to_string().as_bytes()),
        }
        .unwrap();
        let status = r.status().as_u16();
        let text = r.body_mut().read_to_string().unwrap();
        (status, serde_json::from_str(&text).unwrap())
    }

    fn get(&self, path: &str) -> (u16, Value) {
        self.call(path, None)
    }

    fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        self.call(path, Some(body))
    }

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
    let s = Running::start(asset.clone(), rig.clone());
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
