//! The editor's server over HTTP, without a browser, on a copy of the arm example.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_editor::{MAX_BODY, TOKEN_HEADER};
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::path::PathBuf;

mod common;
use common::{arm, copy_arm, Running};

fn start(stage: PathBuf, layer: Option<PathBuf>) -> Running {
    Running::start(stage, layer, None)
}

fn start_with(stage: PathBuf, layer: Option<PathBuf>, anim_layer: Option<PathBuf>) -> Running {
    Running::start(stage, layer, anim_layer)
}

impl Running {
    fn layer(&self) -> String {
        self.get_text("/api/layer")
    }

    /// The kinds of change `/api/diff` lists (`spline-added`, ...).
    fn diff_kinds(&self) -> Vec<String> {
        let (_, diff) = self.get("/api/diff");
        diff["changes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["kind"].as_str().unwrap().to_string())
            .collect()
    }

    /// A raw request, for headers a client library would not send.
    fn raw(&self, request: &str) -> (u16, String) {
        let mut s = std::net::TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.write_all(request.as_bytes()).unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        let status = out
            .split(' ')
            .nth(1)
            .and_then(|c| c.parse().ok())
            .unwrap_or(0);
        (status, out)
    }
}

const DRAW: &str = r#"{"op": "draw", "curvenet": "/Arm/ElbowNet", "strokes": [[[0.6, 0.25, 0.0], [1.5, 0.25, 0.0]]]}"#;

#[test]
fn refuses_requests_without_the_token_a_loopback_host_or_a_small_body() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let before = std::fs::read(&rig).unwrap();
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    let layer = s.layer();
    let host = format!("127.0.0.1:{}", s.port);
    let post = |token: Option<&str>, host: &str, body: &str| {
        let t = token.map_or(String::new(), |t| format!("{TOKEN_HEADER}: {t}\r\n"));
        s.raw(&format!(
            "POST /api/op HTTP/1.1\r\nHost: {host}\r\n{t}Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        ))
    };
    let (status, text) = post(None, &host, DRAW);
    assert_eq!(status, 401, "{text}");
    assert!(text.contains(r#"{"error":"#), "{text}");
    assert_eq!(post(Some("0123"), &host, DRAW).0, 401);
    let wrong = "f".repeat(s.token.len());
    assert_eq!(post(Some(&wrong), &host, DRAW).0, 401);
    // DNS rebinding: a foreign name resolving to 127.0.0.1, with the right token even.
    let (status, text) = post(Some(&s.token), &format!("evil.example:{}", s.port), DRAW);
    assert_eq!(status, 403, "{text}");
    assert_eq!(post(Some(&s.token), "127.0.0.1:1", DRAW).0, 403);
    // Oversized, declared and not.
    let big = format!(
        r#"{{"op": "draw", "pad": "{}"}}"#,
        "x".repeat(MAX_BODY + 10)
    );
    assert_eq!(post(Some(&s.token), &host, &big).0, 413);
    // The page needs its token too, and no answer allows other origins.
    let (status, text) = s.raw(&format!(
        "GET / HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    ));
    assert_eq!(status, 401);
    assert!(
        !text.to_ascii_lowercase().contains("access-control-allow"),
        "{text}"
    );
    let (status, _) = s.raw(&format!(
        "GET /s/nope/app.js HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    ));
    assert_eq!(status, 401);
    // Nothing changed.
    assert_eq!(s.layer(), layer);
    assert_eq!(s.get("/api/status").1["canUndo"], json!(false));
    assert_eq!(std::fs::read(&rig).unwrap(), before);
}

#[test]
fn serves_the_page_and_its_assets_with_the_token() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let host = format!("localhost:{}", s.port);
    let (status, page) = s.raw(&format!(
        "GET /?token={} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n",
        s.token
    ));
    assert_eq!(status, 200);
    assert!(page.contains(&format!("/s/{}/app.js", s.token)));
    for asset in [
        "app.js",
        "vendor/three/three.module.js",
        "vendor/three/addons/controls/OrbitControls.js",
    ] {
        let (status, text) = s.raw(&format!(
            "GET /s/{}/{asset} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n",
            s.token
        ));
        assert_eq!(status, 200, "{asset}");
        assert!(text.contains("text/javascript"), "{asset}");
    }
}

#[test]
fn an_edit_stays_in_memory_until_save_and_undo_restores_the_text() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let on_disk = std::fs::read(&rig).unwrap();
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    let opened = s.layer();
    let (status, r) = s.post("/api/op", &serde_json::from_str(DRAW).unwrap());
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["status"]["dirty"], json!(true));
    let drawn = s.layer();
    assert_ne!(drawn, opened);
    assert_eq!(
        std::fs::read(&rig).unwrap(),
        on_disk,
        "nothing is written before save"
    );
    // The scene shows the new spline; the diff names it.
    let (_, scene) = s.get("/api/scene");
    let net = scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["path"] == "/Arm/ElbowNet")
        .unwrap()
        .clone();
    assert_eq!(net["edited"], json!(true));
    assert!(s.diff_kinds().contains(&"spline-added".to_string()));
    // Undo, redo, undo: byte-identical texts each way.
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), opened);
    assert_eq!(s.post("/api/undo", &json!({})).0, 409);
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(s.layer(), drawn);
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), opened);
    // A new edit after undo drops the redo branch.
    let (status, _) = s.post(
        "/api/op",
        &json!({"op": "slide", "curvenet": "/Arm/ElbowNet", "knot": 0, "by": [0.0, 0.0, 0.02]}),
    );
    assert_eq!(status, 200);
    assert_eq!(s.get("/api/status").1["canRedo"], json!(false));
}

#[test]
fn a_refused_operation_returns_its_message_and_changes_nothing() {
    let dir = copy_arm();
    let s = start(
        dir.path().join("shot.usda"),
        Some(dir.path().join("rig.usda")),
    );
    assert_eq!(
        s.post("/api/op", &serde_json::from_str(DRAW).unwrap()).0,
        200
    );
    let layer = s.layer();
    let status = s.get("/api/status").1;
    let refused = [
        // Merging a spline's two ends.
        json!({"op": "merge", "curvenet": "/Arm/ElbowNet", "knots": [0, 1]}),
        // A joint the skeleton lacks.
        json!({"op": "bind", "curvenet": "/Arm/ElbowNet", "knots": [0], "joints": [{"joint": "no/such/joint"}]}),
        // A stroke end far off the surface.
        json!({"op": "draw", "curvenet": "/Arm/ElbowNet", "strokes": [[[0.6, 0.25, 0.0], [0.6, 9.0, 0.0]]]}),
        json!({"op": "merge", "curvenet": "/Arm/ElbowNet", "knots": [0, 100000]}),
        json!({"op": "slide", "curvenet": "/Arm/NoSuchNet", "knot": 0, "by": [0, 0, 0]}),
    ];
    for op in refused {
        let (code, r) = s.post("/api/op", &op);
        assert_eq!(code, 422, "{op}: {r}");
        let msg = r["error"].as_str().unwrap();
        assert!(!msg.contains('\n') && !msg.is_empty(), "one line: {msg}");
        assert_eq!(s.layer(), layer, "{op} changed the layer");
        assert_eq!(s.get("/api/status").1, status, "{op} changed the history");
    }
    // Malformed requests are 400s.
    for bad in [
        json!({"op": "fly"}),
        json!({"op": "draw", "curvenet": "/Arm/ElbowNet"}),
        json!([1, 2]),
    ] {
        assert_eq!(s.post("/api/op", &bad).0, 400, "{bad}");
    }
    assert_eq!(s.layer(), layer);
}

#[test]
fn save_writes_atomically_and_refuses_after_the_layer_changed_on_disk() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    assert_eq!(
        s.post("/api/op", &serde_json::from_str(DRAW).unwrap()).0,
        200
    );
    let edited = s.layer();
    let (status, r) = s.post("/api/save", &json!({}));
    assert_eq!(status, 200, "{r}");
    assert_eq!(std::fs::read_to_string(&rig).unwrap(), edited);
    assert_eq!(r["status"]["dirty"], json!(false));
    // Someone else writes the layer; the next save must not overwrite their work.
    assert_eq!(
        s.post(
            "/api/op",
            &json!({"op": "slide", "curvenet": "/Arm/ElbowNet", "knot": 0, "by": [0.0, 0.0, 0.02]})
        )
        .0,
        200
    );
    let theirs = format!("{edited}\n# edited elsewhere\n");
    std::fs::write(&rig, &theirs).unwrap();
    let (status, r) = s.post("/api/save", &json!({}));
    assert_eq!(status, 409, "{r}");
    assert!(
        r["error"].as_str().unwrap().contains("changed on disk"),
        "{r}"
    );
    assert_eq!(std::fs::read_to_string(&rig).unwrap(), theirs);
}

#[test]
fn frames_are_binary_points_with_a_json_header() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let mut r = s
        .agent
        .get(s.url("/api/frame?t=24"))
        .header(TOKEN_HEADER, &s.token)
        .call()
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let bytes = r.body_mut().read_to_vec().unwrap();
    let n = u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize;
    let header: Value = serde_json::from_slice(&bytes[4..4 + n]).unwrap();
    assert!(header["error"].is_null(), "{header}");
    let data: Vec<f32> = bytes[(4 + n).div_ceil(4) * 4..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let mesh = &header["segments"][0];
    assert_eq!(mesh["kind"], "mesh");
    assert_eq!(mesh["path"], "/Arm/Mesh");
    let count = mesh["count"].as_u64().unwrap() as usize;
    assert!(data.len() >= 3 * count && count > 0);
    // The elbow bends by frame 24: the frame is not the rest pose.
    let (_, scene) = s.get("/api/scene");
    let rest: Vec<f64> = scene["meshes"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let moved = rest
        .iter()
        .zip(&data)
        .filter(|(a, b)| (**a - f64::from(**b)).abs() > 1e-3)
        .count();
    assert!(moved > 0);
    assert_eq!(s.get("/api/frame").0, 400);
}

impl Running {
    /// `/api/frame?t=T`: the header and the floats.
    fn frame(&self, t: f64) -> (Value, Vec<f32>) {
        self.frame_query(&format!("t={t}"))
    }

    /// `/api/frame?QUERY`: the header and the floats.
    fn frame_query(&self, query: &str) -> (Value, Vec<f32>) {
        let mut r = self
            .agent
            .get(self.url(&format!("/api/frame?{query}")))
            .header(TOKEN_HEADER, &self.token)
            .call()
            .unwrap();
        assert_eq!(r.status().as_u16(), 200);
        let bytes = r.body_mut().read_to_vec().unwrap();
        let n = u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize;
        let header: Value = serde_json::from_slice(&bytes[4..4 + n]).unwrap();
        let data = bytes[(4 + n).div_ceil(4) * 4..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        (header, data)
    }

    /// The mesh's points in a frame.
    fn mesh_points(&self, t: f64) -> Vec<f32> {
        self.mesh_points_in(&format!("t={t}"))
    }

    /// The mesh's points in the frame `/api/frame?QUERY` answers.
    fn mesh_points_in(&self, query: &str) -> Vec<f32> {
        let (header, data) = self.frame_query(query);
        assert!(header["error"].is_null(), "{header}");
        let m = &header["segments"][0];
        assert_eq!(m["path"], "/Arm/Mesh");
        let (off, n) = (
            m["offset"].as_u64().unwrap() as usize,
            m["count"].as_u64().unwrap() as usize,
        );
        data[off..off + 3 * n].to_vec()
    }
}

/// The most any coordinate moved between two frames of the same mesh.
fn max_moved(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn after_an_edit_frames_show_the_new_deformation_with_nothing_written() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let on_disk = std::fs::read_to_string(&rig).unwrap();
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    // Frame 24: the elbow is bent and the profile deformer shapes it.
    let before = s.mesh_points(24.0);
    let (status, r) = s.post(
        "/api/op",
        &json!({"op": "slide", "curvenet": "/Arm/ElbowNet", "knot": 0, "by": [0.15, 0.0, 0.0]}),
    );
    assert_eq!(status, 200, "{r}");
    assert!(r["status"]["evalError"].is_null(), "{r}");
    let after = s.mesh_points(24.0);
    let moved = max_moved(&before, &after);
    assert!(
        moved > 1e-3,
        "the slide did not change frame 24 (moved {moved})"
    );
    assert_eq!(
        std::fs::read_to_string(&rig).unwrap(),
        on_disk,
        "written before save"
    );
    // The edited curvenet is posed by the evaluator too.
    let (header, _) = s.frame(24.0);
    let segments = header["segments"].as_array().unwrap();
    assert!(
        segments.iter().any(|g| g["path"] == "/Arm/ElbowNet"),
        "{header}"
    );
    // Undo shows the frame as it was; redo the edit again.
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(max_moved(&before, &s.mesh_points(24.0)), 0.0);
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(max_moved(&after, &s.mesh_points(24.0)), 0.0);
    // What was previewed is what the saved stage evaluates to.
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    assert_eq!(max_moved(&after, &s.mesh_points(24.0)), 0.0);
    let mut saved = curvenet_eval::Evaluator::open(&dir.path().join("shot.usda")).unwrap();
    let frame = saved.evaluate(24.0).unwrap();
    let mesh: Vec<f32> = frame.prims[0].1.iter().flat_map(|p| p.to_array()).collect();
    assert!(max_moved(&after, &mesh) < 1e-5);
}

#[test]
fn a_bind_error_is_reported_next_to_the_curvenet_and_the_edit_stays() {
    let dir = copy_arm();
    let stage = dir.path().join("shot.usda");
    let rig = dir.path().join("rig.usda");
    let s = start(stage.clone(), Some(rig.clone()));
    let opened = s.layer();
    // Separating the shared knot leaves curves touching away from a knot: the profile deformer
    // cannot cut the mesh along them.
    let (status, r) = s.post(
        "/api/op",
        &json!({"op": "separate", "curvenet": "/Arm/ElbowNet", "knot": 0}),
    );
    assert_eq!(status, 200, "{r}");
    let message = r["status"]["evalError"].as_str().unwrap().to_string();
    assert!(
        message.contains("the profile deformer cannot bind"),
        "{message}"
    );
    assert_eq!(r["status"]["evalErrorPrim"], "/Arm/ElbowNet");
    assert_ne!(s.layer(), opened, "the edit stays");
    let (_, status) = s.get("/api/status");
    assert_eq!(status["evalError"], message.as_str());
    let (_, scene) = s.get("/api/scene");
    let net = scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["path"] == "/Arm/ElbowNet")
        .unwrap();
    assert_eq!(net["error"], message.as_str());
    // Frames still come, at rest, carrying the message.
    let (header, _) = s.frame(24.0);
    assert_eq!(header["error"], message.as_str());
    // The check panel sees the pending state too.
    let (_, check) = s.get("/api/check");
    let codes: Vec<&str> = check["report"]["findings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f["code"].as_str())
        .collect();
    assert!(codes.contains(&"profile-cannot-bind"), "{check}");
    // The message is the one the CLI gives for the saved stage.
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    let cli = curvenet_eval::Evaluator::open(&stage)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(cli, message);
    // After saving, the saved stage still shows the error.
    let (_, status) = s.get("/api/status");
    assert_eq!(status["evalError"], message.as_str());
}

/// The curvenet `path` in a scene.
fn net<'a>(scene: &'a Value, path: &str) -> &'a Value {
    scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["path"] == path)
        .unwrap()
}

#[test]
fn a_skinning_frame_is_the_mesh_before_the_curvenets() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let (header, _) = s.frame_query("t=24&pose=skinning");
    assert_eq!(header["pose"], "skinning");
    let segments = header["segments"].as_array().unwrap();
    assert!(segments.iter().all(|g| g["kind"] == "mesh"), "{header}");
    let skinned = s.mesh_points_in("t=24&pose=skinning");
    // shot_skin.usda is the same shot with the curvenet's envelope at 0: skinning alone.
    let mut skin = curvenet_eval::Evaluator::open(&dir.path().join("shot_skin.usda")).unwrap();
    let frame = skin.evaluate(24.0).unwrap();
    let expected: Vec<f32> = frame.prims[0].1.iter().flat_map(|p| p.to_array()).collect();
    assert_eq!(max_moved(&skinned, &expected), 0.0);
    assert!(
        max_moved(&skinned, &s.mesh_points(24.0)) > 1e-3,
        "the profile deformer adds nothing?"
    );
    assert_eq!(s.get("/api/frame?t=24&pose=bent").0, 400);
}

#[test]
fn the_scene_leaves_the_meshes_out_on_request() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let (_, full) = s.get("/api/scene");
    let (_, light) = s.get("/api/scene?meshes=0");
    assert_eq!(full["meshes"].as_array().unwrap().len(), 1);
    assert!(light.get("meshes").is_none(), "{light}");
    assert_eq!(full["curvenets"], light["curvenets"]);
}

#[test]
fn settings_show_the_schema_fallbacks_and_a_set_writes_them() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    let opened = s.layer();
    let (_, scene) = s.get("/api/scene?meshes=0");
    let decls = scene["settings"].as_array().unwrap();
    assert_eq!(decls.len(), 16);
    let envelope = decls
        .iter()
        .find(|d| d["property"] == "curvenet:envelope")
        .unwrap();
    assert_eq!(envelope["fallback"], json!(1.0));
    assert_eq!(envelope["type"], "float");
    let elbow = net(&scene, "/Arm/ElbowNet");
    // rig.usda authors the rest pose; the envelope takes the schema's fallback.
    assert_eq!(elbow["values"]["curvenet:restPose"], "preceding");
    assert_eq!(elbow["values"]["curvenet:envelope"], json!(1.0));
    let authored = elbow["authored"].as_array().unwrap();
    assert!(
        authored.contains(&json!("curvenet:restPose")),
        "{authored:?}"
    );
    assert!(
        !authored.contains(&json!("curvenet:envelope")),
        "{authored:?}"
    );

    // Envelope 0 switches the profile deformer off: frame 24 is skinning alone.
    let skinning = s.mesh_points_in("t=24&pose=skinning");
    let (status, r) = s.post(
        "/api/op",
        &json!({"op": "set", "curvenet": "/Arm/ElbowNet", "values": {"curvenet:envelope": 0}}),
    );
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["result"]["set"], json!({"curvenet:envelope": 0.0}));
    assert_eq!(max_moved(&s.mesh_points(24.0), &skinning), 0.0);
    let (_, scene) = s.get("/api/scene?meshes=0");
    let elbow = net(&scene, "/Arm/ElbowNet");
    assert_eq!(elbow["values"]["curvenet:envelope"], json!(0.0));
    assert!(elbow["authored"]
        .as_array()
        .unwrap()
        .contains(&json!("curvenet:envelope")));
    assert!(
        s.layer().contains("float curvenet:envelope = 0"),
        "{}",
        s.layer()
    );
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), opened);
}

#[test]
fn a_refused_setting_returns_its_message_and_changes_nothing() {
    let dir = copy_arm();
    let s = start(
        dir.path().join("shot.usda"),
        Some(dir.path().join("rig.usda")),
    );
    let layer = s.layer();
    let status = s.get("/api/status").1;
    let set = |values: Value| json!({"op": "set", "curvenet": "/Arm/ElbowNet", "values": values});
    for (values, says) in [
        (json!({"curvenet:envelope": "high"}), "curvenet:envelope"),
        (json!({"points": [[0, 0, 0]]}), "not a curvenet setting"),
        (json!({"curvenet:deformer": "bend"}), "expected one of profile, wire"),
        (
            json!({"curvenet:deformer": "wire", "curvenet:wire:dropoffDistance": 0}),
            "/Arm/ElbowNet.curvenet:wire:dropoffDistance: is 0: the drop-off distance must be greater than 0",
        ),
        (json!({"curvenet:profile:dropoffDistance": -1}), "must be a distance of at least 0"),
        (json!({}), "at least one"),
    ] {
        let (code, r) = s.post("/api/op", &set(values.clone()));
        assert_eq!(code, 422, "{values}: {r}");
        let msg = r["error"].as_str().unwrap();
        assert!(msg.contains(says) && !msg.contains('\n'), "{values}: {msg}");
        assert_eq!(s.layer(), layer, "{values} changed the layer");
        assert_eq!(s.get("/api/status").1, status, "{values} changed the history");
    }
}

impl Running {
    /// World position of point `i` of the elbow ring as frame `t` shows it.
    fn knot(&self, t: f64, i: usize) -> glam::DVec3 {
        let (header, data) = self.frame(t);
        let segments = header["segments"].as_array().unwrap();
        let g = segments
            .iter()
            .find(|g| g["path"] == "/Arm/ElbowNet")
            .unwrap();
        let at = g["offset"].as_u64().unwrap() as usize + 3 * i;
        let m: Vec<f64> = g["xform"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let xform = glam::DMat4::from_cols_slice(&m);
        let p = glam::DVec3::new(data[at].into(), data[at + 1].into(), data[at + 2].into());
        xform.transform_point3(p)
    }
}

#[test]
fn a_gizmo_drag_keys_the_animation_layer_and_the_frame_shows_the_knot_moved_by_it() {
    let dir = copy_arm();
    let (rig, anim) = (dir.path().join("rig.usda"), dir.path().join("anim.usda"));
    let on_disk = std::fs::read_to_string(&anim).unwrap();
    let s = start_with(dir.path().join("shot.usda"), Some(rig), Some(anim.clone()));
    let (_, status) = s.get("/api/status");
    assert!(
        status["animLayer"].as_str().unwrap().ends_with("anim.usda"),
        "{status}"
    );
    let (before, mesh) = (s.knot(24.0, 13), s.mesh_points(24.0));
    let by = glam::DVec3::new(0.0, 0.05, 0.02);
    let drag = json!({"op": "adjust-drag", "curvenet": "/Arm/ElbowNet", "knot": 13, "time": 24, "by": by.to_array()});
    let (code, r) = s.post("/api/op", &drag);
    assert_eq!(code, 200, "{r}");
    assert_eq!(r["result"]["adjusted"], "/Arm/ElbowNetKnot13Adjust");
    // The frame was evaluated again: the knot moved by the drag, the mesh with it.
    let after = s.knot(24.0, 13);
    assert!((after - before - by).length() < 1e-5, "{before} -> {after}");
    assert!(max_moved(&mesh, &s.mesh_points(24.0)) > 1e-3);
    assert_eq!(
        std::fs::read_to_string(&anim).unwrap(),
        on_disk,
        "written before save"
    );
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.knot(24.0, 13), before);
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(s.knot(24.0, 13), after);
    // A point that is not a knot: one line, nothing changes.
    let bad = json!({"op": "adjust-drag", "curvenet": "/Arm/ElbowNet", "knot": 4, "time": 24, "by": [0, 0.1, 0]});
    let (code, r) = s.post("/api/op", &bad);
    assert_eq!(code, 422, "{r}");
    let message = r["error"].as_str().unwrap();
    assert!(
        message.contains("point 4 is not a knot") && !message.contains('\n'),
        "{message}"
    );
    assert_eq!(s.knot(24.0, 13), after);
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    let saved = std::fs::read_to_string(&anim).unwrap();
    assert!(
        saved.contains("ElbowNetKnot13Adjust") && saved.contains("SkelAnimation"),
        "{saved}"
    );
    assert_eq!(
        s.knot(24.0, 13),
        after,
        "the saved stage shows what was previewed"
    );
    // Undo past the save, and save again: the animation layer is as it was read (in the
    // layout a save writes).
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.knot(24.0, 13), before);
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    let as_read = curvenet_usd::anim::open_layer(&arm().join("anim.usda"))
        .unwrap()
        .to_text()
        .unwrap();
    assert_eq!(std::fs::read_to_string(&anim).unwrap(), as_read);
}

#[test]
fn without_an_animation_layer_an_adjust_is_refused_with_the_flag_to_give() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let key = json!({"op": "adjust", "curvenet": "/Arm/ElbowNet", "knot": 13, "time": 24, "translate": [0, 0.1, 0]});
    let (code, r) = s.post("/api/op", &key);
    assert_eq!(code, 422, "{r}");
    assert!(
        r["error"]
            .as_str()
            .unwrap()
            .ends_with(curvenet_session::NO_ANIM_LAYER),
        "{r}"
    );
    assert!(s.get("/api/status").1["animLayer"].is_null());
}

#[test]
fn a_deleted_curvenet_can_be_made_again_before_save_unless_another_layer_defines_it() {
    let net = "/Arm/ElbowNet";
    let create = json!({"op": "create", "curvenet": net, "mesh": "/Arm/Mesh"});
    let dir = copy_arm();
    let stage = dir.path().join("shot.usda");
    let s = start(stage.clone(), Some(dir.path().join("rig.usda")));
    assert_eq!(
        s.post("/api/op", &json!({"op": "delete", "curvenet": net}))
            .0,
        200
    );
    let (status, r) = s.post("/api/op", &create);
    assert_eq!(status, 200, "{r}");
    let draw =
        json!({"op": "draw", "curvenet": net, "strokes": [[[0.6, 0.0, 0.25], [1.5, 0.0, 0.25]]]});
    assert_eq!(s.post("/api/op", &draw).0, 200);
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    let scene = curvenet_usd::StageReader::open(&stage)
        .unwrap()
        .read_scene()
        .unwrap();
    let made = scene.curvenets.iter().find(|c| c.path == net).unwrap();
    assert_eq!(made.curvenet.splines.len(), 1);

    // A weaker layer defines it too: deleting this layer's spec leaves it there.
    let dir = copy_arm();
    let stage = dir.path().join("shot.usda");
    std::fs::write(
        dir.path().join("other.usda"),
        "#usda 1.0\nover \"Arm\"\n{\n    def Curvenet \"ElbowNet\"\n    {\n    }\n}\n",
    )
    .unwrap();
    let text = std::fs::read_to_string(&stage).unwrap();
    std::fs::write(
        &stage,
        text.replace("@rig.usda@,", "@rig.usda@,\n        @other.usda@,"),
    )
    .unwrap();
    let s = start(stage, Some(dir.path().join("rig.usda")));
    assert_eq!(
        s.post("/api/op", &json!({"op": "delete", "curvenet": net}))
            .0,
        200
    );
    let layer = s.layer();
    let (status, r) = s.post("/api/op", &create);
    assert_eq!(status, 422, "{r}");
    assert!(
        r["error"]
            .as_str()
            .unwrap()
            .contains("a prim already exists there"),
        "{r}"
    );
    assert_eq!(s.layer(), layer);
}

#[test]
fn profile_frames_are_unit_normals_across_the_curves_and_follow_the_pose() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), None);
    let at = |t: f64| {
        let (status, r) = s.get(&format!(
            "/api/profile-frames?t={t}&curvenet=%2FArm%2FElbowNet"
        ));
        assert_eq!(status, 200, "{r}");
        r["segments"].as_array().unwrap().clone()
    };
    let v = |j: &Value| -> glam::Vec3 {
        let a: Vec<f32> = j
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() as f32)
            .collect();
        glam::Vec3::new(a[0], a[1], a[2])
    };
    let (rest, bent) = (at(1.0), at(24.0));
    assert!(rest.len() > 20, "{} segments", rest.len());
    assert_eq!(rest.len(), bent.len());
    for seg in &bent {
        let along = v(&seg["along"]);
        for side in ["left", "right"] {
            let (n, across) = (v(&seg[side]["normal"]), v(&seg[side]["across"]));
            assert!((n.length() - 1.0).abs() < 1e-4, "{seg}");
            assert!(n.dot(along).abs() < 1e-3 * along.length(), "{seg}");
            assert!(
                across.dot(along).abs() < 1e-3 * along.length() * across.length(),
                "{seg}"
            );
        }
    }
    // Straight at frame 1, the arm is a tube along x: away from the rings at its ends (where
    // the line ends on a ring, a T), each side's normal is the surface's, across the axis.
    let middle: Vec<&Value> = rest
        .iter()
        .filter(|seg| (0.7..2.3).contains(&v(&seg["at"]).x))
        .collect();
    assert!(middle.len() > 20, "{} segments", middle.len());
    for seg in middle {
        let at = v(&seg["at"]);
        let out = glam::Vec3::new(0.0, at.y, at.z).normalize();
        for side in ["left", "right"] {
            let n = v(&seg[side]["normal"]);
            assert!(n.dot(out).abs() > 0.95, "{side} normal {n} at {at}");
        }
    }
    // The elbow bends between frames 1 and 24: the frames move with the curves.
    let moved = rest
        .iter()
        .zip(&bent)
        .map(|(a, b)| (v(&a["at"]) - v(&b["at"])).length())
        .fold(0.0, f32::max);
    assert!(moved > 0.05, "moved {moved}");
    assert_eq!(s.get("/api/profile-frames?t=1").0, 400);
    let (status, r) = s.get("/api/profile-frames?t=1&curvenet=/Arm/Mesh");
    assert_eq!(status, 404, "{r}");
}

#[test]
fn the_history_outlives_a_save_and_undo_past_it_shows_as_unsaved() {
    let dir = copy_arm();
    let rig = dir.path().join("rig.usda");
    let s = start(dir.path().join("shot.usda"), Some(rig.clone()));
    let opened = s.layer();
    let slide =
        json!({"op": "slide", "curvenet": "/Arm/ElbowNet", "knot": 0, "by": [0.02, 0.0, 0.0]});
    assert_eq!(
        s.post("/api/op", &serde_json::from_str(DRAW).unwrap()).0,
        200
    );
    let drawn = s.layer();
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    let status = s.get("/api/status").1;
    assert_eq!(
        (status["dirty"].clone(), status["canUndo"].clone()),
        (json!(false), json!(true))
    );
    assert_eq!(s.post("/api/op", &slide).0, 200);
    let slid = s.layer();
    // Back past the save: the text is the opened one again, unsaved against the file.
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), drawn);
    assert_eq!(s.get("/api/status").1["dirty"], json!(false));
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), opened);
    assert_eq!(s.get("/api/status").1["dirty"], json!(true));
    assert!(s.diff_kinds().contains(&"spline-removed".to_string()));
    // Redo both, and a second save writes what the CLI would have.
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(s.layer(), slid);
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    assert_eq!(std::fs::read_to_string(&rig).unwrap(), slid);
    // Undo to the start and save: the file is the one opened.
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    assert_eq!(std::fs::read_to_string(&rig).unwrap(), opened);
}

#[test]
fn the_history_outlives_saving_a_new_layer_sublayered_into_the_root() {
    let dir = copy_arm();
    let stage = dir.path().join("shot.usda");
    let root = std::fs::read_to_string(&stage).unwrap();
    let s = start(stage.clone(), Some(dir.path().join("rig_new.usda")));
    let net = "/Arm/NewNet";
    let create = json!({"op": "create", "curvenet": net, "mesh": "/Arm/Mesh"});
    assert_eq!(s.post("/api/op", &create).0, 200);
    let made = s.layer();
    assert_eq!(s.post("/api/save", &json!({})).0, 200);
    assert_ne!(std::fs::read_to_string(&stage).unwrap(), root, "sublayered");
    let draw =
        json!({"op": "draw", "curvenet": net, "strokes": [[[0.6, 0.0, 0.25], [1.5, 0.0, 0.25]]]});
    assert_eq!(s.post("/api/op", &draw).0, 200);
    assert_eq!(s.post("/api/undo", &json!({})).0, 200);
    assert_eq!(s.layer(), made);
    let (status, r) = s.post("/api/undo", &json!({}));
    assert_eq!(status, 200, "{r}");
    let (_, scene) = s.get("/api/scene?meshes=0");
    assert!(scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["path"] != net));
    assert_eq!(s.post("/api/redo", &json!({})).0, 200);
    assert_eq!(s.layer(), made);
    assert_eq!(s.get("/api/status").1["dirty"], json!(false));
}

#[test]
fn the_merge_radius_shown_is_the_one_drawing_merges_within() {
    let s = start(arm().join("shot.usda"), None);
    let (status, merge) = s.get("/api/merge-radii?curvenet=/Arm/ElbowNet");
    assert_eq!(status, 200, "{merge}");
    let (_, scene) = s.get("/api/scene?meshes=0");
    let elbow = net(&scene, "/Arm/ElbowNet");
    assert_eq!(merge["knots"], elbow["knots"]);
    let radii: Vec<f32> = serde_json::from_value(merge["radii"].clone()).unwrap();
    assert!(radii.iter().all(|r| r.is_finite() && *r > 0.0), "{merge}");
    let identity: Vec<f64> = glam::DMat4::IDENTITY.to_cols_array().to_vec();
    assert_eq!(
        serde_json::from_value::<Vec<f64>>(elbow["xform"].clone()).unwrap(),
        identity
    );
    // A stroke from beside the first knot, along the arm (on its surface), to the shoulder.
    let k = merge["knots"][0].as_u64().unwrap() as usize;
    let points: Vec<f32> = serde_json::from_value(elbow["points"].clone()).unwrap();
    let knot = glam::Vec3::from_slice(&points[3 * k..3 * k + 3]);
    let knots_after = |factor: f32| {
        let from = knot + glam::Vec3::X * factor * radii[0];
        let stroke = json!([[from.to_array(), [0.3, 0.0, -0.25]]]);
        let (status, r) = s.post(
            "/api/op",
            &json!({"op": "draw", "curvenet": "/Arm/ElbowNet", "strokes": stroke}),
        );
        assert_eq!(status, 200, "{r}");
        let (_, scene) = s.get("/api/scene?meshes=0");
        let n = net(&scene, "/Arm/ElbowNet")["knots"]
            .as_array()
            .unwrap()
            .len();
        assert_eq!(s.post("/api/undo", &json!({})).0, 200);
        n
    };
    let before = elbow["knots"].as_array().unwrap().len();
    assert_eq!(
        knots_after(0.7),
        before + 1,
        "inside the radius the start merges"
    );
    assert_eq!(knots_after(1.4), before + 2, "outside it a knot is made");
    // Unknown curvenets and a missing argument are refused.
    assert_eq!(s.get("/api/merge-radii?curvenet=/Arm/Nope").0, 422);
    assert_eq!(s.get("/api/merge-radii").0, 400);
}
