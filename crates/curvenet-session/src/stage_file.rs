//! Where a session's new layers are sublayered on save, and the stage file that takes them when
//! the stage's root layer is not ours to rewrite.
//!
//! A new edit layer (or animation layer) must be sublayered somewhere for the stage to show it.
//! When the stage's root layer is a text layer (`.usda`, or a `.usd` holding text), saving adds
//! the sublayer there, as it always has. A character asset as it was handed over — a package
//! (`.usdz`) or a binary crate file (`.usdc`, or a `.usd` holding one) — is never rewritten:
//! saving instead writes a **stage file** beside the edit layer, `<layer stem>.stage.usda`
//! (`rig.usda` → `rig.stage.usda`), whose sublayers are the animation layer (if any), the edit
//! layer and the asset (strongest first, by relative paths), and which carries the asset's stage
//! metadata (time codes and rates, `upAxis`, `metersPerUnit`, `defaultPrim`) so that it reads as
//! the asset does. Opening the stage file shows the asset with the edits.
//!
//! A later session on the asset with the same layer finds that stage file and continues through
//! it (it is a text layer, so a new animation layer is sublayered into it); a session opened on
//! the stage file itself is an ordinary session on a text root. A file of that name that does not
//! sublayer the asset is refused, never overwritten.

use crate::session::{same_file, EditError};
use curvenet_usd::layer::{LayerFile, LayerHeader};
use curvenet_usd::StageReader;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The stage file saving writes beside `layer` when the root layer must not be rewritten:
/// `<layer stem>.stage.usda` in the layer's directory.
pub fn stage_file_for(layer: &Path) -> PathBuf {
    let stem = layer
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "layer".to_string());
    layer.with_file_name(format!("{stem}.stage.usda"))
}

/// Whether saving may add sublayers to the root layer at `root`: a text layer (`.usda`, or a
/// `.usd` whose content is text). A package (`.usdz`) or a binary crate file (`.usdc`, a binary
/// `.usd`) is an asset as it was handed over, and is never rewritten.
pub fn rewritable_root(root: &Path) -> bool {
    match root.extension().and_then(|e| e.to_str()) {
        Some("usda") => true,
        Some("usd") => {
            let mut head = [0u8; 5];
            std::fs::File::open(root)
                .and_then(|mut f| f.read_exact(&mut head))
                .is_ok_and(|()| &head == b"#usda")
        }
        _ => false,
    }
}

/// Whether `path` is a USD package, which no layer edit can go into.
pub(crate) fn is_package(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "usdz")
}

/// Whether the stage file `file` exists already (on disk, or as an override) and sublayers
/// `asset`, so a session continues through it. A file there that does not sublayer the asset is
/// refused: it is not ours to overwrite.
pub(crate) fn existing(
    file: &Path,
    asset: &Path,
    overrides: &[(PathBuf, String)],
) -> Result<bool, EditError> {
    let overridden = overrides.iter().find(|(p, _)| same_file(p, file));
    if overridden.is_none() && !file.exists() {
        return Ok(false);
    }
    let refuse = |why: String| {
        EditError::Other {
        file: file.to_path_buf(),
        message: format!(
            "{why}; saving would write this stage file (the edit layer sublayered over {}, which is not rewritten), so move it away or name another layer",
            asset.display()
        ),
    }
    };
    let mut layer = LayerFile::open_or_create(file).map_err(|e| refuse(e.to_string()))?;
    if let Some((_, text)) = overridden {
        layer.restore(text).map_err(|e| refuse(e.to_string()))?;
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let names_asset = layer.sublayers().iter().any(|sub| {
        let p = Path::new(sub);
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            dir.join(p)
        };
        same_file(&p, asset)
    });
    match names_asset {
        true => Ok(true),
        false => Err(refuse(format!(
            "exists and does not sublayer {}",
            asset.display()
        ))),
    }
}

/// The header of a new stage file at `file` over `asset` (read by `reader`): the asset as its
/// only sublayer, and the asset's stage metadata, so the stage file reads as the asset does (a
/// sublayer's own `timeCodesPerSecond` would otherwise be scaled to the stage file's).
pub(crate) fn header(
    reader: &StageReader,
    asset: &Path,
    file: &Path,
) -> Result<LayerHeader, EditError> {
    let entry = sublayer_path(asset, file);
    let documentation = format!(
        "curvenet {}: the edit layers sublayered over {entry}, which is never rewritten; open this file to see the edits",
        env!("CARGO_PKG_VERSION")
    );
    Ok(LayerHeader::over(reader, &entry, documentation))
}

/// How a layer at `layer` names `target` as a sublayer: relative to its directory, as bakes and
/// root layers do.
pub(crate) fn sublayer_path(target: &Path, layer: &Path) -> String {
    let dir = match layer.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    curvenet_usd::layer::relative_path(target, dir).unwrap_or_else(|_| target.display().to_string())
}

/// The root layer at `root` with `subs` sublayered (in order, each becoming the strongest), and
/// whether any was added: the new stage file from `new` when the session writes one, else the
/// text layer on disk.
pub(crate) fn root_with(
    root: &Path,
    new: Option<&LayerHeader>,
    subs: &[&String],
) -> Result<(LayerFile, bool), EditError> {
    match new {
        Some(header) => {
            let mut header = header.clone();
            for sub in subs {
                header.sublayers.insert(0, (*sub).clone());
            }
            let mut layer = LayerFile::create(root);
            layer.edit("cannot build the stage file", |s| s.header(&header))?;
            Ok((layer, true))
        }
        None => {
            let mut layer = LayerFile::open_editable(root, "root layers")?;
            let mut added = false;
            for sub in subs {
                if !layer.sublayers().iter().any(|s| s == *sub) {
                    layer.edit("cannot edit layer", |s| s.insert_sublayer(sub))?;
                    added = true;
                }
            }
            Ok((layer, added))
        }
    }
}
