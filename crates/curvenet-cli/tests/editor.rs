//! The editor writes what the CLI writes: each operation sent to `curvenet edit`'s API and saved
//! gives the same bytes as the authoring verb with the same arguments, run by this package's
//! binary on another copy of the arm example.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_editor::{Config, Server, TOKEN_HEADER};
use serde_json::{json, Value};
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn copy_arm() -> tempfile::TempDir {
    curvenet_testkit::example_copy("arm")
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into()
}

/// Runs `ops` through an in-process editor over `dir` and saves.
fn edit_in_editor(dir: &Path, layer: &str, ops: &[Value]) {
    let requests: Vec<(&str, Value)> = ops.iter().map(|op| ("/api/op", op.clone())).collect();
    edit_in_editor_with(dir, layer, None, &requests);
}

/// Posts each (path, body) to an in-process editor over `dir` (with `anim` as its animation
/// layer), then saves; the answers.
fn edit_in_editor_with(
    dir: &Path,
    layer: &str,
    anim: Option<&str>,
    requests: &[(&str, Value)],
) -> Vec<Value> {
    let (stage, layer) = (dir.join("shot.usda"), Some(dir.join(layer)));
    let (port, token) = Server::spawn(Config {
        stage,
        layer,
        anim_layer: anim.map(|a| dir.join(a)),
        port: 0,
    })
    .unwrap();
    let agent = agent();
    let post = |path: &str, body: &Value| {
        let mut r = agent
            .post(format!("http://127.0.0.1:{port}{path}"))
            .header(TOKEN_HEADER, &token)
            .send(body.to_string().as_bytes())
            .unwrap();
        let status = r.status().as_u16();
        let text = r.body_mut().read_to_string().unwrap();
        assert_eq!(status, 200, "{path} {body}: {text}");
        serde_json::from_str::<Value>(&text).unwrap()
    };
    let answers = requests
        .iter()
        .map(|(path, body)| post(path, body))
        .collect();
    post("/api/save", &json!({}));
    answers
}

fn cli(dir: &Path, layer: &str, args: &[&str]) {
    run_cli(dir, &[args, &["--layer", layer]].concat());
}

/// `curvenet VERB shot.usda REST...` in `dir`, which must succeed.
fn run_cli(dir: &Path, args: &[&str]) {
    let (verb, rest) = args.split_first().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_curvenet"))
        .current_dir(dir)
        .args([verb, &"shot.usda"])
        .args(rest)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "curvenet {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Same operations both ways, then every file of the two copies compared byte for byte.
fn same_bytes(layer: &str, ops: &[(Value, &[&str])]) {
    let (a, b) = (copy_arm(), copy_arm());
    let editor_ops: Vec<Value> = ops.iter().map(|(op, _)| op.clone()).collect();
    edit_in_editor(a.path(), layer, &editor_ops);
    for (_, args) in ops {
        cli(b.path(), layer, args);
    }
    assert!(b.path().join(layer).exists());
    same_files(a.path(), b.path(), &format!("{ops:?}"));
}

/// Every file of `b` has the bytes it has in `a`.
fn same_files(a: &Path, b: &Path, after: &str) {
    let names: Vec<PathBuf> = std::fs::read_dir(b)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    for p in names {
        let name = p.file_name().unwrap();
        let (x, y) = (std::fs::read(a.join(name)), std::fs::read(&p).unwrap());
        assert_eq!(
            String::from_utf8_lossy(&x.unwrap()),
            String::from_utf8_lossy(&y),
            "{name:?} differs after {after}"
        );
    }
}

#[test]
fn an_adjust_and_a_gizmo_drag_write_the_bytes_the_cli_writes() {
    let (a, b) = (copy_arm(), copy_arm());
    let rig = std::fs::read(a.path().join("rig.usda")).unwrap();
    let anim = "anim_shot.usda";
    // 30° about world z, as three.js sends a quaternion: [x, y, z, w].
    let half = 15f64.to_radians();
    let turn = json!([0.0, 0.0, half.sin(), half.cos()]);
    let answers = edit_in_editor_with(
        a.path(),
        "rig.usda",
        Some(anim),
        &[
            (
                "/api/op",
                json!({"op": "adjust", "curvenet": NET, "knot": 13, "time": 1, "translate": [0, 0, 0]}),
            ),
            (
                "/api/op",
                json!({"op": "adjust-drag", "curvenet": NET, "knot": 13, "time": 24, "by": [0.0, 0.08, 0.03], "turn": turn}),
            ),
            ("/api/undo", json!({})),
            ("/api/redo", json!({})),
        ],
    );
    // The drag was keyed in the knot's frame, which the bent elbow turns at frame 24.
    let key = &answers[1]["result"];
    let xyz = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .collect()
    };
    let (translate, rotate) = (xyz(&key["translate"]), xyz(&key["rotate"]));
    assert!((translate[1] - 0.08).abs() > 0.01, "{translate:?}");
    assert_eq!(key["adjusted"], "/Arm/ElbowNetKnot13Adjust");
    let history = &answers[3]["status"]["history"];
    assert_eq!(
        history[1]["op"], "adjust",
        "a drag is recorded as its key: {history}"
    );
    let comma = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let (t, r) = (comma(&translate), comma(&rotate));
    for (time, values) in [
        ("1", vec!["--translate", "0,0,0"]),
        ("24", vec!["--translate", &t, "--rotate", &r]),
    ] {
        let knot = ["adjust", NET, "--knot", "13", "--time", time];
        let anim_layer = ["--anim-layer", anim];
        run_cli(b.path(), &[&knot[..], &values, &anim_layer].concat());
    }
    same_files(a.path(), b.path(), "adjust");
    assert!(a.path().join(anim).exists());
    assert_eq!(
        std::fs::read(a.path().join("rig.usda")).unwrap(),
        rig,
        "the rig layer is not written"
    );
}

const NET: &str = "/Arm/ElbowNet";

/// `curvenet edit` running in `dir`, stopped when dropped (also when an assertion fails); the
/// URL's base and token.
struct Editor(std::process::Child);

impl Drop for Editor {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn_editor(dir: &Path) -> (Editor, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_curvenet"))
        .args([
            "edit",
            "shot.usda",
            "--layer",
            "rig.usda",
            "--no-open",
            "--port",
            "0",
        ])
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let (base, token) = line.trim().split_once("/?token=").unwrap();
    (Editor(child), base.to_string(), token.to_string())
}

#[test]
fn each_operation_writes_the_bytes_the_cli_writes() {
    let cases: Vec<(Value, &[&str])> = vec![
        (
            json!({"op": "draw", "curvenet": NET, "strokes": [[[0.6, 0.25, 0.0], [1.5, 0.25, 0.0]]]}),
            &["draw", NET, "--from", "0.6,0.25,0", "--to", "1.5,0.25,0"],
        ),
        (
            json!({"op": "split", "curvenet": NET, "spline": 2, "at": 0.5}),
            &["split", NET, "--spline", "2", "--at", "0.5"],
        ),
        (
            json!({"op": "slide", "curvenet": NET, "knot": 3, "by": [0.0, 0.02, 0.0]}),
            &["slide", NET, "--knot", "3", "--by", "0,0.02,0"],
        ),
        (
            json!({"op": "delete-spline", "curvenet": NET, "splines": [3, 4]}),
            &["delete-spline", NET, "--spline", "3,4"],
        ),
        (
            json!({"op": "merge", "curvenet": NET, "knots": [3, 13]}),
            &["merge", NET, "--knots", "3,13"],
        ),
        (
            json!({"op": "separate", "curvenet": NET, "knot": 3}),
            &["separate", NET, "--knot", "3"],
        ),
        (
            json!({"op": "mirror", "curvenet": NET, "splines": [0]}),
            &["mirror", NET, "--splines", "0"],
        ),
        (
            json!({"op": "bind", "curvenet": NET, "knots": [2], "joints": [{"joint": "shoulder", "weight": 0.3}, {"joint": "shoulder/elbow", "weight": 0.7}]}),
            &[
                "bind",
                NET,
                "--knots",
                "2",
                "--joint",
                "shoulder=0.3",
                "--joint",
                "shoulder/elbow=0.7",
            ],
        ),
        (
            json!({"op": "unbind", "curvenet": NET, "knots": [0, 1]}),
            &["unbind", NET, "--knots", "0,1"],
        ),
        (
            json!({"op": "set", "curvenet": NET, "values": {"curvenet:envelope": 0.5, "curvenet:order": 2, "curvenet:wire:splineScales": [1, 0.5]}}),
            &[
                "set",
                NET,
                "curvenet:wire:splineScales=[1,0.5]",
                "curvenet:order=2",
                "curvenet:envelope=0.5",
            ],
        ),
        (json!({"op": "delete", "curvenet": NET}), &["delete", NET]),
    ];
    for case in cases {
        same_bytes("rig.usda", &[case]);
    }
}

#[test]
fn a_sequence_on_a_new_layer_writes_the_bytes_the_cli_writes() {
    let net = "/Arm/NewNet";
    same_bytes(
        "rig_new.usda",
        &[
            (
                json!({"op": "create", "curvenet": net, "mesh": "/Arm/Mesh", "deformer": "wire"}),
                &["create", net, "--mesh", "/Arm/Mesh", "--deformer", "wire"],
            ),
            (
                json!({"op": "set", "curvenet": net, "values": {"curvenet:wire:scale": 2, "curvenet:deformer": "wire"}}),
                &[
                    "set",
                    net,
                    "curvenet:wire:scale=2",
                    "curvenet:deformer=wire",
                ],
            ),
            (
                json!({"op": "draw", "curvenet": net, "strokes": [[[0.6, 0.0, 0.25], [1.5, 0.0, 0.25]]]}),
                &["draw", net, "--from", "0.6,0,0.25", "--to", "1.5,0,0.25"],
            ),
            (
                json!({"op": "draw", "curvenet": net, "strokes": [[[1.5, 0.0, 0.25], [2.4, 0.0, 0.25]]]}),
                &["draw", net, "--from", "1.5,0,0.25", "--to", "2.4,0,0.25"],
            ),
            (
                json!({"op": "bind", "curvenet": net, "knots": [0], "joints": [{"joint": "shoulder"}]}),
                &["bind", net, "--knots", "0", "--joint", "shoulder"],
            ),
            (
                json!({"op": "split", "curvenet": net, "spline": 1, "at": 0.25}),
                &["split", net, "--spline", "1", "--at", "0.25"],
            ),
        ],
    );
}

#[test]
fn deleting_and_making_a_curvenet_again_writes_the_bytes_the_cli_writes() {
    same_bytes(
        "rig.usda",
        &[
            (json!({"op": "delete", "curvenet": NET}), &["delete", NET]),
            (
                json!({"op": "create", "curvenet": NET, "mesh": "/Arm/Mesh", "restPose": "preceding"}),
                &[
                    "create",
                    NET,
                    "--mesh",
                    "/Arm/Mesh",
                    "--rest-pose",
                    "preceding",
                ],
            ),
            (
                json!({"op": "draw", "curvenet": NET, "strokes": [[[0.6, 0.0, 0.25], [1.5, 0.0, 0.25]]]}),
                &["draw", NET, "--from", "0.6,0,0.25", "--to", "1.5,0,0.25"],
            ),
        ],
    );
}

#[test]
fn curvenet_edit_prints_its_url_and_serves() {
    let dir = copy_arm();
    let (_editor, base, token) = spawn_editor(dir.path());
    let url = format!("{base}/?token={token}");
    assert!(base.starts_with("http://127.0.0.1:"), "{url}");
    let mut r = agent()
        .get(format!("{base}/api/status"))
        .header(TOKEN_HEADER, &token)
        .call()
        .unwrap();
    let status: Value = serde_json::from_str(&r.body_mut().read_to_string().unwrap()).unwrap();
    assert_eq!(status["dirty"], json!(false), "{status}");
}

#[test]
fn a_refused_operation_answers_the_cli_message() {
    let (a, b) = (copy_arm(), copy_arm());
    let (_editor, base, token) = spawn_editor(a.path());
    let cases: [(Value, &[&str]); 2] = [
        (
            json!({"op": "merge", "curvenet": NET, "knots": [0, 1]}),
            &["merge", "shot.usda", NET, "--knots", "0,1"],
        ),
        (
            json!({"op": "bind", "curvenet": NET, "knots": [0], "joints": [{"joint": "nope"}]}),
            &["bind", "shot.usda", NET, "--knots", "0", "--joint", "nope"],
        ),
    ];
    for (op, args) in cases {
        let mut r = agent()
            .post(format!("{base}/api/op"))
            .header(TOKEN_HEADER, &token)
            .send(op.to_string().as_bytes())
            .unwrap();
        assert_eq!(r.status().as_u16(), 422);
        let answer: Value = serde_json::from_str(&r.body_mut().read_to_string().unwrap()).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_curvenet"))
            .current_dir(b.path())
            .args(args)
            .args(["--layer", "rig.usda"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            stderr.trim(),
            format!("curvenet: error: {}", answer["error"].as_str().unwrap())
        );
    }
}
