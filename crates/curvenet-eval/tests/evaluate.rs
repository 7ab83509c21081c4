//! The evaluator on real and generated stages: properties skinning must have whatever the rig.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_eval::{Deformed, Evaluator};
use glam::{DMat4, DVec3, Vec3};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn asset(name: &str) -> PathBuf {
    let p = repo().join("../shared/assets").join(name);
    assert!(
        p.exists(),
        "test asset {} is missing (the shared/ folder sits beside the repository)",
        p.display()
    );
    p
}

fn arm() -> PathBuf {
    repo().join("examples/arm/shot.usda")
}

fn diagonal(points: &[Vec3]) -> f32 {
    curvenet_geom::Aabb::from_points(points).diagonal()
}

fn max_dist(a: &[Vec3], b: &[Vec3]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f32::max)
}

fn mesh_points(eval: &mut Evaluator, t: f64) -> Vec<Vec3> {
    let frame = eval.evaluate(t).unwrap();
    frame
        .prims
        .into_iter()
        .find(|(d, _, _)| matches!(d, Deformed::Mesh(_)))
        .unwrap()
        .1
}

#[test]
fn cesium_man_evaluates_every_frame_and_moves() {
    let mut eval = Evaluator::open(&asset("CesiumMan.usdz")).unwrap();
    let frames = eval.default_frames().unwrap();
    assert_eq!(frames.len(), 48);
    let rest = eval.scene().meshes[0].mesh.points.clone();
    let d = diagonal(&rest);
    let first = mesh_points(&mut eval, frames[0]);
    for &t in &frames {
        let p = mesh_points(&mut eval, t);
        assert_eq!(p.len(), rest.len());
        assert!(p.iter().all(|v| v.is_finite()));
        // Skinning moves limbs, not the whole character off to infinity.
        assert!((diagonal(&p) - d).abs() < 0.5 * d);
    }
    assert!(max_dist(&first, &mesh_points(&mut eval, 24.0)) > 0.01 * d);
}

#[test]
fn rest_pose_leaves_the_arm_unchanged() {
    // Frame 1 of the arm example animates every joint to its rest transform, and bind = rest:
    // skinning is the identity, and so is the profile deformer layered on it (its curvenet is
    // posed as drawn).
    for shot in ["shot_skin.usda", "shot.usda"] {
        let mut eval = Evaluator::open(&repo().join("examples/arm").join(shot)).unwrap();
        let rest = eval.scene().meshes[0].mesh.points.clone();
        let p = mesh_points(&mut eval, 1.0);
        let err = max_dist(&p, &rest) / diagonal(&rest);
        eprintln!("{shot}: frame 1 is {err:.3e} D from rest");
        assert!(err <= 1e-6, "{shot}: {err:e} D");
    }
}

/// A layer over the arm shot that sets the curvenet's envelope (and anything else in `extra`).
fn arm_with(dir: &Path, name: &str, body: &str) -> PathBuf {
    let layer = dir.join(name);
    std::fs::write(
        &layer,
        format!(
            "#usda 1.0\n(\n    subLayers = [@{}@]\n    startTimeCode = 1\n    endTimeCode = 48\n)\n\
             over \"Arm\"\n{{\n    over \"ElbowNet\"\n    {{\n{body}\n    }}\n}}\n",
            arm().display()
        ),
    )
    .unwrap();
    layer
}

#[test]
fn the_profile_deformer_layers_on_skinning_scaled_by_its_envelope() {
    let dir = tempfile::tempdir().unwrap();
    let mut skin = Evaluator::open(&repo().join("examples/arm/shot_skin.usda")).unwrap();
    let mut full = Evaluator::open(&arm()).unwrap();
    let half = arm_with(
        dir.path(),
        "half.usda",
        "        float curvenet:envelope = 0.5",
    );
    let mut half = Evaluator::open(&half).unwrap();
    let d = diagonal(&skin.scene().meshes[0].mesh.points);
    for t in [12.0, 24.0, 36.0] {
        let (s, f, h) = (
            mesh_points(&mut skin, t),
            mesh_points(&mut full, t),
            mesh_points(&mut half, t),
        );
        assert!(f.iter().all(|p| p.is_finite()));
        // The elbow bends: the curvenet reshapes the skinned arm...
        assert!(max_dist(&s, &f) > 1e-3 * d, "frame {t}");
        // ...and half the envelope is half the way.
        let midway: Vec<Vec3> = s.iter().zip(&f).map(|(a, b)| (*a + *b) * 0.5).collect();
        assert!(max_dist(&h, &midway) < 1e-6 * d, "frame {t}");
    }
}

#[test]
fn a_profile_curvenet_that_cannot_bind_is_named() {
    let dir = tempfile::tempdir().unwrap();
    // Every control point lifted 5 units off the 0.5-unit-wide arm.
    let eval = Evaluator::open(&arm()).unwrap();
    let points: Vec<String> = eval.scene().curvenets[0]
        .curvenet
        .points
        .iter()
        .map(|p| format!("({}, {}, {})", p.x, p.y + 5.0, p.z))
        .collect();
    let far = arm_with(
        dir.path(),
        "far.usda",
        &format!("        point3f[] points = [{}]", points.join(", ")),
    );
    let e = Evaluator::open(&far).err().unwrap().to_string();
    assert!(
        e.contains("far.usda") && e.contains("/Arm/ElbowNet.points") && e.contains("/Arm/Mesh"),
        "{e}"
    );
    assert!(e.contains("cut:") && e.contains("from the surface"), "{e}");
}

#[test]
fn moving_the_skeleton_moves_the_mesh_rigidly() {
    let dir = tempfile::tempdir().unwrap();
    let layer = dir.path().join("moved.usda");
    std::fs::write(
        &layer,
        format!(
            "#usda 1.0\n(\n    subLayers = [@{}@]\n)\nover \"Arm\"\n{{\n    over \"Skel\"\n    {{\n        \
             double3 xformOp:translate = (1, -2, 0.5)\n        float3 xformOp:rotateXYZ = (0, 0, 90)\n        \
             uniform token[] xformOpOrder = [\"xformOp:translate\", \"xformOp:rotateXYZ\"]\n    }}\n}}\n",
            arm().display()
        ),
    )
    .unwrap();
    let mut moved = Evaluator::open(&layer).unwrap();
    let mut plain = Evaluator::open(&arm()).unwrap();
    let motion = DMat4::from_translation(DVec3::new(1.0, -2.0, 0.5))
        * DMat4::from_rotation_z(90f64.to_radians());
    for t in [1.0, 20.0, 33.0] {
        let a = mesh_points(&mut plain, t);
        let b = mesh_points(&mut moved, t);
        let expected: Vec<Vec3> = a
            .iter()
            .map(|p| motion.transform_point3(p.as_dvec3()).as_vec3())
            .collect();
        let err = max_dist(&b, &expected) / diagonal(&a);
        assert!(err <= 1e-5, "frame {t}: {err:e} D");
    }
}

#[test]
fn errors_name_the_file_and_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.usda");
    let e = Evaluator::open(&missing).err().unwrap();
    assert!(
        e.to_string().contains("missing.usda") && e.to_string().contains("not found"),
        "{e}"
    );

    let bad = dir.path().join("bad.usda");
    std::fs::write(
        &bad,
        "#usda 1.0\ndef Mesh \"M\"\n{\n    point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n    \
         int[] faceVertexCounts = [3]\n    int[] faceVertexIndices = [0, 1, 7]\n}\n",
    )
    .unwrap();
    let e = Evaluator::open(&bad).err().unwrap().to_string();
    assert!(
        e.contains("bad.usda: /M.faceVertexIndices:") && e.contains("out of range"),
        "{e}"
    );
}

/// The deformed arm passes through its posed curvenet (the curves are what the profile deformer
/// reproduces): much nearer than the skinned arm does where the rig's curves ask for a new shape.
#[test]
fn the_profiled_arm_follows_its_curvenet() {
    let mut skin = Evaluator::open(&repo().join("examples/arm/shot_skin.usda")).unwrap();
    let mut full = Evaluator::open(&arm()).unwrap();
    let mesh = full.scene().meshes[0].mesh.clone();
    let net = full.scene().curvenets[0].curvenet.clone();
    let d = diagonal(&mesh.points);
    for t in [1.0, 16.0, 24.0, 32.0] {
        let frame = full.evaluate(t).unwrap();
        let mut deformed = Vec::new();
        let mut posed = Vec::new();
        for (what, p, _) in frame.prims {
            match what {
                Deformed::Mesh(_) => deformed = p,
                Deformed::Curvenet(_) => posed = p,
                Deformed::PointBased(_) => unreachable!("the arm has no other point-based prim"),
            }
        }
        let skinned = mesh_points(&mut skin, t);
        let distance = |points: &[Vec3]| {
            let surface = curvenet_geom::Surface::new(&curvenet_geom::PolyMesh {
                points: points.to_vec(),
                ..mesh.clone()
            })
            .unwrap();
            let mut worst = 0.0f32;
            for s in 0..net.splines.len() {
                let seg = net.segment(&posed, s);
                for i in 0..=16 {
                    let q = seg.eval(i as f32 / 16.0);
                    worst = worst.max(surface.closest(q).unwrap().distance);
                }
            }
            worst / d
        };
        let (ours, skinning) = (distance(&deformed), distance(&skinned));
        eprintln!("frame {t}: curvenet within {ours:.3e} D of the profiled arm, {skinning:.3e} D of the skinned arm");
        // At rest both are the curves' standing off the polygons (circles over chords); bent, the
        // rig's curves leave the skinned surface and the profiled arm goes with them.
        assert!(ours < 1e-2, "frame {t}: {ours:e} D");
        assert!(ours <= skinning + 1e-4, "frame {t}");
        if skinning > 1e-2 {
            assert!(
                ours < 0.25 * skinning,
                "frame {t}: {ours:e} vs {skinning:e} D"
            );
        }
    }
}

#[test]
fn a_bake_stopped_by_its_progress_callback_writes_nothing() {
    use curvenet_eval::bake::{bake, Sampling};
    use std::ops::ControlFlow;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("baked.usda");
    let mut heard = Vec::new();
    let e = bake(&arm(), &out, Sampling::frames(1.0, 48.0), |done, total| {
        heard.push((done, total));
        match done {
            3 => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    })
    .unwrap_err();
    assert_eq!(heard, [(1, 48), (2, 48), (3, 48)]);
    assert!(matches!(
        e,
        curvenet_eval::EvalError::Cancelled {
            done: 3,
            total: 48,
            ..
        }
    ));
    assert!(e.to_string().contains("after 3 of 48 frames"), "{e}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A ring drawn with the editor around CesiumMan's left knee (the ray-cast stroke ends of
/// tests/conformance/test_rigging.py): the surface folds sharply there, and tracing one of its
/// segments lost its way at a vertex (the chord left the cursor's edge into none of its faces in
/// their planes) until the walk learnt to go through that vertex. It binds, and every frame is
/// finite.
#[test]
fn a_ring_at_cesium_mans_knee_binds() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.usda");
    let root = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";
    std::fs::write(
        &shot,
        format!(
            r#"#usda 1.0
(
    subLayers = [@{asset}@]
)

over "CesiumMan" {{ over "Geom" {{ over "Z_UP" {{ over "Armature" {{ over "Skeleton_torso_joint_1_3"
{{
    def Curvenet "Knee"
    {{
        point3f[] points = [
            (0.05420425, 0.03524197, 0.3516126), (0.01527769, 0.05345893, 0.3539055),
            (0.03989914, 0.0342962, 0.3521519), (0.0194095, 0.0399171, 0.3515885),
            (0.01334258, 0.0984623, 0.3549036), (0.01106358, 0.06787409, 0.3539754),
            (0.004448074, 0.08641872, 0.3537202), (0.04785848, 0.1198084, 0.3536224),
            (0.02146213, 0.1092621, 0.3541161), (0.03433598, 0.1193965, 0.3540164),
            (0.07807983, 0.1151819, 0.3520331), (0.05804325, 0.1201154, 0.35306),
            (0.06928244, 0.120344, 0.3523477), (0.09752154, 0.09796236, 0.3507251),
            (0.08553167, 0.1107887, 0.3514827), (0.09322371, 0.1054885, 0.3508643),
            (0.1041306, 0.07137325, 0.3498647), (0.102003, 0.09002034, 0.3501507),
            (0.104434, 0.08050539, 0.3498341), (0.0889937, 0.04353429, 0.3500561),
            (0.1037014, 0.06083551, 0.3492763), (0.09669361, 0.05075058, 0.3495967),
            (0.0802362, 0.03543061, 0.3498995), (0.06609481, 0.03603499, 0.3510014)
        ]
        int[] curvenet:splineIndices = [0, 2, 3, 1, 1, 5, 6, 4, 4, 8, 9, 7, 7, 11, 12, 10, 10, 14, 15, 13, 13, 17, 18, 16, 16, 20, 21, 19, 19, 22, 23, 0]
        rel curvenet:surface = <{root}/Cesium_Man_2>
    }}
}} }} }} }} }}
"#,
            asset = asset("CesiumMan.usdz").display()
        ),
    )
    .unwrap();
    let mut eval = Evaluator::open(&shot).unwrap_or_else(|e| panic!("{e}"));
    for t in [1.0, 24.0, 48.0] {
        assert!(mesh_points(&mut eval, t).iter().all(|p| p.is_finite()));
    }
}
