//! Writing layers to disk: buffered, atomic (a temporary file beside the destination, renamed
//! into place), the format chosen by the extension.

use crate::error::UsdError;
use openusd::sdf;
use std::path::{Path, PathBuf};

/// Writes `layer` to `path` so that `path` holds either its previous content or the complete
/// new layer, never a partial one.
pub fn save_layer_atomic(layer: &sdf::Layer, path: &Path) -> Result<(), UsdError> {
    let (dir, ext) = check_output(path)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("layer");
    let kept = std::fs::metadata(path).ok().map(|m| m.permissions());
    let (prefix, suffix) = (format!(".{name}."), format!(".{ext}"));
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(&suffix);
    // tempfile's default mode is 0600 (private scratch files), and the rename would carry it
    // over: bakes and rig layers unreadable to render nodes and colleagues running as other
    // users. 0666 goes through the umask like any program's new file; a rewritten file then gets
    // its own mode back.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(&dir).map_err(|e| {
        UsdError::file(
            path,
            format!("cannot create a temporary file in {}: {e}", dir.display()),
        )
    })?;
    write_layer(layer, tmp.as_file(), ext)
        .map_err(|e| UsdError::file(path, format!("cannot write: {e}")))?;
    if let Some(mode) = kept {
        tmp.as_file().set_permissions(mode).map_err(|e| {
            UsdError::file(path, format!("cannot keep the file's permissions: {e}"))
        })?;
    }
    tmp.persist(path).map_err(|e| {
        UsdError::file(
            path,
            format!("cannot move the finished file into place: {}", e.error),
        )
    })?;
    Ok(())
}

/// Checks that `path` can take a layer before any work is done: a layer extension and an
/// existing directory. Returns the directory and the extension.
pub fn check_output(path: &Path) -> Result<(PathBuf, &str), UsdError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !matches!(ext, "usda" | "usdc" | "usd") {
        return Err(UsdError::file(
            path,
            "output must end in .usda, .usdc or .usd",
        ));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(UsdError::file(
            path,
            format!("output directory {} does not exist", dir.display()),
        ));
    }
    Ok((dir, ext))
}

/// Serialises `layer` into `file` through a buffer (openusd's own export writes unbuffered).
/// Like USD's own `SafeOutputFile`, it does not fsync: the rename keeps readers from ever seeing a
/// partial file, and durability across a power cut is the file system's business.
fn write_layer(layer: &sdf::Layer, file: &std::fs::File, ext: &str) -> Result<(), String> {
    use std::io::Write;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    match ext {
        "usda" => {
            openusd::usda::TextWriter::write(layer.data(), &mut w).map_err(|e| e.to_string())?
        }
        _ => openusd::usdc::CrateWriter::write(layer.data(), &mut w).map_err(|e| e.to_string())?,
    }
    w.flush().map_err(|e| e.to_string())
}

#[cfg(test)]
#[cfg(unix)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn mode(p: &Path) -> u32 {
        std::fs::metadata(p).unwrap().permissions().mode() & 0o777
    }

    /// A new layer gets the mode any new file gets here (the umask's), not tempfile's 0600; a
    /// rewritten layer keeps the mode it had.
    #[test]
    fn new_layers_follow_the_umask_and_rewrites_keep_their_mode() {
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.txt");
        std::fs::File::create(&plain).unwrap();
        let layer = sdf::Layer::new_anonymous("t.usda");
        let out = dir.path().join("new.usda");
        save_layer_atomic(&layer, &out).unwrap();
        assert_eq!(mode(&out), mode(&plain));

        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
        save_layer_atomic(&layer, &out).unwrap();
        assert_eq!(mode(&out), 0o640);
    }
}
