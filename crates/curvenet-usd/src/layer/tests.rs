use super::*;

fn field(layer: &sdf::Layer, path: &str, key: &str) -> Option<Value> {
    layer
        .data()
        .try_field(&sdf::Path::new(path).unwrap(), key)
        .unwrap()
        .map(|v| v.into_owned())
}

/// The layer as written to `name.usda` in a temporary directory and parsed back.
fn round_trip(file: &LayerFile) -> sdf::Layer {
    let text = file.to_text().unwrap();
    sdf::Layer::from_bytes("test.usda", text.into_bytes()).unwrap()
}

#[test]
fn the_header_holds_what_it_is_given_and_nothing_else() {
    let mut file = LayerFile::create(Path::new("out.usda"));
    let header = LayerHeader {
        sublayers: vec!["./a.usda".into(), "./b.usda".into()],
        time_codes: Some((1.0, 48.0)),
        time_codes_per_second: Some(24.0),
        frames_per_second: Some(12.0),
        up_axis: Some("Z".into()),
        meters_per_unit: Some(0.01),
        documentation: Some("why".into()),
        default_prim: Some("Arm".into()),
    };
    file.edit("header", |s| {
        s.header(&header)?;
        s.define("/Arm", "Xform")
    })
    .unwrap();
    let l = round_trip(&file);
    let root = l.pseudo_root().unwrap();
    assert_eq!(root.sublayers(), Some(header.sublayers.clone()));
    assert_eq!(root.start_time_code(), Some(1.0));
    assert_eq!(root.end_time_code(), Some(48.0));
    assert_eq!(root.time_codes_per_second(), Some(24.0));
    assert_eq!(root.frames_per_second(), Some(12.0));
    assert_eq!(root.documentation().as_deref(), Some("why"));
    assert_eq!(
        root.default_prim().map(|t| t.as_str().to_string()),
        Some("Arm".into())
    );
    assert_eq!(field(&l, "/", "upAxis"), Some(Value::token("Z")));
    assert_eq!(field(&l, "/", "metersPerUnit"), Some(Value::Double(0.01)));

    let mut bare = LayerFile::create(Path::new("bare.usda"));
    bare.edit("header", |s| s.header(&LayerHeader::default()))
        .unwrap();
    let l = round_trip(&bare);
    assert_eq!(l.pseudo_root().and_then(|r| r.sublayers()), None);
    assert_eq!(field(&l, "/", "upAxis"), None);
    assert_eq!(field(&l, "/", "startTimeCode"), None);
}

#[test]
fn attributes_take_defaults_samples_blocks_and_metadata() {
    let mut file = LayerFile::create(Path::new("out.usda"));
    file.edit("attributes", |s| {
        s.over("/M")?;
        s.attribute("/M", "a", "float[]")?
            .set_default(Value::FloatVec(vec![1.0]))?
            .set_metadata("interpolation", Value::token("vertex"));
        s.attribute("/M", "b", "float[]")?.set_samples(vec![
            (2.0, Value::FloatVec(vec![2.0])),
            (1.0, Value::FloatVec(vec![1.0])),
        ]);
        s.attribute("/M", "c", "int[]")?.block()?;
        s.uniform("/M", "d", "token")?
            .set_default(Value::token("x"))?;
        // Declared once: a second declaration keeps the first type.
        s.attribute("/M", "a", "double[]")?;
        Ok(())
    })
    .unwrap();
    let l = round_trip(&file);
    assert_eq!(
        field(&l, "/M", "specifier"),
        Some(Value::Specifier(Specifier::Over))
    );
    assert_eq!(
        field(&l, "/M.a", "default"),
        Some(Value::FloatVec(vec![1.0]))
    );
    assert_eq!(
        field(&l, "/M.a", "interpolation"),
        Some(Value::token("vertex"))
    );
    assert_eq!(field(&l, "/M.a", "typeName"), Some(Value::token("float[]")));
    let samples = l
        .attribute("/M.b")
        .unwrap()
        .unwrap()
        .time_samples()
        .unwrap();
    assert_eq!(
        samples.iter().map(|(t, _)| *t).collect::<Vec<_>>(),
        vec![1.0, 2.0],
        "samples are sorted by time"
    );
    assert_eq!(field(&l, "/M.c", "default"), Some(Value::ValueBlock));
    assert_eq!(
        field(&l, "/M.d", "variability"),
        Some(Value::Variability(Variability::Uniform))
    );
    assert!(file.to_text().unwrap().contains("uniform token d = \"x\""));
}

#[test]
fn relationships_are_set_to_exactly_their_targets() {
    let mut file = LayerFile::create(Path::new("out.usda"));
    file.edit("targets", |s| {
        s.set_targets("/M", "r", &["/A", "/B"])?;
        s.set_targets("/M", "r", &["/C"])?;
        s.set_targets("/M", "none", &[])
    })
    .unwrap();
    let l = round_trip(&file);
    let targets = |name: &str| match field(&l, &format!("/M.{name}"), "targetPaths") {
        Some(Value::PathListOp(op)) => (op.explicit, op.explicit_items),
        other => panic!("{other:?}"),
    };
    assert_eq!(targets("r"), (true, vec![sdf::Path::new("/C").unwrap()]));
    assert_eq!(targets("none"), (true, vec![]));
}

#[test]
fn api_schemas_are_applied_once_and_removed_by_deleting() {
    let mut file = LayerFile::create(Path::new("out.usda"));
    let api = |file: &LayerFile| match field(file.layer(), "/M", "apiSchemas") {
        Some(Value::TokenListOp(op)) => op,
        other => panic!("{other:?}"),
    };
    file.edit("api", |s| {
        s.over("/M")?;
        s.apply_api("/M", "SkelBindingAPI")?;
        s.apply_api("/M", "SkelBindingAPI")
    })
    .unwrap();
    let op = api(&file);
    assert_eq!(op.prepended_items, vec![Token::new("SkelBindingAPI")]);
    file.edit("api", |s| s.remove_api("/M", "SkelBindingAPI"))
        .unwrap();
    let op = api(&file);
    assert!(op.prepended_items.is_empty());
    assert_eq!(op.deleted_items, vec![Token::new("SkelBindingAPI")]);
    // Re-applying undoes the delete.
    file.edit("api", |s| s.apply_api("/M", "SkelBindingAPI"))
        .unwrap();
    let op = api(&file);
    assert!(op.deleted_items.is_empty());
    assert_eq!(op.prepended_items, vec![Token::new("SkelBindingAPI")]);
}

#[test]
fn a_failed_edit_changes_nothing_and_says_where() {
    let mut file = LayerFile::create(Path::new("out.usda"));
    let before = file.to_text().unwrap();
    let e = file
        .edit("cannot build the layer", |s| {
            s.over("/M")?;
            s.attribute("/M", "not a name", "float")?;
            Ok(())
        })
        .unwrap_err();
    assert!(e.message.starts_with("cannot build the layer: "), "{e}");
    assert_eq!(e.file, Path::new("out.usda"));
    assert_eq!(file.to_text().unwrap(), before);
}

#[test]
fn a_saved_layer_opens_again() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["x.usda", "x.usdc"] {
        let path = dir.path().join(name);
        let mut file = LayerFile::create(&path);
        assert!(file.was_created());
        file.edit("save", |s| {
            s.define("/M", "Mesh")?;
            s.remove_property("/M", "missing").map(|_| ())
        })
        .unwrap();
        file.save().unwrap();
        let again = LayerFile::open_or_create(&path).unwrap();
        assert!(!again.was_created());
        assert_eq!(again.path(), std::fs::canonicalize(&path).unwrap());
        assert_eq!(
            field(again.layer(), "/M", "typeName"),
            Some(Value::token("Mesh"))
        );
    }
    assert!(LayerFile::open(&dir.path().join("missing.usda")).is_err());
}

#[test]
fn relative_paths_climb_and_descend() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("shots/sh010");
    let b = dir.path().join("assets/arm");
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(b.join("shot.usda"), "#usda 1.0\n").unwrap();
    assert_eq!(
        relative_path(&b.join("shot.usda"), &a).unwrap(),
        "../../assets/arm/shot.usda"
    );
    assert_eq!(
        relative_path(&b.join("shot.usda"), &b).unwrap(),
        "./shot.usda"
    );
    // Lexical: `..` folds before comparing.
    assert_eq!(
        relative_path(&a.join("../../assets/arm/shot.usda"), &b).unwrap(),
        "./shot.usda"
    );
    assert_eq!(
        sublayer_path(&b.join("shot.usda"), &a.join("out.usdc")).unwrap(),
        "../../assets/arm/shot.usda"
    );
    assert!(sublayer_path(&b.join("shot.usda"), &a.join("out.txt")).is_err());
}
