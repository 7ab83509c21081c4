//! A character asset opens as it is and is never rewritten: when the stage's root is a package
//! (`.usdz`) or a binary crate file, saving a new layer writes a stage file beside it
//! (`<layer stem>.stage.usda`) that sublayers the new layers over the asset, and later sessions
//! continue through that file.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_author::Options;
use curvenet_model::Basis;
use curvenet_session::{Op, Session, NO_LAYER_FOR_BINARY, NO_LAYER_FOR_PACKAGE};
use curvenet_usd::layer::LayerFile;
use curvenet_usd::StageReader;
use glam::{DVec3, Vec3};
use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const CESIUM_ROOT: &str = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";

/// CesiumMan (a glTF-converted skinned character nobody here wrote), copied into `dir/asset`.
fn cesium_copy(dir: &Path) -> PathBuf {
    let src = repo().join("../shared/assets/CesiumMan.usdz");
    assert!(
        src.exists(),
        "test asset {} is missing (the shared/ folder sits beside the repository)",
        src.display()
    );
    std::fs::create_dir(dir.join("asset")).unwrap();
    let asset = dir.join("asset/CesiumMan.usdz");
    std::fs::copy(&src, &asset).unwrap();
    asset
}

/// A copy of `examples/arm` in `dir`, with its shot converted to a binary crate file
/// (`shot.usdc`) by the project's own writer.
fn arm_usdc(dir: &Path) -> PathBuf {
    for entry in std::fs::read_dir(repo().join("examples/arm")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "usda") {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    let usdc = dir.join("shot.usdc");
    let text = LayerFile::open(&dir.join("shot.usda")).unwrap();
    curvenet_usd::write::save_layer_atomic(text.layer(), &usdc).unwrap();
    assert_eq!(&std::fs::read(&usdc).unwrap()[..8], b"PXR-USDC");
    usdc
}

/// A file's bytes, hashed (with its length, for the message).
fn fingerprint(path: &Path) -> (usize, u64) {
    let bytes = std::fs::read(path).unwrap();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    (bytes.len(), h.finish())
}

/// Every file under `dir` (recursively) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            out.extend(snapshot(&p));
        } else {
            let bytes = std::fs::read(&p).unwrap();
            out.insert(p, bytes);
        }
    }
    out
}

/// The curvenet's control points as `reader` composes them, if it has the curvenet.
fn points(reader: &mut StageReader, net: &str) -> Option<Vec<Vec3>> {
    let scene = reader.read_scene().unwrap();
    scene
        .curvenets
        .iter()
        .find(|c| c.path == net)
        .map(|c| c.curvenet.points.clone())
}

/// Creates `net` on `mesh` and draws one spline across the diagonal of one of its faces.
fn create_and_draw(session: &mut Session, net: &str, mesh: &str) {
    let probe = session.create(net, mesh, Basis::Bezier).unwrap();
    let face = probe.surface.face(probe.surface.num_faces() / 2).unwrap();
    let to_world = probe.world_to_local.inverse();
    let world = |i: u32| {
        to_world
            .transform_point3(probe.surface.points()[i as usize].as_dvec3())
            .as_vec3()
    };
    let stroke = (world(face[0]), world(face[2]));
    let create = Op::Create {
        curvenet: net.into(),
        mesh: mesh.into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: None,
    };
    session.apply(&create).unwrap();
    let draw = Op::Draw {
        curvenet: net.into(),
        strokes: vec![stroke],
        options: Options::default(),
    };
    session.apply(&draw).unwrap();
}

#[test]
fn a_usdz_character_is_never_rewritten_and_the_stage_file_beside_the_layer_composes_the_edits() {
    let dir = tempfile::tempdir().unwrap();
    let asset = cesium_copy(dir.path());
    std::fs::create_dir(dir.path().join("rig")).unwrap();
    let rig = dir.path().join("rig/rig.usda");
    let stage_file = dir.path().join("rig/rig.stage.usda");
    let asset_before = fingerprint(&asset);
    let before = snapshot(dir.path());
    let net = format!("{CESIUM_ROOT}/LegNet");
    let mesh = format!("{CESIUM_ROOT}/Cesium_Man_2");

    let mut session = Session::open(&asset, Some(&rig)).unwrap();
    assert_eq!(session.edit_stage(), stage_file);
    assert!(session.writes_new_stage());
    create_and_draw(&mut session, &net, &mesh);
    // Before saving, nothing is on disk, and the pending state previews the edit through the
    // stage file as the root.
    assert_eq!(snapshot(dir.path()), before);
    let pending = session.pending_layers().unwrap();
    assert!(pending.iter().any(|(p, _)| p == &stage_file), "{pending:?}");
    let previewed = points(
        &mut StageReader::open_with_overrides(session.edit_stage(), &pending).unwrap(),
        &net,
    )
    .expect("the pending stage shows the new curvenet");
    assert_eq!(previewed.len(), 4, "one bezier spline");

    let written = session.save().unwrap();
    assert_eq!(written, vec![rig.clone(), stage_file.clone()]);
    assert_eq!(
        fingerprint(&asset),
        asset_before,
        "the asset is not rewritten"
    );
    assert_eq!(std::fs::read(&asset).unwrap(), before[&asset]);
    // The stage file: the rig layer over the asset, by relative paths, with the asset's stage
    // metadata.
    let text = std::fs::read_to_string(&stage_file).unwrap();
    let rig_at = text.find("@./rig.usda@").expect(&text);
    let asset_at = text.find("@../asset/CesiumMan.usdz@").expect(&text);
    assert!(rig_at < asset_at, "the rig layer is the stronger: {text}");
    let mut opened = StageReader::open(&stage_file).unwrap();
    let alone = StageReader::open(&asset).unwrap();
    assert_eq!(opened.time_range(), alone.time_range());
    assert_eq!(opened.default_prim(), alone.default_prim());
    assert_eq!(
        opened.root_metadata_token("upAxis"),
        alone.root_metadata_token("upAxis")
    );
    assert_eq!(points(&mut opened, &net), Some(previewed.clone()));
    assert!(opened
        .read_scene()
        .unwrap()
        .meshes
        .iter()
        .any(|m| m.path == mesh));

    // A second session on the asset with the same layer continues through the stage file: it
    // sees the curvenet, and saving writes only the rig layer.
    let stage_text = std::fs::read(&stage_file).unwrap();
    let mut again = Session::open(&asset, Some(&rig)).unwrap();
    assert_eq!(again.edit_stage(), stage_file);
    assert!(!again.writes_new_stage());
    let slide = Op::Slide {
        curvenet: net.clone(),
        knot: 0,
        by: Vec3::new(0.0, 0.0, 0.002),
    };
    again.apply(&slide).unwrap();
    let written = again.save().unwrap();
    assert_eq!(written.len(), 1, "{written:?}");
    assert!(written[0].ends_with("rig/rig.usda"), "{written:?}");
    assert_eq!(std::fs::read(&stage_file).unwrap(), stage_text);
    assert_eq!(fingerprint(&asset), asset_before);
    let slid = points(&mut StageReader::open(&stage_file).unwrap(), &net).unwrap();
    assert_ne!(slid[0], previewed[0]);

    // A session opened on the stage file itself is an ordinary session on a text root.
    let mut direct = Session::open(&stage_file, Some(&rig)).unwrap();
    assert_eq!(direct.edit_stage(), stage_file);
    assert!(!direct.writes_new_stage());
    assert!(direct.load(&net).is_ok());
    direct.apply(&slide).unwrap();
    direct.save().unwrap();
    assert_eq!(fingerprint(&asset), asset_before);
}

#[test]
fn a_usdz_cannot_be_the_edit_layer_but_can_be_the_stage() {
    let dir = tempfile::tempdir().unwrap();
    let asset = cesium_copy(dir.path());
    let before = snapshot(dir.path());
    let no_layer = Session::open(&asset, None).err().unwrap().to_string();
    assert!(no_layer.contains(NO_LAYER_FOR_PACKAGE), "{no_layer}");
    let as_layer = Session::open(&asset, Some(&dir.path().join("rig.usdz")))
        .err()
        .unwrap()
        .to_string();
    assert!(
        as_layer.contains("a .usdz cannot be edited in place"),
        "{as_layer}"
    );
    // The package as the stage, with a layer to write: opens.
    assert!(Session::open(&asset, Some(&dir.path().join("rig.usda"))).is_ok());
    assert_eq!(snapshot(dir.path()), before);
}

#[test]
fn a_usdc_root_is_never_rewritten_and_the_stage_file_sublayers_both_new_layers() {
    let dir = tempfile::tempdir().unwrap();
    let shot = arm_usdc(dir.path());
    let shot_before = fingerprint(&shot);
    let rig = dir.path().join("rig_new.usda");
    let anim = dir.path().join("anim_new.usda");
    let stage_file = dir.path().join("rig_new.stage.usda");
    let before = snapshot(dir.path());

    // Without a layer a rig edit would go into the asset itself: refused, naming the way out.
    let no_layer = Session::open(&shot, None)
        .unwrap()
        .apply(&Op::Slide {
            curvenet: "/Arm/ElbowNet".into(),
            knot: 0,
            by: Vec3::new(0.0, 0.01, 0.0),
        })
        .unwrap_err()
        .to_string();
    assert!(no_layer.contains(NO_LAYER_FOR_BINARY), "{no_layer}");
    let mut session = Session::open(&shot, Some(&rig))
        .unwrap()
        .with_anim_layer(&anim)
        .unwrap();
    assert_eq!(session.edit_stage(), stage_file);
    let slide = Op::Slide {
        curvenet: "/Arm/ElbowNet".into(),
        knot: 0,
        by: Vec3::new(0.05, 0.0, 0.0),
    };
    session.apply(&slide).unwrap();
    let adjust = Op::Adjust {
        curvenet: "/Arm/ElbowNet".into(),
        knot: 13,
        time: 24.0,
        translate: Some(DVec3::new(0.0, 0.05, 0.0)),
        rotate: None,
        scale: None,
    };
    let keyed = session.apply(&adjust).unwrap();
    let prim = keyed.to_json()["adjusted"].as_str().unwrap().to_string();
    let edited = session.load("/Arm/ElbowNet").unwrap().net.curvenet().points[0];
    let pending = session.pending_layers().unwrap();
    let mut preview = StageReader::open_with_overrides(session.edit_stage(), &pending).unwrap();
    assert_eq!(points(&mut preview, "/Arm/ElbowNet").unwrap()[0], edited);
    assert_eq!(snapshot(dir.path()), before, "nothing written before save");

    let written = session.save().unwrap();
    assert_eq!(written, vec![rig.clone(), anim.clone(), stage_file.clone()]);
    assert_eq!(
        fingerprint(&shot),
        shot_before,
        "the .usdc is not rewritten"
    );
    let text = std::fs::read_to_string(&stage_file).unwrap();
    let at = |s: &str| text.find(s).expect(&text);
    assert!(at("@./anim_new.usda@") < at("@./rig_new.usda@"), "{text}");
    assert!(at("@./rig_new.usda@") < at("@./shot.usdc@"), "{text}");
    let mut saved = StageReader::open(&stage_file).unwrap();
    assert_eq!(
        saved.time_range(),
        StageReader::open(&shot).unwrap().time_range()
    );
    assert_eq!(points(&mut saved, "/Arm/ElbowNet").unwrap()[0], edited);
    assert_eq!(
        saved.sample_times(&prim, "xformOp:translate").unwrap(),
        [24.0]
    );
}

#[test]
fn an_animation_layer_new_to_a_usdc_root_gets_a_stage_file_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let shot = arm_usdc(dir.path());
    let shot_before = fingerprint(&shot);
    let anim = dir.path().join("anim_shot.usda");
    let stage_file = dir.path().join("anim_shot.stage.usda");
    // No rig layer given: rig edits would go to the root itself (in the stack already).
    let mut session = Session::open(&shot, None)
        .unwrap()
        .with_anim_layer(&anim)
        .unwrap();
    assert_eq!(session.edit_stage(), stage_file);
    let adjust = Op::Adjust {
        curvenet: "/Arm/ElbowNet".into(),
        knot: 13,
        time: 24.0,
        translate: Some(DVec3::new(0.0, 0.05, 0.0)),
        rotate: None,
        scale: None,
    };
    session.apply(&adjust).unwrap();
    let written = session.save().unwrap();
    assert_eq!(written, vec![anim.clone(), stage_file.clone()]);
    assert_eq!(fingerprint(&shot), shot_before);
    // Reopened the same way, the session continues through that stage file.
    let again = Session::open(&shot, None)
        .unwrap()
        .with_anim_layer(&anim)
        .unwrap();
    assert_eq!(again.edit_stage(), stage_file);
    assert!(!again.writes_new_stage());
    assert_eq!(again.scene().adjustments.len(), 1, "the one keyed");
}

#[test]
fn a_file_in_the_stage_files_place_that_does_not_sublayer_the_asset_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let shot = arm_usdc(dir.path());
    let rig = dir.path().join("rig_new.usda");
    let stage_file = dir.path().join("rig_new.stage.usda");
    std::fs::write(&stage_file, "#usda 1.0\n").unwrap();
    let before = snapshot(dir.path());
    let err = Session::open(&shot, Some(&rig)).err().unwrap().to_string();
    assert!(err.contains("rig_new.stage.usda"), "{err}");
    assert!(err.contains("does not sublayer"), "{err}");
    assert_eq!(snapshot(dir.path()), before);

    // One that appears between opening and saving is not overwritten either, and nothing is
    // written.
    std::fs::remove_file(&stage_file).unwrap();
    let mut session = Session::open(&shot, Some(&rig)).unwrap();
    let slide = Op::Slide {
        curvenet: "/Arm/ElbowNet".into(),
        knot: 0,
        by: Vec3::new(0.05, 0.0, 0.0),
    };
    session.apply(&slide).unwrap();
    std::fs::write(&stage_file, "#usda 1.0\n").unwrap();
    let before = snapshot(dir.path());
    let err = session.save().err().unwrap().to_string();
    assert!(err.contains("not overwriting"), "{err}");
    assert_eq!(snapshot(dir.path()), before);
}
