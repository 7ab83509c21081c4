//! The reader on small stages written as text: what reads into the scene, and errors that name
//! the file, the prim and the property, word for word as the CLI prints them.

use super::StageReader;
use curvenet_model::{Basis, DeformerMethod, RestPose};
use std::path::{Path, PathBuf};

/// Seven control points on a 4 × 4 quad in the XZ plane: two Bézier splines sharing knot 3.
const POINTS: &str =
    "[(1, 0, 1), (1.5, 0, 1), (2.5, 0, 1), (3, 0, 1), (3, 0, 2), (3, 0, 3), (3, 0, 3.5)]";

/// A stage holding `/Arm/Mesh` and the curvenet `/Arm/Net` with `indices` and `extra` lines.
fn stage(dir: &Path, name: &str, indices: &str, extra: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        r#"#usda 1.0
(
    startTimeCode = 1
    endTimeCode = 2
)

def Xform "Arm"
{{
    def Mesh "Mesh"
    {{
        point3f[] points = [(0, 0, 0), (4, 0, 0), (4, 0, 4), (0, 0, 4)]
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
    }}

    def Curvenet "Net"
    {{
        rel curvenet:surface = </Arm/Mesh>
        point3f[] points = {POINTS}
        int[] curvenet:splineIndices = {indices}
        {extra}
    }}
}}
"#
    );
    std::fs::write(&path, text).unwrap();
    path
}

const TWO_SPLINES: &str = "[0, 1, 2, 3, 3, 4, 5, 6]";

fn read_error(indices: &str, extra: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = stage(dir.path(), "net.usda", indices, extra);
    let mut reader = StageReader::open(&path).unwrap();
    let e = reader.read_scene().unwrap_err().to_string();
    // Relative to the file, so the expectations read like the CLI's lines.
    e.strip_prefix(&format!("{}: ", path.display()))
        .unwrap_or_else(|| panic!("{e} does not start with the file"))
        .to_string()
}

#[test]
fn a_small_stage_reads_into_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let path = stage(
        dir.path(),
        "net.usda",
        TWO_SPLINES,
        r#"uniform token curvenet:deformer = "wire"
        uniform token curvenet:basis = "catmullRom"
        float curvenet:wire:dropoffDistance = 0.5
        float[] curvenet:wire:splineScales = [1, 2]"#,
    );
    let mut reader = StageReader::open(&path).unwrap();
    assert!(reader.is_defined("/Arm/Net"));
    assert!(!reader.is_defined("/Arm/Nope"));
    let scene = reader.read_scene().unwrap();
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(scene.meshes[0].mesh.points.len(), 4);
    let [net] = scene.curvenets.as_slice() else {
        panic!("{:?}", scene.curvenets)
    };
    assert_eq!(net.path, "/Arm/Net");
    assert_eq!(net.surface.as_deref(), Some("/Arm/Mesh"));
    assert!(net.binding.is_none());
    let c = &net.curvenet;
    assert_eq!(c.splines, vec![[0, 1, 2, 3], [3, 4, 5, 6]]);
    assert_eq!(c.points.len(), 7);
    assert_eq!(
        (c.basis, c.deformer),
        (Basis::CatmullRom, DeformerMethod::Wire)
    );
    assert_eq!(c.wire.dropoff_distance, 0.5);
    assert_eq!(c.wire.spline_scales, vec![1.0, 2.0]);
    // Unauthored: the schema's fallbacks.
    assert_eq!(c.rest_pose, RestPose::Projection);
    assert_eq!(c.samples_per_spline, 5);
    assert_eq!(c.envelope, 1.0);
    assert_eq!(scene.time.start, 1.0);
}

#[test]
fn bad_settings_name_the_prim_and_property() {
    let wire = r#"uniform token curvenet:deformer = "wire"
        "#;
    let cases = [
        (
            TWO_SPLINES.to_string(),
            format!("{wire}float curvenet:wire:dropoffDistance = 0"),
            "/Arm/Net.curvenet:wire:dropoffDistance: is 0: the drop-off distance must be greater than 0",
        ),
        (
            TWO_SPLINES.to_string(),
            format!("{wire}float[] curvenet:wire:splineDropoffDistances = [1, 0]"),
            "/Arm/Net.curvenet:wire:splineDropoffDistances: [1] = 0: the drop-off distance must be greater than 0",
        ),
        (
            TWO_SPLINES.to_string(),
            format!("{wire}float[] curvenet:wire:splineScales = [1]"),
            "/Arm/Net.curvenet:wire:splineScales: has 1 values; it needs none, or one per spline (2)",
        ),
        (
            TWO_SPLINES.to_string(),
            format!("{wire}float curvenet:wire:rotation = 1.5"),
            "/Arm/Net.curvenet:wire:rotation: is 1.5: must lie in [0, 1]",
        ),
        (
            TWO_SPLINES.to_string(),
            format!("{wire}float curvenet:wire:dropoffDistance = nan"),
            "/Arm/Net.curvenet:wire:dropoffDistance: is not finite",
        ),
        (
            TWO_SPLINES.to_string(),
            "float curvenet:profile:dropoffDistance = -1".to_string(),
            "/Arm/Net.curvenet:profile:dropoffDistance: is -1; it must be a distance of at least 0 (0: derived from the curvenet, inf: no limit)",
        ),
        (
            TWO_SPLINES.to_string(),
            "float curvenet:profile:dropoffDistance = nan".to_string(),
            "/Arm/Net.curvenet:profile:dropoffDistance: is NaN; it must be a distance",
        ),
        (
            "[0, 1, 2, 9]".to_string(),
            String::new(),
            "/Arm/Net.curvenet:splineIndices: curvenet:splineIndices[3] = 9 is out of range for 7 points",
        ),
        (
            "[0, 1, 2]".to_string(),
            String::new(),
            "/Arm/Net.curvenet:splineIndices: curvenet:splineIndices has 3 entries; it needs 4 per spline",
        ),
        (
            TWO_SPLINES.to_string(),
            r#"uniform token curvenet:basis = "nurbs""#.to_string(),
            r#"/Arm/Net.curvenet:basis: is "nurbs"; allowed: "#,
        ),
        (
            TWO_SPLINES.to_string(),
            r#"string curvenet:wire:dropoffDistance = "0.35""#.to_string(),
            "/Arm/Net.curvenet:wire:dropoffDistance: ",
        ),
    ];
    for (indices, extra, want) in cases {
        let got = read_error(&indices, &extra);
        assert!(got.starts_with(want), "{extra}:\n got {got}\nwant {want}");
    }
    // The settings a deformer does not use are not its concern.
    let dir = tempfile::tempdir().unwrap();
    let path = stage(
        dir.path(),
        "profile.usda",
        TWO_SPLINES,
        "float curvenet:wire:dropoffDistance = 0",
    );
    assert!(StageReader::open(&path).unwrap().read_scene().is_ok());
}

#[test]
fn collecting_reads_leave_out_only_the_bad_prim() {
    let dir = tempfile::tempdir().unwrap();
    let path = stage(
        dir.path(),
        "net.usda",
        TWO_SPLINES,
        "rel skel:skeleton = </Arm/Nope>\n        rel curvenet:surface = </Arm/Nope>",
    );
    let (scene, problems) = StageReader::open(&path)
        .unwrap()
        .read_scene_collecting()
        .unwrap();
    assert_eq!(scene.meshes.len(), 1);
    assert!(scene.curvenets.is_empty());
    let [p] = problems.as_slice() else {
        panic!("{problems:?}")
    };
    assert_eq!(p.file, path);
    assert_eq!(p.prim.as_deref(), Some("/Arm/Net"));
    assert_eq!(p.property.as_deref(), Some("curvenet:surface"));
    assert_eq!(p.message, "targets /Arm/Nope, which is not a Mesh");
}

#[test]
fn a_rig_layer_on_its_own_reads_raw() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rig.usda");
    std::fs::write(
        &path,
        format!(
            r#"#usda 1.0
over "Arm"
{{
    def Curvenet "Net"
    {{
        rel curvenet:surface = </Arm/Mesh>
        point3f[] points = {POINTS}
        int[] curvenet:splineIndices = [0, 1, 2, 3, 3, 4, 5, 60]
        uniform token curvenet:deformer = "wire"
        token[] skel:joints = ["a", "a/b"]
        int[] primvars:skel:jointIndices = [1, 0, 0, 0, 0, 0, 1]
        float[] primvars:skel:jointWeights = [1, 1, 1, 1, 1, 1, 1]
        float[] widths = [0.1, 0.1]
    }}
}}
"#
        ),
    )
    .unwrap();
    // Its mesh and skeleton are in layers that are not there; the curvenet still reads.
    let reader = StageReader::open(&path).unwrap();
    let [(prim, raw)] = reader.raw_curvenets().unwrap().try_into().unwrap();
    assert_eq!(prim, "/Arm/Net");
    assert_eq!(raw.points.len(), 7);
    // The spline pointing past the pool is left out.
    assert_eq!(raw.splines, vec![[0, 1, 2, 3]]);
    let setting = |name: &str| {
        raw.settings
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(setting("curvenet:deformer").as_deref(), Some("\"wire\""));
    assert_eq!(setting("curvenet:basis").as_deref(), Some("\"bezier\""));
    assert_eq!(
        setting("curvenet:wire:dropoffDistance").as_deref(),
        Some("1.0")
    );
    assert_eq!(
        raw.relationships,
        vec![
            ("curvenet:surface", vec!["/Arm/Mesh".to_string()]),
            ("skel:skeleton", vec![])
        ]
    );
    assert_eq!(raw.joints, vec!["a", "a/b"]);
    assert_eq!(raw.joint_indices, vec![1, 0, 0, 0, 0, 0, 1]);
    assert_eq!(raw.joint_weights.len(), 7);

    assert_eq!(
        reader.float_array("/Arm/Net", "widths").unwrap(),
        Some(vec![0.1, 0.1])
    );
    assert_eq!(reader.float_array("/Arm/Net", "nothing").unwrap(), None);
    let e = reader
        .float_array("/Arm/Net", "skel:joints")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/Arm/Net.skel:joints: ") && e.contains("float[]"),
        "{e}"
    );
}

#[test]
fn the_layer_stack_lists_root_and_sublayers() {
    let dir = tempfile::tempdir().unwrap();
    let model = stage(dir.path(), "model.usda", TWO_SPLINES, "");
    let shot = dir.path().join("shot.usda");
    std::fs::write(&shot, "#usda 1.0\n(\n    subLayers = [@model.usda@]\n)\n").unwrap();
    let reader = StageReader::open(&shot).unwrap();
    let canon = |p: &str| std::fs::canonicalize(p).ok();
    let stack: Vec<_> = reader
        .layer_stack()
        .iter()
        .filter_map(|p| canon(p))
        .collect();
    let want = |p: &Path| std::fs::canonicalize(p).unwrap();
    assert!(stack.contains(&want(&shot)), "{stack:?}");
    assert!(stack.contains(&want(&model)), "{stack:?}");
}

/// Pending edits read through overrides: an existing layer replaced, a layer that does not exist
/// yet sublayered by an overridden root, relative paths anchored beside the real files, and
/// nothing read from or written to the overridden files.
#[test]
fn overrides_replace_layers_without_touching_the_files() {
    let dir = tempfile::tempdir().unwrap();
    stage(dir.path(), "model.usda", TWO_SPLINES, "");
    std::fs::create_dir(dir.path().join("rig")).unwrap();
    let shot = dir.path().join("shot.usda");
    let shot_text = "#usda 1.0\n(\n    subLayers = [@model.usda@]\n)\n";
    std::fs::write(&shot, shot_text).unwrap();
    let deformer = |reader: &mut StageReader| {
        let scene = reader.read_scene().unwrap();
        scene.curvenets[0].curvenet.deformer
    };
    assert_eq!(
        deformer(&mut StageReader::open(&shot).unwrap()),
        DeformerMethod::Profile
    );
    // A new rig layer in a subdirectory, which itself names the model by a relative path (as a
    // layer there would), sublayered into a pending root.
    let rig = dir.path().join("rig/new.usda");
    let rig_text = "#usda 1.0\n(\n    subLayers = [@../model.usda@]\n)\n\nover \"Arm\"\n{\n    over \"Net\"\n    {\n        uniform token curvenet:deformer = \"wire\"\n    }\n}\n";
    let root_text = "#usda 1.0\n(\n    subLayers = [@rig/new.usda@, @model.usda@]\n)\n";
    let overrides = [
        (rig.clone(), rig_text.to_string()),
        (shot.clone(), root_text.to_string()),
    ];
    let mut reader = StageReader::open_with_overrides(&shot, &overrides).unwrap();
    assert_eq!(deformer(&mut reader), DeformerMethod::Wire);
    assert!(
        reader.composition_warnings().is_empty(),
        "{:?}",
        reader.composition_warnings()
    );
    assert!(!rig.exists());
    assert_eq!(std::fs::read_to_string(&shot).unwrap(), shot_text);
    // A relative spelling of the overridden root names the same layer.
    let here = std::env::current_dir().unwrap();
    let rel = dir.path().join("rig/../shot.usda");
    let mut reader = StageReader::open_with_overrides(&rel, &overrides).unwrap();
    assert_eq!(deformer(&mut reader), DeformerMethod::Wire);
    assert_eq!(std::env::current_dir().unwrap(), here);
    // A `.usdc` layer's pending text is read as text, beside the real file.
    let crate_layer = dir.path().join("rig/new.usdc");
    let root_c = "#usda 1.0\n(\n    subLayers = [@rig/new.usdc@, @model.usda@]\n)\n";
    let overrides = [
        (crate_layer, rig_text.to_string()),
        (shot.clone(), root_c.to_string()),
    ];
    let mut reader = StageReader::open_with_overrides(&shot, &overrides).unwrap();
    assert_eq!(deformer(&mut reader), DeformerMethod::Wire);
    assert!(
        reader.composition_warnings().is_empty(),
        "{:?}",
        reader.composition_warnings()
    );
}

/// A stage with one Skeleton of the given body, under a SkelRoot.
fn skeleton_stage(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("skel.usda");
    let text = format!(
        "#usda 1.0\n\ndef SkelRoot \"Char\"\n{{\n    def Skeleton \"Skel\"\n    {{\n{body}\n    }}\n}}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_skeleton_without_joints_reads_as_one_with_none() {
    // Pixar's blend-shape bake tests carry their weights on such a skeleton.
    let dir = tempfile::tempdir().unwrap();
    let path = skeleton_stage(dir.path(), "");
    let scene = StageReader::open(&path).unwrap().read_scene().unwrap();
    assert_eq!(scene.skeletons.len(), 1);
    assert!(scene.skeletons[0].skeleton.joints.is_empty());
}

#[test]
fn a_skeleton_with_joints_still_needs_its_bind_transforms() {
    let dir = tempfile::tempdir().unwrap();
    let path = skeleton_stage(dir.path(), "        uniform token[] joints = [\"root\"]");
    let e = StageReader::open(&path).unwrap().read_scene().unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: /Char/Skel.bindTransforms: is required but has no value",
            path.display()
        )
    );
}
