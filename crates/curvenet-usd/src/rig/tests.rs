//! The rig writer against the arm example: what it writes reads back through the stage, and
//! nothing else in the layer changes.

use super::*;
use crate::read::StageReader;
use curvenet_model::{Basis, CurvenetPrim, DeformerMethod, RestPose};
use std::path::PathBuf;

const NET: &str = "/Arm/TestNet";

/// A stage in a fresh directory: `rig.usda` (not yet written) over the arm's model.
fn stage() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm/model.usda");
    let stage = dir.path().join("shot.usda");
    std::fs::write(
        &stage,
        format!(
            "#usda 1.0\n(\n    subLayers = [@./rig.usda@, @{}@]\n)\n",
            model.display()
        ),
    )
    .unwrap();
    let rig = dir.path().join("rig.usda");
    (dir, stage, rig)
}

fn binding() -> BindingSpec {
    BindingSpec {
        skeleton: "/Arm/Skel".into(),
        joints: vec!["shoulder".into(), "shoulder/elbow".into()],
        element_size: 1,
        indices: vec![0, 0, 1, 1],
        weights: vec![1.0; 4],
        geom_bind: glam::DMat4::IDENTITY,
    }
}

fn full_spec() -> CurvenetSpec {
    CurvenetSpec {
        points: Some(vec![
            Vec3::new(0.6, 0.25, 0.0),
            Vec3::new(0.9, 0.26, 0.0),
            Vec3::new(1.2, 0.26, 0.0),
            Vec3::new(1.5, 0.25, 0.0),
        ]),
        spline_indices: Some(vec![0, 1, 2, 3]),
        widths: Some(vec![0.04; 4]),
        basis: Some("catmullRom".into()),
        surface: Some("/Arm/Mesh".into()),
        deformer: Some("wire".into()),
        rest_pose: Some("preceding".into()),
        binding: Some(Some(binding())),
        settings: Vec::new(),
    }
}

fn read_net(stage: &Path) -> CurvenetPrim {
    let scene = StageReader::open(stage).unwrap().read_scene().unwrap();
    scene
        .curvenets
        .into_iter()
        .find(|c| c.path == NET)
        .expect("the written curvenet is on the stage")
}

fn write(rig: &Path, spec: &CurvenetSpec) {
    let mut layer = RigLayer::open_or_create(rig).unwrap();
    layer.write_curvenet(NET, spec, true).unwrap();
    layer.save().unwrap();
}

#[test]
fn a_written_curvenet_reads_back_through_the_stage() {
    let (_dir, stage, rig) = stage();
    let mut layer = RigLayer::open_or_create(&rig).unwrap();
    assert!(layer.was_created());
    layer.write_curvenet(NET, &full_spec(), true).unwrap();
    layer.save().unwrap();
    assert!(!RigLayer::open_or_create(&rig).unwrap().was_created());

    let net = read_net(&stage);
    assert_eq!(Some(net.curvenet.points.clone()), full_spec().points);
    assert_eq!(net.curvenet.splines, vec![[0, 1, 2, 3]]);
    assert_eq!(net.curvenet.basis, Basis::CatmullRom);
    assert_eq!(net.curvenet.deformer, DeformerMethod::Wire);
    assert_eq!(net.curvenet.rest_pose, RestPose::Preceding);
    assert_eq!(net.surface.as_deref(), Some("/Arm/Mesh"));
    assert!(net.binding.is_some(), "bound to the skeleton");

    let text = std::fs::read_to_string(&rig).unwrap();
    assert!(text.contains("def Curvenet \"TestNet\""), "{text}");
    assert!(
        text.contains("prepend apiSchemas = [\"SkelBindingAPI\"]"),
        "{text}"
    );
    let reader = StageReader::open(&stage).unwrap();
    assert_eq!(
        reader.value(NET, EXTENT, None).unwrap(),
        Some(Value::Vec3fVec(vec![
            openusd::gf::vec3f(0.6, 0.25, 0.0),
            openusd::gf::vec3f(1.5, 0.26, 0.0),
        ]))
    );
}

#[test]
fn removing_the_binding_takes_its_properties_and_the_api_off() {
    let (_dir, stage, rig) = stage();
    write(&rig, &full_spec());
    let unbind = CurvenetSpec {
        binding: Some(None),
        ..CurvenetSpec::default()
    };
    write(&rig, &unbind);
    let text = std::fs::read_to_string(&rig).unwrap();
    for name in BINDING_PROPERTIES {
        assert!(!text.contains(name), "{name} is left in\n{text}");
    }
    // Deleted rather than just dropped: a weaker layer may apply it.
    assert!(
        text.contains("delete apiSchemas = [\"SkelBindingAPI\"]"),
        "{text}"
    );
    let net = read_net(&stage);
    assert!(net.binding.is_none());
    assert_eq!(net.curvenet.splines.len(), 1, "the geometry stays");
}

#[test]
fn a_binding_authors_its_geom_bind_transform_over_any_other() {
    let (_dir, stage, rig) = stage();
    write(&rig, &full_spec());
    let text = std::fs::read_to_string(&rig).unwrap();
    let moved = text.replace("(0.0, 0.0, 0.0, 1.0))", "(5.0, 0.0, 0.0, 1.0))");
    assert_ne!(text, moved);
    std::fs::write(&rig, &moved).unwrap();
    let place = glam::DMat4::from_translation(glam::DVec3::new(0.0, 2.0, 0.0));
    let spec = CurvenetSpec {
        binding: Some(Some(BindingSpec {
            geom_bind: place,
            ..binding()
        })),
        ..full_spec()
    };
    write(&rig, &spec);
    assert_eq!(read_net(&stage).binding.unwrap().geom_bind, place);
}

#[test]
fn edits_leave_every_other_spec_in_the_layer_intact() {
    let (_dir, stage, rig) = stage();
    std::fs::write(
        &rig,
        r#"#usda 1.0
(
    doc = "the rigger's notes"
    customLayerData = {
        string owner = "rigging"
    }
)

over "Arm"
{
    over "Mesh"
    {
        custom double note = 1
    }

    def Curvenet "TestNet"
    {
        custom int keep = 7
        uniform token curvenet:basis = "catmullRom"
    }
}

def Xform "Other"
{
    double3 xformOp:translate = (1, 2, 3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"#,
    )
    .unwrap();
    let before = sdf::Layer::open(rig.to_string_lossy()).unwrap();
    let points_only = CurvenetSpec {
        points: full_spec().points,
        spline_indices: full_spec().spline_indices,
        ..CurvenetSpec::default()
    };
    write(&rig, &points_only);
    let after = sdf::Layer::open(rig.to_string_lossy()).unwrap();
    let field = |l: &sdf::Layer, path: &str, key: &str| {
        l.data()
            .try_field(&sdf::Path::new(path).unwrap(), key)
            .unwrap()
            .map(|v| v.into_owned())
    };
    for (path, key) in [
        ("/", "documentation"),
        ("/", "customLayerData"),
        ("/Arm/Mesh.note", "default"),
        ("/Arm/TestNet.keep", "default"),
        ("/Arm/TestNet.curvenet:basis", "default"),
        ("/Arm/TestNet", "specifier"),
        ("/Arm/TestNet", "typeName"),
        ("/Other.xformOp:translate", "default"),
        ("/Other.xformOpOrder", "default"),
    ] {
        let was = field(&before, path, key);
        assert!(was.is_some(), "{path} {key} is in the fixture");
        assert_eq!(field(&after, path, key), was, "{path} {key}");
    }
    let net = read_net(&stage);
    assert_eq!(net.curvenet.basis, Basis::CatmullRom, "kept, not rewritten");
    assert_eq!(net.curvenet.splines, vec![[0, 1, 2, 3]]);
}

#[test]
fn rewriting_the_same_curvenet_changes_nothing() {
    let (_dir, _stage, rig) = stage();
    write(&rig, &full_spec());
    let once = std::fs::read(&rig).unwrap();
    write(&rig, &full_spec());
    assert_eq!(std::fs::read(&rig).unwrap(), once);
    // Within one open layer too.
    let mut layer = RigLayer::open_or_create(&rig).unwrap();
    let text = layer.to_text().unwrap();
    layer.write_curvenet(NET, &full_spec(), true).unwrap();
    assert_eq!(layer.to_text().unwrap(), text);
}

#[test]
fn removing_a_prim_removes_it_once_and_names_a_bad_path() {
    let (_dir, stage, rig) = stage();
    write(&rig, &full_spec());
    let mut layer = RigLayer::open_or_create(&rig).unwrap();
    assert!(layer.remove_prim(NET).unwrap());
    assert!(!layer.remove_prim(NET).unwrap());
    let e = layer.remove_prim("not a path").unwrap_err();
    assert_eq!(e.prim.as_deref(), Some("not a path"));
    layer.save().unwrap();
    let scene = StageReader::open(&stage).unwrap().read_scene().unwrap();
    assert!(scene.curvenets.iter().all(|c| c.path != NET));
}

#[test]
fn sublayers_are_added_once_and_strongest_first() {
    let (_dir, _stage, rig) = stage();
    let mut layer = RigLayer::open_or_create(&rig).unwrap();
    assert!(layer.add_sublayer("./a.usda").unwrap());
    assert!(layer.add_sublayer("./b.usda").unwrap());
    assert!(!layer.add_sublayer("./a.usda").unwrap());
    assert_eq!(layer.file.sublayers(), vec!["./b.usda", "./a.usda"]);
}

#[test]
fn only_editable_layer_formats_are_accepted() {
    let e = RigLayer::open_or_create(Path::new("rig.usdz"))
        .err()
        .unwrap();
    assert!(e.message.contains(".usdz cannot be edited"), "{e}");
}

#[test]
fn settings_are_authored_as_the_schema_declares_them_and_override_the_tokens() {
    use curvenet_model::{Param, ParamValue};
    let (_dir, stage, rig) = stage();
    let spec = CurvenetSpec {
        settings: vec![
            (
                Param::Deformer,
                ParamValue::Deformer(DeformerMethod::Profile),
            ),
            (Param::Order, ParamValue::Int(3)),
            (Param::Envelope, ParamValue::Float(0.25)),
            (Param::WireSplineScales, ParamValue::Floats(vec![0.5])),
        ],
        ..full_spec()
    };
    write(&rig, &spec);
    let net = read_net(&stage);
    // `deformer: wire` in the spec, then the setting: the setting wins.
    assert_eq!(net.curvenet.deformer, DeformerMethod::Profile);
    assert_eq!(net.curvenet.order, 3);
    assert_eq!(net.curvenet.envelope, 0.25);
    assert_eq!(net.curvenet.wire.spline_scales, vec![0.5]);
    let text = std::fs::read_to_string(&rig).unwrap();
    for line in [
        "uniform int curvenet:order = 3",
        "float curvenet:envelope = 0.25",
        "float[] curvenet:wire:splineScales = [0.5]",
    ] {
        assert!(text.contains(line), "{line} in {text}");
    }
    assert!(!text.contains("uniform float curvenet:envelope"), "{text}");
    let reader = StageReader::open(&stage).unwrap();
    assert_eq!(
        reader.authored_settings(NET).unwrap(),
        vec![
            Param::Basis,
            Param::Deformer,
            Param::RestPose,
            Param::Order,
            Param::Envelope,
            Param::WireSplineScales
        ]
    );
}
