//! `GET /api/reach` over HTTP on a copy of the arm example: the region the settings panel shows
//! while a profile curvenet's reach is edited — derived, an explicit distance, no limit — and
//! that what lies outside it is exactly what the deformer leaves where skinning puts it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use serde_json::{json, Value};
use std::path::PathBuf;

mod common;
use common::{copy_arm, Running};

const NET: &str = "/Arm/ElbowNet";

fn start(stage: PathBuf, layer: PathBuf) -> Running {
    Running::start(stage, Some(layer), None)
}

impl Running {
    /// The answer for `query` (after `?curvenet=…`), which must be 200.
    fn reach(&self, query: &str) -> Value {
        let (status, v) = self.get(&format!("/api/reach?curvenet=%2FArm%2FElbowNet{query}"));
        assert_eq!(status, 200, "{query}: {v}");
        v
    }

    /// The arm mesh's points in frame `query` (`t=24&pose=skinning`), local space.
    fn mesh_points(&self, query: &str) -> Vec<[f32; 3]> {
        let (status, bytes) = self.get_bytes(&format!("/api/frame?{query}"));
        assert_eq!(status, 200);
        let n = u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize;
        let header: Value = serde_json::from_slice(&bytes[4..4 + n]).unwrap();
        let data = &bytes[(4 + n + 3) & !3..];
        let s = header["segments"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["path"] == "/Arm/Mesh")
            .unwrap();
        let (offset, count) = (
            s["offset"].as_u64().unwrap() as usize,
            s["count"].as_u64().unwrap() as usize,
        );
        (0..count)
            .map(|i| {
                std::array::from_fn(|k| {
                    let at = 4 * (offset + 3 * i + k);
                    f32::from_le_bytes(data[at..at + 4].try_into().unwrap())
                })
            })
            .collect()
    }
}

/// The vertices an answer's runs name, checking the runs are ascending, apart and in range.
fn inside(answer: &Value) -> Vec<u32> {
    let n = answer["points"].as_u64().unwrap() as u32;
    let runs: Vec<u32> = answer["inside"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    assert_eq!(runs.len() % 2, 0, "{answer}");
    let mut out = Vec::new();
    let mut end = None;
    for r in runs.chunks(2) {
        assert!(r[1] > 0, "an empty run: {answer}");
        assert!(
            end.is_none_or(|e| r[0] > e),
            "runs touch or overlap: {answer}"
        );
        assert!(r[0] + r[1] <= n, "{answer}");
        out.extend(r[0]..r[0] + r[1]);
        end = Some(r[0] + r[1]);
    }
    assert_eq!(out.len() as u64, answer["count"].as_u64().unwrap());
    out
}

/// The arm's rest points and the curvenet's curves (world = local on the arm), as
/// `GET /api/scene` lists them.
fn rest_and_curves(s: &Running) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (_, scene) = s.get("/api/scene");
    let f = |v: &Value| v.as_f64().unwrap();
    let points: Vec<f64> = scene["meshes"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    let net = scene["curvenets"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["path"] == NET)
        .unwrap();
    assert_eq!(net["settings"]["basis"], "bezier");
    let pool: Vec<f64> = net["points"].as_array().unwrap().iter().map(f).collect();
    let p = |i: &Value| {
        let i = i.as_u64().unwrap() as usize;
        [pool[3 * i], pool[3 * i + 1], pool[3 * i + 2]]
    };
    let mut curve = Vec::new();
    for spline in net["splines"].as_array().unwrap() {
        let c: Vec<[f64; 3]> = spline.as_array().unwrap().iter().map(p).collect();
        for i in 0..=200 {
            let t = f64::from(i) / 200.0;
            let u = 1.0 - t;
            let w = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            curve.push(std::array::from_fn(|k| {
                (0..4).map(|j| w[j] * c[j][k]).sum::<f64>()
            }));
        }
    }
    let rest = points.chunks(3).map(|q| [q[0], q[1], q[2]]).collect();
    (rest, curve)
}

fn distance_to(curve: &[[f64; 3]], p: [f64; 3]) -> f64 {
    curve
        .iter()
        .map(|c| (0..3).map(|k| (c[k] - p[k]).powi(2)).sum::<f64>())
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

#[test]
fn the_reach_region_is_derived_explicit_or_the_whole_mesh() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), dir.path().join("rig.usda"));
    let (rest, curve) = rest_and_curves(&s);
    let n = rest.len();

    // The curvenet's own setting, the fallback 0: derived. One connected part (the top line
    // joins the three rings) spanning the arm from x = 0.6 to 2.4: it reaches half its extent.
    let own = s.reach("");
    assert_eq!(own["mesh"], "/Arm/Mesh");
    assert_eq!(own["reach"], "derived", "{own}");
    assert_eq!(own["distance"], json!(0.0));
    assert_eq!(own["points"], json!(n));
    let radius = own["radius"].as_f64().unwrap();
    let (lo, hi) = (0.6f64, 2.4f64);
    let half_extent = 0.5 * ((hi - lo).powi(2) + 2.0 * 0.5f64.powi(2)).sqrt();
    assert!(
        (radius - half_extent).abs() < 0.03,
        "{radius} against {half_extent}"
    );
    // A typed 0 is the same as the setting it is.
    assert_eq!(s.reach("&distance=0"), own);
    let derived = inside(&own);
    for (v, p) in rest.iter().enumerate() {
        let d = distance_to(&curve, *p);
        let listed = derived.binary_search(&(v as u32)).is_ok();
        assert!(
            listed == (d <= radius) || (d - radius).abs() < 0.15 * radius,
            "vertex {v} at {d} from the curves, reach {radius}: inside {listed}"
        );
    }

    // An explicit distance, smaller: fewer points, the ones within it of the curves (the field
    // samples the curves a quarter radius apart, so exact to within 1/8 of the radius).
    let near = s.reach("&distance=0.2");
    assert_eq!(near["reach"], "distance", "{near}");
    assert_eq!(near["radius"], json!(f64::from(0.2f32)));
    let close = inside(&near);
    assert!(
        !close.is_empty() && close.len() < derived.len(),
        "{} of {} inside 0.2, {} derived",
        close.len(),
        n,
        derived.len()
    );
    for (v, p) in rest.iter().enumerate() {
        let d = distance_to(&curve, *p);
        let listed = close.binary_search(&(v as u32)).is_ok();
        if d <= 0.2 * 7.0 / 8.0 {
            assert!(listed, "vertex {v} at {d} from the curves is within 0.2");
        } else if d > 0.2 {
            assert!(!listed, "vertex {v} at {d} from the curves is beyond 0.2");
        }
    }

    // No limit: the whole mesh, no radius.
    let all = s.reach("&distance=inf");
    assert_eq!(all["reach"], "unlimited", "{all}");
    assert_eq!(all["radius"], Value::Null);
    assert_eq!(all["distance"], "inf");
    assert_eq!(all["inside"], json!([0, n]));
    assert_eq!(all["count"], json!(n));

    // Values a reader refuses, as `set` refuses them; a request without a curvenet; a method.
    for bad in ["-1", "abc", "nan"] {
        let (status, e) = s.get(&format!(
            "/api/reach?curvenet=%2FArm%2FElbowNet&distance={bad}"
        ));
        assert_eq!(status, 422, "{bad}: {e}");
        let message = e["error"].as_str().unwrap();
        assert!(
            message.starts_with("curvenet:profile:dropoffDistance") && !message.contains('\n'),
            "{message}"
        );
    }
    let (status, e) = s.get("/api/reach?curvenet=%2FArm%2FMesh");
    assert_eq!(status, 422, "{e}");
    assert_eq!(s.get("/api/reach").0, 400);
    assert_eq!(s.post("/api/reach", &json!({})).0, 405);
}

#[test]
fn outside_the_region_the_deformed_frame_is_the_skinned_one_bit_for_bit() {
    let dir = copy_arm();
    let s = start(dir.path().join("shot.usda"), dir.path().join("rig.usda"));
    // A set reach is what the region shows when no distance is asked for, on the pending state.
    let (status, r) = s.post(
        "/api/op",
        &json!({"op": "set", "curvenet": NET, "values": {"curvenet:profile:dropoffDistance": 0.3}}),
    );
    assert_eq!(status, 200, "{r}");
    let own = s.reach("");
    assert_eq!(own["reach"], "distance", "{own}");
    assert_eq!(own["distance"], json!(0.3));
    assert_eq!(own, s.reach("&distance=0.3"));
    let region = inside(&own);
    let n = own["points"].as_u64().unwrap() as usize;
    assert!(region.len() < n, "{own}");
    // Frame 24 bends the elbow: outside the region, the profile deformer (layered on skinning)
    // leaves every point exactly where skinning put it, and inside it moves some.
    let deformed = s.mesh_points("t=24");
    let skinned = s.mesh_points("t=24&pose=skinning");
    let mut moved_inside = 0;
    for v in 0..n {
        let same = deformed[v].map(f32::to_bits) == skinned[v].map(f32::to_bits);
        if region.binary_search(&(v as u32)).is_ok() {
            moved_inside += usize::from(!same);
        } else {
            assert!(same, "vertex {v}, outside the reach, moved");
        }
    }
    assert!(moved_inside > 0);
}
