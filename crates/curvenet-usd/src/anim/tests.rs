//! The adjustment keyer against the arm example: keys read back through the stage as samples
//! and transforms, an adjustment another layer defines keeps its samples, and nothing else in
//! the layer changes.

use super::*;
use glam::{DMat4, DQuat, EulerRot};
use std::path::PathBuf;

/// A copy of examples/arm in a fresh directory.
fn arm() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm");
    for entry in std::fs::read_dir(src).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "usda") {
            std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
        }
    }
    let path = dir.path().to_path_buf();
    (dir, path)
}

fn translate(v: DVec3) -> AdjustValues {
    AdjustValues {
        translate: Some(v),
        ..AdjustValues::default()
    }
}

const NEW: NewAdjustment<'static> = NewAdjustment {
    curvenet: "/Arm/ElbowNet",
    knot: 13,
};

#[test]
fn a_new_adjustment_reads_back_as_keyed() {
    let (_dir, arm) = arm();
    let anim = arm.join("anim.usda");
    let before = open_layer(&anim).unwrap().to_text().unwrap();
    let mut layer = open_layer(&anim).unwrap();
    let prim = "/Arm/ElbowNetKnot13Adjust";
    key(
        &mut layer,
        prim,
        Some(NEW),
        None,
        1.0,
        &translate(DVec3::ZERO),
    )
    .unwrap();
    let keyed = AdjustValues {
        translate: Some(DVec3::new(0.0, 0.1, 0.0)),
        rotate: Some(DVec3::new(0.0, 0.0, 90.0)),
        scale: None,
    };
    key(&mut layer, prim, None, None, 24.0, &keyed).unwrap();
    let text = layer.to_text().unwrap();
    // The rest of the layer is as it was: only the new prim's lines are added.
    let added: Vec<&str> = text.lines().filter(|l| !before.contains(l)).collect();
    assert!(
        added.iter().all(|l| !l.contains("SkelAnimation")),
        "{added:?}"
    );
    assert!(
        text.contains("def CurvenetAdjustment \"ElbowNetKnot13Adjust\""),
        "{text}"
    );
    assert!(
        text.contains("double3 xformOp:translate.timeSamples"),
        "{text}"
    );
    assert!(
        text.contains("float3 xformOp:rotateXYZ.timeSamples"),
        "{text}"
    );
    layer.save().unwrap();

    let mut reader = StageReader::open(&arm.join("shot.usda")).unwrap();
    let scene = reader.read_scene().unwrap();
    let a = scene.adjustments.iter().find(|a| a.path == prim).unwrap();
    assert_eq!(scene.curvenets[a.curvenet].path, "/Arm/ElbowNet");
    assert_eq!(a.knot, 13);
    assert_eq!(values_at(&mut reader, prim, 24.0).unwrap(), keyed);
    // Rotate only has its sample at 24, so it holds before it; translate interpolates.
    let half = values_at(&mut reader, prim, 12.5).unwrap();
    assert!(half
        .translate
        .unwrap()
        .abs_diff_eq(DVec3::new(0.0, 0.05, 0.0), 1e-12));
    // USD's rotateXYZ: about X, then Y, then Z — glam's extrinsic XYZ.
    let m = reader.local_transform(prim, 24.0).unwrap();
    let r = DQuat::from_euler(EulerRot::XYZEx, 0.0, 0.0, 90f64.to_radians());
    let want = DMat4::from_rotation_translation(r, DVec3::new(0.0, 0.1, 0.0));
    assert!(m.abs_diff_eq(want, 1e-6), "{m:?}");
    let e = DVec3::new(10.0, 20.0, 30.0);
    key(
        &mut layer,
        prim,
        None,
        None,
        30.0,
        &AdjustValues {
            rotate: Some(e),
            ..AdjustValues::default()
        },
    )
    .unwrap();
    layer.save().unwrap();
    let mut reader = StageReader::open(&arm.join("shot.usda")).unwrap();
    let m = reader.local_transform(prim, 30.0).unwrap();
    let r = DQuat::from_euler(
        EulerRot::XYZEx,
        e.x.to_radians(),
        e.y.to_radians(),
        e.z.to_radians(),
    );
    let want = DMat4::from_rotation_translation(r, DVec3::new(0.0, 0.1, 0.0));
    assert!(m.abs_diff_eq(want, 1e-6), "{m:?}");
}

#[test]
fn a_second_key_at_the_same_time_replaces_it() {
    let (_dir, arm) = arm();
    let mut layer = open_layer(&arm.join("anim_new.usda")).unwrap();
    let prim = "/Arm/ElbowNetKnot13Adjust";
    key(&mut layer, prim, Some(NEW), None, 5.0, &translate(DVec3::X)).unwrap();
    let once = layer.to_text().unwrap();
    key(&mut layer, prim, None, None, 5.0, &translate(DVec3::Y)).unwrap();
    let twice = layer.to_text().unwrap();
    assert_eq!(twice.matches(": (").count(), 1, "one sample: {twice}");
    assert_eq!(once.replace("(1.0, 0.0, 0.0)", "(0.0, 1.0, 0.0)"), twice);
    // A new layer's parents are `over`s: the model defines them.
    assert!(twice.contains("over \"Arm\""), "{twice}");
}

#[test]
fn keying_an_adjustment_another_layer_defines_keeps_its_samples() {
    let (_dir, arm) = arm();
    let shot = arm.join("shot_wire.usda");
    let prim = "/Arm/ElbowTopAdjust";
    let mut reader = StageReader::open(&shot).unwrap();
    let existing = Existing::read(&mut reader, prim).unwrap();
    let mut layer = open_layer(&arm.join("anim_shot.usda")).unwrap();
    key(
        &mut layer,
        prim,
        None,
        Some(&existing),
        30.0,
        &translate(DVec3::new(0.0, 0.2, 0.0)),
    )
    .unwrap();
    layer.save().unwrap();
    let text = std::fs::read_to_string(&shot).unwrap();
    std::fs::write(
        &shot,
        text.replace("@anim_wire.usda@,", "@anim_shot.usda@, @anim_wire.usda@,"),
    )
    .unwrap();
    let mut reader = StageReader::open(&shot).unwrap();
    let name = XFORM_OP_TRANSLATE;
    assert_eq!(
        reader.sample_times(prim, name).unwrap(),
        vec![1.0, 24.0, 30.0, 48.0]
    );
    let at = |r: &mut StageReader, t| values_at(r, prim, t).unwrap().translate.unwrap();
    assert!(at(&mut reader, 24.0).abs_diff_eq(DVec3::new(0.0, 0.12, 0.0), 1e-12));
    assert!(at(&mut reader, 30.0).abs_diff_eq(DVec3::new(0.0, 0.2, 0.0), 1e-12));
    let own = std::fs::read_to_string(arm.join("anim_shot.usda")).unwrap();
    assert!(own.contains("over \"ElbowTopAdjust\""), "{own}");
}

#[test]
fn a_new_op_joins_the_order_where_translate_rotate_scale_puts_it() {
    let mut order = vec![XFORM_OP_SCALE.to_string()];
    insert_op(&mut order, AdjustOp::Rotate);
    insert_op(&mut order, AdjustOp::Translate);
    insert_op(&mut order, AdjustOp::Rotate);
    assert_eq!(
        order,
        [XFORM_OP_TRANSLATE, XFORM_OP_ROTATE_XYZ, XFORM_OP_SCALE]
    );
    let mut order = vec![XFORM_OP_TRANSLATE.to_string(), XFORM_OP_SCALE.to_string()];
    insert_op(&mut order, AdjustOp::Rotate);
    assert_eq!(
        order,
        [XFORM_OP_TRANSLATE, XFORM_OP_ROTATE_XYZ, XFORM_OP_SCALE]
    );
}
