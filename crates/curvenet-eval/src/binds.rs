//! Bound deformers kept across evaluators of one editing session, keyed by what their bind
//! reads: an edit re-binds only the curvenets whose bind inputs it changed, and undo finds the
//! binds of the state it returns to.
//!
//! A key holds the bind's inputs themselves, compared bit for bit (never a hash that could
//! collide): a reused bind is the bind a fresh open would make, so frames stay equal to a bake's.

use crate::deformers::Bound;
use curvenet_geom::PolyMesh;
use curvenet_model::{Curvenet, MeshPrim};
use curvenet_profile::deformer::DeformerOptions;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

/// How many binds the cache keeps per curvenet (the latest first). A 50k-point profile bind
/// holds tens of megabytes (cut mesh, factorisation), so the history it covers is short: undo
/// of the last few edits of a curvenet re-binds nothing, an older state binds again.
pub const BINDS_PER_CURVENET: usize = 4;

/// What one curvenet's binds cost this session.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct BindStats {
    /// Binds made (a bind found in the cache is not one).
    pub binds: u32,
    /// How long the last bind took, in milliseconds.
    pub last_bind_ms: Option<f64>,
}

/// What a curvenet's bind reads.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BindKey {
    prim: String,
    /// The settings and curves the bind reads, spelled out (Rust's `Debug` of a float is the
    /// shortest text that reads back to the same bits, so equal text is equal input).
    inputs: String,
    /// The mesh's rest geometry, for a profile bind; shared by the keys of its curvenets.
    mesh: Option<Arc<MeshBits>>,
}

/// A mesh's rest points (as bits) and topology.
#[derive(Debug, PartialEq, Eq)]
pub(crate) struct MeshBits {
    points: Vec<u32>,
    face_counts: Vec<u32>,
    face_indices: Vec<u32>,
}

impl MeshBits {
    pub(crate) fn of(mesh: &PolyMesh) -> MeshBits {
        MeshBits {
            points: mesh
                .points
                .iter()
                .flat_map(|p| p.to_array().map(f32::to_bits))
                .collect(),
            face_counts: mesh.face_counts.clone(),
            face_indices: mesh.face_indices.clone(),
        }
    }
}

impl BindKey {
    /// A wire bind copies every wire setting and the envelope, so all of the curvenet is input.
    pub(crate) fn wire(prim: &str, net: &Curvenet) -> BindKey {
        BindKey {
            prim: prim.to_string(),
            inputs: format!("wire {net:?}"),
            mesh: None,
        }
    }

    /// A profile bind reads the curves in the mesh's space (`in_mesh`), the basis and samples
    /// per spline, the options the rig implies (reach, tolerances), and the mesh at rest — not
    /// the envelope, rest pose or order, which act per frame.
    pub(crate) fn profile(
        prim: &str,
        mesh: &MeshPrim,
        mesh_bits: Arc<MeshBits>,
        in_mesh: &Curvenet,
        options: &DeformerOptions,
    ) -> BindKey {
        BindKey {
            prim: prim.to_string(),
            inputs: format!(
                "profile {} {:?} {:?} {:?} {} {:?} {:?}",
                mesh.path,
                mesh.subdivision,
                in_mesh.points,
                in_mesh.splines,
                in_mesh.samples_per_spline,
                in_mesh.basis,
                options
            ),
            mesh: Some(mesh_bits),
        }
    }
}

struct Entry {
    key: BindKey,
    bound: Arc<Bound>,
}

/// The binds one session has made, for evaluators to reuse ([`crate::Evaluator::open_cached`]).
#[derive(Default)]
pub struct BindCache {
    /// Latest first.
    entries: Vec<Entry>,
    stats: BTreeMap<String, BindStats>,
}

impl BindCache {
    pub fn new() -> BindCache {
        BindCache::default()
    }

    /// Per curvenet path, what its binds cost so far.
    pub fn stats(&self) -> &BTreeMap<String, BindStats> {
        &self.stats
    }

    /// The mesh bits already held for a mesh equal to `mesh`, so keys share one copy.
    pub(crate) fn mesh_bits(&self, mesh: &PolyMesh) -> Arc<MeshBits> {
        let bits = MeshBits::of(mesh);
        self.entries
            .iter()
            .filter_map(|e| e.key.mesh.as_ref())
            .find(|m| ***m == bits)
            .cloned()
            .unwrap_or_else(|| Arc::new(bits))
    }

    /// The bound deformer for `key`: the cached one, else `bind()`'s, timed and kept.
    pub(crate) fn get_or_bind<E>(
        &mut self,
        key: BindKey,
        bind: impl FnOnce() -> Result<Bound, E>,
    ) -> Result<Arc<Bound>, E> {
        if let Some(i) = self.entries.iter().position(|e| e.key == key) {
            let entry = self.entries.remove(i);
            let bound = entry.bound.clone();
            self.entries.insert(0, entry);
            return Ok(bound);
        }
        let t0 = Instant::now();
        let bound = Arc::new(bind()?);
        let stats = self.stats.entry(key.prim.clone()).or_default();
        stats.binds += 1;
        stats.last_bind_ms = Some(t0.elapsed().as_secs_f64() * 1e3);
        self.keep(key, bound.clone());
        Ok(bound)
    }

    fn keep(&mut self, key: BindKey, bound: Arc<Bound>) {
        let prim = key.prim.clone();
        self.entries.insert(0, Entry { key, bound });
        let mut same = 0;
        self.entries.retain(|e| {
            same += usize::from(e.key.prim == prim);
            e.key.prim != prim || same <= BINDS_PER_CURVENET
        });
    }
}
