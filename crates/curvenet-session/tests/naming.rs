//! Names a rigger would otherwise type: the path and rest pose a new curvenet gets by default,
//! and joints named by their own name or the end of their path, on the example arm and on
//! CesiumMan (a character this project did not write).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_author::AuthorError;
use curvenet_model::Basis;
use curvenet_session::{EditError, Op, OpDetail, Session};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn arm_copy() -> tempfile::TempDir {
    curvenet_testkit::example_copy("arm")
}

const CESIUM_ROOT: &str = "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3";

/// A shot layer over CesiumMan (the asset is never edited), as a rigger would start one.
fn cesium_shot(dir: &Path) -> PathBuf {
    let asset = repo().join("../shared/assets/CesiumMan.usdz");
    assert!(
        asset.exists(),
        "test asset {} is missing (the shared/ folder sits beside the repository)",
        asset.display()
    );
    let shot = dir.join("shot.usda");
    let text = format!(
        "#usda 1.0\n(\n    subLayers = [\n        @{}@\n    ]\n)\n",
        asset.canonicalize().unwrap().display()
    );
    std::fs::write(&shot, text).unwrap();
    shot
}

fn create(path: &str, mesh: &str) -> Op {
    Op::Create {
        curvenet: path.into(),
        mesh: mesh.into(),
        basis: Basis::Bezier,
        deformer: None,
        rest_pose: None,
    }
}

#[test]
fn a_new_curvenet_on_the_arm_goes_under_its_skel_root_numbered_past_what_is_taken() {
    let dir = arm_copy();
    let (shot, rig) = (
        dir.path().join("shot.usda"),
        dir.path().join("rig_new.usda"),
    );
    let mut session = Session::open(&shot, Some(&rig)).unwrap();
    let p = session.new_curvenet("/Arm/Mesh").unwrap();
    assert_eq!(p.path, "/Arm/Curvenet1");
    assert_eq!(p.parent, "/Arm");
    assert_eq!(p.skel_root.as_deref(), Some("/Arm"));
    assert_eq!(p.skeleton.as_deref(), Some("/Arm/Skel"));
    assert_eq!(p.rest_pose, "preceding", "the arm's mesh is skinned");
    // A curvenet this session made takes its name; so does any prim the stage has there.
    session.apply(&create(&p.path, "/Arm/Mesh")).unwrap();
    assert_eq!(
        session.new_curvenet("/Arm/Mesh").unwrap().path,
        "/Arm/Curvenet2"
    );
    assert_eq!(session.free_prim_path("/Arm", "Mesh"), "/Arm/Mesh1");
    assert_eq!(session.free_prim_path("/Arm", "Skel"), "/Arm/Skel1");
    let json = session.new_curvenet("/Arm/Mesh").unwrap().to_json();
    assert_eq!(json["path"], "/Arm/Curvenet2");
    assert_eq!(json["restPose"], "preceding");
    assert_eq!(json["skelRoot"], "/Arm");
    // What it proposes is what create then accepts.
    session
        .apply(&create("/Arm/Curvenet2", "/Arm/Mesh"))
        .unwrap();
    let err = session.new_curvenet("/Arm/Nope").unwrap_err().to_string();
    assert!(err.contains("/Arm/Nope: no such mesh"), "{err}");
}

#[test]
fn a_mesh_without_skel_root_or_skin_gets_its_parent_and_the_projection_pose() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("ground.usda");
    std::fs::write(
        &shot,
        r#"#usda 1.0
def Xform "World"
{
    def Mesh "Ground"
    {
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    }
    def Xform "Curvenet1"
    {
    }
}
def Mesh "Top"
{
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
    point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0)]
}
over "Curvenet1"
{
}
"#,
    )
    .unwrap();
    let session = Session::open(&shot, Some(&dir.path().join("rig.usda"))).unwrap();
    let p = session.new_curvenet("/World/Ground").unwrap();
    assert_eq!((p.parent.as_str(), p.skel_root), ("/World", None));
    assert_eq!(p.path, "/World/Curvenet2", "an Xform is there already");
    assert_eq!((p.skeleton, p.rest_pose), (None, "projection"));
    // At the root, and past a name only an `over` uses.
    let top = session.new_curvenet("/Top").unwrap();
    assert_eq!(
        (top.parent.as_str(), top.path.as_str()),
        ("/", "/Curvenet2")
    );
}

#[test]
fn cesium_man_proposes_a_free_name_under_its_skel_root_and_binds_by_leaf_name() {
    let dir = tempfile::tempdir().unwrap();
    let shot = cesium_shot(dir.path());
    let mut session = Session::open(&shot, Some(&dir.path().join("rig.usda"))).unwrap();
    let mesh = format!("{CESIUM_ROOT}/Cesium_Man_2");
    let p = session.new_curvenet(&mesh).unwrap();
    assert_eq!(p.path, format!("{CESIUM_ROOT}/Curvenet1"));
    assert_eq!(p.skel_root.as_deref(), Some(CESIUM_ROOT));
    assert_eq!(p.skeleton, Some(format!("{CESIUM_ROOT}/Skeleton")));
    assert_eq!(p.rest_pose, "preceding");
    // The proposal creates (under the SkelRoot, where UsdSkel skins the curvenet).
    session
        .apply(&Op::Create {
            curvenet: p.path.clone(),
            mesh: mesh.clone(),
            basis: Basis::Bezier,
            deformer: None,
            rest_pose: Some(p.rest_pose.to_string()),
        })
        .unwrap();
    let joints = session.joint_names(&p.path).unwrap();
    assert_eq!(joints.len(), 19);
    let elbow = "Skeleton_torso_joint_1/Skeleton_torso_joint_2/torso_joint_3/Skeleton_arm_joint_L__4_/Skeleton_arm_joint_L__3_";
    assert!(joints.iter().any(|j| j == elbow));

    // Draw a stroke across one face of the mesh, then bind its knots by the elbow's own name.
    let loaded = session.load(&p.path).unwrap();
    let to_world = loaded.world_to_local.inverse();
    let face = loaded.surface.face(100).unwrap().to_vec();
    let world = |v: u32| {
        let q = loaded.surface.points()[v as usize];
        to_world.transform_point3(q.as_dvec3()).as_vec3()
    };
    let stroke = (world(face[0]), world(face[face.len() / 2]));
    session
        .apply(&Op::Draw {
            curvenet: p.path.clone(),
            strokes: vec![stroke],
            options: curvenet_author::Options::default(),
        })
        .unwrap();
    let knots = session.load(&p.path).unwrap().net.knots();
    let bound = session
        .apply(&Op::Bind {
            curvenet: p.path.clone(),
            knots: knots.clone(),
            joints: vec![("Skeleton_arm_joint_L__3_".into(), 1.0)],
        })
        .unwrap();
    assert_eq!(
        bound.detail,
        OpDetail::Bound {
            knots: knots.clone(),
            joints: vec![(elbow.to_string(), 1.0)],
        },
        "the outcome names the full path"
    );
    assert_eq!(bound.to_json()["joints"][0][0], elbow);
    // A suffix of two components does as well; a part of a component does not.
    session
        .apply(&Op::Bind {
            curvenet: p.path.clone(),
            knots: knots.clone(),
            joints: vec![(
                "Skeleton_arm_joint_L__4_/Skeleton_arm_joint_L__3_".into(),
                1.0,
            )],
        })
        .unwrap();
    let before = session.layer_text().unwrap();
    let refused = session
        .apply(&Op::Bind {
            curvenet: p.path.clone(),
            knots: knots.clone(),
            joints: vec![("arm_joint_L__3_".into(), 1.0)],
        })
        .unwrap_err();
    match &refused {
        EditError::Author {
            error: AuthorError::UnknownJoint { near, .. },
            ..
        } => assert_eq!(near, &vec![elbow.to_string()]),
        other => panic!("{other}"),
    }
    let line = refused.to_string();
    assert!(
        line.contains("unknown joint \"arm_joint_L__3_\"") && line.contains(elbow),
        "{line}"
    );
    assert_eq!(session.layer_text().unwrap(), before, "nothing changed");
}

#[test]
fn an_ambiguous_joint_name_is_refused_with_its_candidates() {
    let dir = arm_copy();
    add_second_elbow(&dir.path().join("model.usda"));
    let shot = dir.path().join("shot.usda");
    let mut session = Session::open(&shot, Some(&dir.path().join("rig.usda"))).unwrap();
    let joints = session.joint_names("/Arm/ElbowNet").unwrap();
    assert_eq!(joints.len(), 4, "{joints:?}");
    let e = session
        .apply(&Op::Bind {
            curvenet: "/Arm/ElbowNet".into(),
            knots: vec![0],
            joints: vec![("elbow".into(), 1.0)],
        })
        .unwrap_err();
    let line = e.to_string();
    assert!(
        line.contains("/Arm/ElbowNet")
            && line.contains("\"elbow\" is ambiguous")
            && line.contains("shoulder/elbow, shoulder/elbow/wrist/elbow"),
        "{line}"
    );
    // The leaf names that are unique, and the full path, still bind.
    for name in ["wrist", "elbow/wrist", "shoulder/elbow", "wrist/elbow"] {
        session
            .apply(&Op::Bind {
                curvenet: "/Arm/ElbowNet".into(),
                knots: vec![0],
                joints: vec![(name.into(), 1.0)],
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // Unbinding takes the same names.
    session
        .apply(&Op::Unbind {
            curvenet: "/Arm/ElbowNet".into(),
            knots: vec![0],
            joints: vec!["wrist/elbow".into()],
        })
        .unwrap();
}

/// Gives the arm's skeleton (in `model`) a second joint named `elbow`, under the wrist.
fn add_second_elbow(model: &Path) {
    let text = std::fs::read_to_string(model).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("uniform matrix4d[] bindTransforms")
            || t.starts_with("uniform matrix4d[] restTransforms")
        {
            let head = line.strip_suffix(']').unwrap();
            out += &format!("{head}, ( (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1) )]");
        } else if t.starts_with("uniform token[] joints") {
            out += &line.replace(
                r#""shoulder/elbow/wrist"]"#,
                r#""shoulder/elbow/wrist", "shoulder/elbow/wrist/elbow"]"#,
            );
        } else {
            out += line;
        }
        out.push('\n');
    }
    std::fs::write(model, out).unwrap();
}
