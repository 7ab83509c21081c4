//! Opening a stage with some layers replaced by unsaved content: an editor previews its pending
//! edit through the evaluator without writing anything.
//!
//! A resolver wraps openusd's default one and serves the given layers from memory under their
//! own identifiers, so sublayer and asset paths authored in them anchor exactly as they do on
//! disk (a layer that does not exist yet resolves too).

use openusd::ar::{Asset, AssetBuffer, DefaultResolver, ResolvedPath, Resolver};
use std::collections::HashMap;
use std::io;
use std::path::{Component, Path, PathBuf};

/// The spelling openusd's default resolver gives a layer's identifier: absolute, the real path
/// when the file exists, else lexically normalised.
pub(crate) fn identifier(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    if let Ok(real) = abs.canonicalize() {
        return real;
    }
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

pub(crate) struct OverlayResolver {
    inner: DefaultResolver,
    /// Layer identifier → where it is served from (a name beside it, see [`served_path`]).
    served: HashMap<PathBuf, PathBuf>,
    /// Served location → the layer's bytes.
    bytes: HashMap<PathBuf, Vec<u8>>,
}

/// Where an overridden layer resolves to. Overrides are usda text, and openusd picks a layer's
/// format by its resolved extension, so a `.usdc` layer is served under a `.usda` name in the
/// same directory (relative paths in it still anchor beside the real file).
fn served_path(id: &Path) -> PathBuf {
    match id.extension().and_then(|e| e.to_str()) {
        Some("usda") => id.to_path_buf(),
        _ => {
            let mut name = id.as_os_str().to_os_string();
            name.push(".pending.usda");
            PathBuf::from(name)
        }
    }
}

impl OverlayResolver {
    pub(crate) fn new(overrides: &[(PathBuf, String)]) -> OverlayResolver {
        let mut served = HashMap::new();
        let mut bytes = HashMap::new();
        for (path, text) in overrides {
            let id = identifier(path);
            let at = served_path(&id);
            bytes.insert(at.clone(), text.as_bytes().to_vec());
            served.insert(id, at);
        }
        OverlayResolver {
            inner: DefaultResolver::new(),
            served,
            bytes,
        }
    }

    fn lookup(&self, asset_path: &str) -> Option<&PathBuf> {
        if asset_path.is_empty() {
            return None;
        }
        self.served.get(&identifier(Path::new(asset_path)))
    }
}

impl Resolver for OverlayResolver {
    fn create_identifier(&self, asset_path: &str, anchor: Option<&ResolvedPath>) -> String {
        // A served `.usdc` anchors as its real self.
        let real = anchor.and_then(|a| {
            let a: &Path = a;
            self.served
                .iter()
                .find_map(|(id, at)| (at.as_path() == a).then(|| ResolvedPath::new(id)))
        });
        let anchor = real.as_ref().or(anchor);
        // A bare relative path (`rig/new.usda`) is a search path to openusd, found beside the
        // anchor only when a file is there: a pending layer may have no file yet.
        if let Some(dir) = anchor.and_then(|a| a.parent()) {
            let candidate = identifier(&dir.join(asset_path));
            if Path::new(asset_path).is_relative() && self.served.contains_key(&candidate) {
                return candidate.to_string_lossy().into_owned();
            }
        }
        self.inner.create_identifier(asset_path, anchor)
    }

    fn resolve(&self, asset_path: &str) -> Option<ResolvedPath> {
        match self.lookup(asset_path) {
            Some(at) => Some(ResolvedPath::new(at)),
            None => self.inner.resolve(asset_path),
        }
    }

    fn resolve_for_new_asset(&self, asset_path: &str) -> Option<ResolvedPath> {
        self.inner.resolve_for_new_asset(asset_path)
    }

    fn open_asset(&self, resolved_path: &ResolvedPath) -> io::Result<Box<dyn Asset>> {
        let at: &Path = resolved_path;
        match self.bytes.get(at) {
            Some(b) => Ok(Box::new(io::Cursor::new(AssetBuffer::Owned(b.clone())))),
            None => self.inner.open_asset(resolved_path),
        }
    }

    fn get_extension<'a>(&self, asset_path: &'a str) -> &'a str {
        self.inner.get_extension(asset_path)
    }

    fn is_context_dependent_path(&self, asset_path: &str) -> bool {
        self.inner.is_context_dependent_path(asset_path)
    }

    fn in_memory_identifier<'a>(&self, asset_path: &'a str) -> std::borrow::Cow<'a, str> {
        self.inner.in_memory_identifier(asset_path)
    }

    fn get_modification_timestamp(
        &self,
        asset_path: &str,
        resolved_path: &ResolvedPath,
    ) -> Option<std::time::SystemTime> {
        let at: &Path = resolved_path;
        if self.bytes.contains_key(at) {
            return None;
        }
        self.inner
            .get_modification_timestamp(asset_path, resolved_path)
    }

    fn identity(&self) -> String {
        // Resolves some paths unlike any other resolver: never mistaken for another stage's.
        format!("curvenet-pending:{:?}", self.inner.cache_id())
    }

    fn cache_id(&self) -> Option<u64> {
        // The wrapped resolver is this one's alone, so its unique id is unique for this one too.
        self.inner.cache_id()
    }
}
