//! Authoring layers: the one place that builds specs. Baked, refined and rig layers all go
//! through it — a [`LayerFile`] to create or open a layer and save it atomically, [`Specs`] to
//! author inside one edit (header metadata, `over`/`def` prims, attributes with a default or a
//! whole time-sample map, blocks, relationship targets, API schema list ops), and
//! [`relative_path`], the one policy for the asset paths a written layer uses to name another.
//!
//! An edit is all or nothing: openusd rolls the layer back when the closure fails.

use crate::error::UsdError;
use openusd::sdf::{
    self, AttributeSpecMut, AuthoringError, FieldKey, LayerOffset, PrimSpecMut,
    RelationshipSpecMut, Specifier, TokenListOp, Value, Variability,
};
use openusd::tf::Token;
use std::path::{Component, Path, PathBuf};

/// A layer's own metadata, as written layers carry it. `None` fields are not authored.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayerHeader {
    /// Asset paths, strongest first.
    pub sublayers: Vec<String>,
    /// `startTimeCode` and `endTimeCode`.
    pub time_codes: Option<(f64, f64)>,
    pub time_codes_per_second: Option<f64>,
    pub frames_per_second: Option<f64>,
    pub up_axis: Option<String>,
    pub meters_per_unit: Option<f64>,
    pub documentation: Option<String>,
    pub default_prim: Option<String>,
}

impl LayerHeader {
    /// The header of a layer over the stage `reader` read, which it names by `sublayer`: that
    /// stage as its one sublayer and the stage's own metadata (its frame range where authored,
    /// its rates — a sublayer's time samples are otherwise scaled to the new layer's —, `upAxis`,
    /// `metersPerUnit`, `defaultPrim`), so it reads as the stage does.
    pub fn over(reader: &crate::StageReader, sublayer: &str, documentation: String) -> LayerHeader {
        let time = reader.time_range();
        LayerHeader {
            sublayers: vec![sublayer.to_string()],
            time_codes: reader
                .has_authored_time_range()
                .then_some((time.start, time.end)),
            time_codes_per_second: Some(time.time_codes_per_second),
            frames_per_second: Some(time.frames_per_second),
            up_axis: reader.root_metadata_token(crate::tokens::UP_AXIS),
            meters_per_unit: reader.root_metadata_double(crate::tokens::METERS_PER_UNIT),
            documentation: Some(documentation),
            default_prim: reader.default_prim(),
        }
    }
}

/// A layer to author, and the file it is saved to.
pub struct LayerFile {
    path: PathBuf,
    layer: sdf::Layer,
    created: bool,
}

impl LayerFile {
    /// A new empty layer that [`save`](Self::save) writes to `path`.
    pub fn create(path: &Path) -> LayerFile {
        LayerFile {
            path: path.to_path_buf(),
            layer: sdf::Layer::new_anonymous(path.display()),
            created: true,
        }
    }

    /// The layer in the file at `path`, opened on its own (not through a stage).
    pub fn open(path: &Path) -> Result<LayerFile, UsdError> {
        let abs = std::fs::canonicalize(path).map_err(|e| UsdError::file(path, e))?;
        let layer = sdf::Layer::open(abs.to_string_lossy())
            .map_err(|e| UsdError::file(path, format!("cannot open layer: {e}")))?;
        Ok(LayerFile {
            path: abs,
            layer,
            created: false,
        })
    }

    /// [`open`](Self::open) when `path` exists, else [`create`](Self::create).
    pub fn open_or_create(path: &Path) -> Result<LayerFile, UsdError> {
        match path.exists() {
            true => LayerFile::open(path),
            false => Ok(LayerFile::create(path)),
        }
    }

    /// [`open_or_create`](Self::open_or_create) for a layer to edit in place: refuses formats
    /// that cannot be (a .usdz), naming `what` ("rig layers") in the message.
    pub fn open_editable(path: &Path, what: &str) -> Result<LayerFile, UsdError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !matches!(ext, "usda" | "usdc" | "usd") {
            return Err(UsdError::file(
                path,
                format!("{what} must be .usda, .usdc or .usd (a .usdz cannot be edited in place)"),
            ));
        }
        LayerFile::open_or_create(path)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the layer is new (not read from a file).
    pub fn was_created(&self) -> bool {
        self.created
    }

    pub fn layer(&self) -> &sdf::Layer {
        &self.layer
    }

    /// The sublayer asset paths as authored, strongest first.
    pub fn sublayers(&self) -> Vec<String> {
        self.layer
            .pseudo_root()
            .and_then(|r| r.get::<Vec<String>>(FieldKey::SubLayers.as_str()))
            .unwrap_or_default()
    }

    /// Runs `f` as one edit; on failure nothing changes and the error reads `context: why`.
    pub fn edit(
        &mut self,
        context: &str,
        f: impl FnOnce(&mut Specs<'_, '_>) -> Result<(), AuthoringError>,
    ) -> Result<(), UsdError> {
        self.layer
            .edit(|l| f(&mut Specs { edit: l }))
            .map(|_| ())
            .map_err(|e| UsdError::file(&self.path, format!("{context}: {e}")))
    }

    /// The layer as usda text (for dry runs and reviews).
    pub fn to_text(&self) -> Result<String, UsdError> {
        self.layer
            .export_to_string()
            .map_err(|e| UsdError::file(&self.path, format!("cannot serialise: {e}")))
    }

    /// Puts the layer back as `text` (an earlier [`to_text`](Self::to_text)), for an edit a
    /// later check refused; the file is not touched.
    pub fn restore(&mut self, text: &str) -> Result<(), UsdError> {
        self.layer = sdf::Layer::from_bytes(self.path.display(), text.as_bytes().to_vec())
            .map_err(|e| UsdError::file(&self.path, format!("cannot restore the layer: {e}")))?;
        Ok(())
    }

    /// Writes the layer to its file atomically ([`crate::write::save_layer_atomic`]).
    pub fn save(&self) -> Result<(), UsdError> {
        crate::write::save_layer_atomic(&self.layer, &self.path)
    }
}

/// The specs of a layer during one [`LayerFile::edit`]. Prims and properties are named by path
/// strings (`/Arm/Mesh`, and a property name such as `points`).
pub struct Specs<'e, 'l> {
    edit: &'e mut sdf::LayerEdit<'l>,
}

fn property_path(prim: &str, name: &str) -> Result<sdf::Path, AuthoringError> {
    Ok(sdf::Path::new(&format!("{prim}.{name}"))?)
}

fn path(p: &str) -> Result<sdf::Path, AuthoringError> {
    Ok(sdf::Path::new(p)?)
}

impl<'l> Specs<'_, 'l> {
    /// Authors `h`, in the order a header reads: sublayers, time codes and rates, stage
    /// metadata, documentation, default prim.
    pub fn header(&mut self, h: &LayerHeader) -> Result<(), AuthoringError> {
        {
            let mut root = self.edit.pseudo_root_mut()?;
            for (i, sub) in h.sublayers.iter().enumerate() {
                root.insert_sublayer(i, sub.clone(), LayerOffset::IDENTITY);
            }
            if let Some((start, end)) = h.time_codes {
                root.set_start_time_code(start);
                root.set_end_time_code(end);
            }
            if let Some(tcps) = h.time_codes_per_second {
                root.set_time_codes_per_second(tcps);
            }
            if let Some(fps) = h.frames_per_second {
                root.set_frames_per_second(fps);
            }
            if let Some(up) = &h.up_axis {
                root.set(crate::tokens::UP_AXIS, Value::token(up.as_str()));
            }
            if let Some(m) = h.meters_per_unit {
                root.set(crate::tokens::METERS_PER_UNIT, Value::Double(m));
            }
            if let Some(doc) = &h.documentation {
                root.set_documentation(doc.clone());
            }
        }
        if let Some(dp) = &h.default_prim {
            self.edit.set_default_prim(dp.as_str())?;
        }
        Ok(())
    }

    /// Adds `sublayer` as the strongest sublayer.
    pub fn insert_sublayer(&mut self, sublayer: &str) -> Result<(), AuthoringError> {
        self.edit.pseudo_root_mut()?.insert_sublayer(
            0,
            sublayer.to_string(),
            LayerOffset::IDENTITY,
        );
        Ok(())
    }

    /// Whether the layer has a prim spec at `prim`.
    pub fn has_prim(&mut self, prim: &str) -> Result<bool, AuthoringError> {
        Ok(self.edit.prim_mut(prim)?.is_some())
    }

    /// Whether the layer has an attribute spec for `prim.name`.
    pub fn has_attribute(&self, prim: &str, name: &str) -> Result<bool, AuthoringError> {
        let p = property_path(prim, name)?;
        Ok(self.edit.data().spec_type(&p) == Some(sdf::SpecType::Attribute))
    }

    /// A field of `prim.name`'s spec in this layer, if authored here.
    fn property_field(
        &self,
        prim: &str,
        name: &str,
        field: FieldKey,
    ) -> Result<Option<Value>, AuthoringError> {
        let p = property_path(prim, name)?;
        Ok(match self.edit.data().try_field(&p, field.as_str()) {
            Ok(Some(v)) => Some(v.into_owned()),
            _ => None,
        })
    }

    /// The type `prim.name` is declared as in this layer (`double3`, ...), if it is.
    pub fn attribute_type(&self, prim: &str, name: &str) -> Result<Option<String>, AuthoringError> {
        Ok(match self.property_field(prim, name, FieldKey::TypeName)? {
            Some(Value::Token(t)) => Some(t.as_str().to_string()),
            Some(Value::String(s)) => Some(s),
            _ => None,
        })
    }

    /// `prim.name`'s time samples as this layer authors them (none when it does not).
    pub fn time_samples(
        &self,
        prim: &str,
        name: &str,
    ) -> Result<Vec<(f64, Value)>, AuthoringError> {
        Ok(
            match self.property_field(prim, name, FieldKey::TimeSamples)? {
                Some(Value::TimeSamples(samples)) => samples,
                _ => Vec::new(),
            },
        )
    }

    /// `prim.name`'s default value as this layer authors it.
    pub fn default_value(&self, prim: &str, name: &str) -> Result<Option<Value>, AuthoringError> {
        self.property_field(prim, name, FieldKey::Default)
    }

    /// Makes sure `prim` has a spec, `over` where it is new (an existing spec is kept as it is).
    pub fn over(&mut self, prim: &str) -> Result<(), AuthoringError> {
        PrimSpecMut::over(self.edit.data_mut(), prim)?;
        Ok(())
    }

    /// Defines `prim` as a `type_name` (`def`).
    pub fn define(&mut self, prim: &str, type_name: &str) -> Result<(), AuthoringError> {
        PrimSpecMut::new(self.edit.data_mut(), prim, Specifier::Def, type_name)?;
        Ok(())
    }

    /// Removes the spec at `path` (a prim with everything under it, or a property); whether
    /// there was one.
    pub fn remove(&mut self, path: &sdf::Path) -> Result<bool, AuthoringError> {
        self.edit.remove_spec(path)
    }

    /// Removes `prim.name`'s spec, if any.
    pub fn remove_property(&mut self, prim: &str, name: &str) -> Result<bool, AuthoringError> {
        self.edit.remove_spec(&property_path(prim, name)?)
    }

    /// A varying attribute, declared as `ty` unless the layer already declares it (openusd
    /// refuses to re-declare; an existing declaration is kept).
    pub fn attribute(
        &mut self,
        prim: &str,
        name: &str,
        ty: &str,
    ) -> Result<Attribute<'_, 'l>, AuthoringError> {
        self.declare(prim, name, ty, Variability::Varying)
    }

    /// A uniform attribute, declared as [`attribute`](Self::attribute) declares.
    pub fn uniform(
        &mut self,
        prim: &str,
        name: &str,
        ty: &str,
    ) -> Result<Attribute<'_, 'l>, AuthoringError> {
        self.declare(prim, name, ty, Variability::Uniform)
    }

    fn declare(
        &mut self,
        prim: &str,
        name: &str,
        ty: &str,
        variability: Variability,
    ) -> Result<Attribute<'_, 'l>, AuthoringError> {
        let path = property_path(prim, name)?;
        if self.edit.data().spec_type(&path) != Some(sdf::SpecType::Attribute) {
            AttributeSpecMut::new(self.edit.data_mut(), path.clone(), ty, variability, false)?;
        }
        Ok(Attribute {
            edit: &mut *self.edit,
            path,
        })
    }

    /// Sets `prim.name`'s targets to exactly `targets` (none: bound to nothing), declaring a
    /// uniform relationship unless the layer has one.
    pub fn set_targets(
        &mut self,
        prim: &str,
        name: &str,
        targets: &[&str],
    ) -> Result<(), AuthoringError> {
        let rel = property_path(prim, name)?;
        if self.edit.data().spec_type(&rel) != Some(sdf::SpecType::Relationship) {
            RelationshipSpecMut::new(
                self.edit.data_mut(),
                rel.clone(),
                Variability::Uniform,
                false,
            )?;
        }
        let targets: Vec<sdf::Path> = targets.iter().map(|t| path(t)).collect::<Result<_, _>>()?;
        self.edit.data_mut().set_field(
            &rel,
            FieldKey::TargetPaths.as_str(),
            Value::PathListOp(sdf::PathListOp::explicit(targets)),
        );
        Ok(())
    }

    /// Sets a field of the prim spec at `prim` (e.g. `clips`).
    pub fn set_prim_field(
        &mut self,
        prim: &str,
        field: &str,
        value: Value,
    ) -> Result<(), AuthoringError> {
        let p = path(prim)?;
        self.edit.data_mut().set_field(&p, field, value);
        Ok(())
    }

    /// `prim`'s `apiSchemas` list op as this layer authors it (empty when it does not).
    fn api_schemas(&self, prim: &sdf::Path) -> TokenListOp {
        match self
            .edit
            .data()
            .try_field(prim, FieldKey::ApiSchemas.as_str())
        {
            Ok(Some(v)) => match v.into_owned() {
                Value::TokenListOp(op) => op,
                _ => TokenListOp::default(),
            },
            _ => TokenListOp::default(),
        }
    }

    fn set_api_schemas(&mut self, prim: &sdf::Path, op: TokenListOp) {
        self.edit
            .data_mut()
            .set_field(prim, FieldKey::ApiSchemas.as_str(), Value::TokenListOp(op));
    }

    /// Applies API schema `api` to `prim` in this layer: prepended (or added to an explicit
    /// list) unless listed already, and no longer deleted.
    pub fn apply_api(&mut self, prim: &str, api: &'static str) -> Result<(), AuthoringError> {
        let p = path(prim)?;
        let mut op = self.api_schemas(&p);
        let api = Token::new(api);
        op.deleted_items.retain(|t| *t != api);
        let listed = op.prepended_items.contains(&api)
            || op.explicit_items.contains(&api)
            || op.appended_items.contains(&api);
        if !listed {
            if op.explicit {
                op.explicit_items.push(api);
            } else {
                op.prepended_items.push(api);
            }
        }
        self.set_api_schemas(&p, op);
        Ok(())
    }

    /// Un-applies `api` from `prim`: removed from this layer's lists and, unless the list is
    /// explicit, deleted, since a weaker layer may apply it.
    pub fn remove_api(&mut self, prim: &str, api: &'static str) -> Result<(), AuthoringError> {
        let p = path(prim)?;
        let mut op = self.api_schemas(&p);
        let api = Token::new(api);
        op.prepended_items.retain(|t| *t != api);
        op.appended_items.retain(|t| *t != api);
        op.explicit_items.retain(|t| *t != api);
        op.added_items.retain(|t| *t != api);
        if !op.explicit && !op.deleted_items.contains(&api) {
            op.deleted_items.push(api);
        }
        self.set_api_schemas(&p, op);
        Ok(())
    }
}

/// One declared attribute during an edit.
pub struct Attribute<'a, 'l> {
    edit: &'a mut sdf::LayerEdit<'l>,
    path: sdf::Path,
}

impl Attribute<'_, '_> {
    /// Sets the default value, coerced to the declared type.
    pub fn set_default(&mut self, value: Value) -> Result<&mut Self, AuthoringError> {
        let path = self.path.clone();
        match self.edit.attribute_mut(path.clone())? {
            Some(mut spec) => spec.set_default(value)?,
            None => {
                return Err(AuthoringError::InvalidPath {
                    path,
                    reason: "not an attribute spec",
                })
            }
        }
        Ok(self)
    }

    /// Blocks the value: weaker layers' defaults and samples no longer show.
    pub fn block(&mut self) -> Result<&mut Self, AuthoringError> {
        self.set_default(Value::ValueBlock)
    }

    /// Sets every time sample at once. Written whole because openusd rewrites the sample map on
    /// each per-sample write, which is quadratic in the sample count.
    pub fn set_samples(&mut self, samples: Vec<(f64, Value)>) -> &mut Self {
        self.edit.data_mut().set_field(
            &self.path,
            FieldKey::TimeSamples.as_str(),
            Value::TimeSamples(sdf::normalize_time_samples(samples)),
        );
        self
    }

    /// Sets a metadata field (e.g. `interpolation`, `elementSize`).
    pub fn set_metadata(&mut self, field: &str, value: Value) -> &mut Self {
        self.edit.data_mut().set_field(&self.path, field, value);
        self
    }
}

/// The asset path by which a layer in directory `from` names `target`: relative, with `/`
/// separators, starting `./` or `../` (so USD anchors it to the layer, not a search path).
///
/// Lexical, like USD's anchoring: symlinks are not resolved, since a layer's relative asset
/// paths are read from the directory its identifier names, which may itself be a link.
pub fn relative_path(target: &Path, from: &Path) -> Result<String, String> {
    let target = lexical_absolute(target).map_err(|e| format!("cannot resolve path: {e}"))?;
    let from =
        lexical_absolute(from).map_err(|e| format!("cannot resolve {}: {e}", from.display()))?;
    let t: Vec<Component> = target.components().collect();
    let f: Vec<Component> = from.components().collect();
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = std::iter::repeat_n("..".to_string(), f.len() - common).collect();
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    let rel = parts.join("/");
    Ok(if rel.starts_with("..") {
        rel
    } else {
        format!("./{rel}")
    })
}

/// [`relative_path`] from the directory of the layer to be written at `out` (as
/// [`crate::write::check_output`] names it), with the error naming `target`.
pub fn sublayer_path(target: &Path, out: &Path) -> Result<String, UsdError> {
    let (dir, _) = crate::write::check_output(out)?;
    relative_path(target, &dir).map_err(|m| UsdError::file(target, m))
}

/// `path` made absolute against the working directory, with `.` and `..` folded away, without
/// touching the file system beyond reading the working directory.
fn lexical_absolute(path: &Path) -> std::io::Result<PathBuf> {
    let mut out = PathBuf::new();
    for c in std::path::absolute(path)?.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
