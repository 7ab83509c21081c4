//! openusd stays behind the USD edge: no workspace crate but this one may depend on it, so a
//! change of USD library (or of openusd's API) is one crate's business.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use std::process::Command;

const USD_CRATES: &[&str] = &["openusd", "openusd-schemas"];

#[test]
fn only_curvenet_usd_depends_on_openusd() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata is JSON");
    let packages = meta["packages"].as_array().expect("a package list");
    let deps = |p: &serde_json::Value| -> Vec<String> {
        p["dependencies"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|d| d["name"].as_str().map(str::to_string))
            .collect()
    };
    // The edge itself does depend on it: the metadata is read right.
    let usd = packages
        .iter()
        .find(|p| p["name"] == "curvenet-usd")
        .expect("the metadata lists the workspace");
    assert!(deps(usd).iter().any(|d| d == "openusd"));
    let mut offenders = Vec::new();
    for p in packages.iter().filter(|p| p["name"] != "curvenet-usd") {
        for name in deps(p) {
            if USD_CRATES.contains(&name.as_str()) {
                offenders.push(format!("{} → {name}", p["name"]));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "only curvenet-usd may depend on openusd; ask it for typed reads instead: {offenders:?}"
    );
}
