//! A uniform refinement that can carry more than positions: any per-vertex data (USD's
//! `vertex` and `varying` primvars), per-face data (`uniform`), and skinning influences, over the
//! same refined topology.

use crate::{SubdivError, SubdivMesh, MAX_LEVEL};
use curvenet_model::Influences;

/// `m` refined uniformly to one level, with the OpenSubdiv refiner kept so that more data can
/// follow the points.
pub struct Refinement {
    /// The refined mesh: points, polygons and the refined creases and corners.
    pub mesh: SubdivMesh,
    /// The cage face each refined face lies in.
    pub cage_faces: Vec<u32>,
    level: u32,
    cage_points: usize,
    #[cfg(feature = "opensubdiv")]
    refiner: opensubdiv_petite::far::TopologyRefiner,
}

impl std::fmt::Debug for Refinement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Refinement")
            .field("level", &self.level)
            .field("points", &self.mesh.mesh.points.len())
            .field("faces", &self.mesh.mesh.face_counts.len())
            .finish()
    }
}

/// One point's skinning influences after refinement, as USD lays them out: `per_point` joint
/// indices and weights per point.
#[derive(Clone, Debug, PartialEq)]
pub struct RefinedInfluences {
    /// `per_point` influences per refined point, in the cage's layout and joint order.
    pub influences: Influences,
    /// The largest fraction of a refined point's weight that the `per_point` cut dropped
    /// (before renormalising): 0 when no refined point touches more joints than a cage point.
    pub max_dropped_weight: f32,
}

/// Joints refined together: each batch is a dense `points × BATCH` array through every level, so
/// memory stays bounded whatever the skeleton's size.
const BATCH: usize = 16;

impl Refinement {
    /// Refines `m` to `level` (see [`crate::refine_uniform`]).
    pub fn new(m: &SubdivMesh, level: u32) -> Result<Refinement, SubdivError> {
        if level > MAX_LEVEL {
            return Err(SubdivError::LevelTooDeep(level));
        }
        #[cfg(feature = "opensubdiv")]
        {
            let (refiner, mesh, cage_faces) = crate::osd::refine(m, level)?;
            Ok(Refinement {
                mesh,
                cage_faces,
                level,
                cage_points: m.mesh.points.len(),
                refiner,
            })
        }
        #[cfg(not(feature = "opensubdiv"))]
        {
            let _ = (m, level);
            Err(SubdivError::NotBuilt)
        }
    }

    pub fn level(&self) -> u32 {
        self.level
    }

    /// Per-vertex data, `width` floats for each cage point, refined with the scheme's own
    /// weights (USD's `vertex` interpolation) or, with `varying`, linearly (`varying`).
    pub fn vertex_data(
        &self,
        width: usize,
        data: Vec<f32>,
        varying: bool,
    ) -> Result<Vec<f32>, SubdivError> {
        // Checked: a width that wraps the product round to `data.len()` would otherwise pass, and
        // the shim would read `width` floats per point from a buffer that has none.
        if width.checked_mul(self.cage_points) != Some(data.len()) {
            return Err(SubdivError::DataLength {
                expected: width.saturating_mul(self.cage_points),
                actual: data.len(),
            });
        }
        #[cfg(feature = "opensubdiv")]
        {
            crate::osd::interpolate(&self.refiner, self.level, width, data, varying)
        }
        #[cfg(not(feature = "opensubdiv"))]
        {
            let _ = varying;
            Err(SubdivError::NotBuilt)
        }
    }

    /// Per-face data (`width` values per cage face): each refined face takes its cage face's.
    pub fn face_data<T: Clone>(&self, width: usize, data: &[T]) -> Result<Vec<T>, SubdivError> {
        let faces = data.len() / width.max(1);
        if width == 0
            || !data.len().is_multiple_of(width)
            || self.cage_faces.iter().any(|&f| f as usize >= faces)
        {
            return Err(SubdivError::DataLength {
                expected: width * (self.cage_faces.iter().max().map_or(0, |&f| f as usize + 1)),
                actual: data.len(),
            });
        }
        Ok(self
            .cage_faces
            .iter()
            .flat_map(|&f| {
                data[f as usize * width..(f as usize + 1) * width]
                    .iter()
                    .cloned()
            })
            .collect())
    }

    /// Skinning influences (`per_point` joint indices and weights per cage point) refined like
    /// positions: each joint's weight is a vertex primvar, so a refined point gets the weights
    /// the surface's own stencils blend. A refined point can then touch more joints than
    /// `per_point`; it keeps its `per_point` largest, renormalised to the sum it had, so the
    /// layout (`elementSize`) stays the input's.
    /// Rigid influences (one set for every point) follow no point and come back as they are.
    pub fn influences(&self, cage: &Influences) -> Result<RefinedInfluences, SubdivError> {
        if cage.is_rigid() {
            return Ok(RefinedInfluences {
                influences: cage.clone(),
                max_dropped_weight: 0.0,
            });
        }
        let per_point = cage.per_point();
        let (indices, weights) = cage.arrays();
        let expected = per_point * self.cage_points;
        if per_point == 0 || indices.len() != expected {
            return Err(SubdivError::DataLength {
                expected,
                actual: indices.len(),
            });
        }
        let mut joints: Vec<u32> = indices
            .iter()
            .zip(weights)
            .filter(|(_, &w)| w != 0.0)
            .map(|(&j, _)| j)
            .collect();
        joints.sort_unstable();
        joints.dedup();
        let n = self.mesh.mesh.points.len();
        // Per refined point: its best `per_point` (weight, joint), largest first, and the sum
        // of every weight it received.
        let mut best: Vec<(f32, u32)> = vec![(0.0, 0); n * per_point];
        let mut total = vec![0.0f32; n];
        let mut dropped_max = 0.0f32;
        let mut dropped = vec![0.0f32; n];
        for batch in joints.chunks(BATCH) {
            let width = batch.len();
            let mut dense = vec![0.0f32; self.cage_points * width];
            for (p, (js, ws)) in indices
                .chunks_exact(per_point)
                .zip(weights.chunks_exact(per_point))
                .enumerate()
            {
                for (&j, &w) in js.iter().zip(ws) {
                    if let Ok(k) = batch.binary_search(&j) {
                        dense[p * width + k] += w;
                    }
                }
            }
            let refined = self.vertex_data(width, dense, false)?;
            for (p, row) in refined.chunks_exact(width).enumerate() {
                let slots = &mut best[p * per_point..(p + 1) * per_point];
                for (k, &w) in row.iter().enumerate() {
                    // Stencil weights are non-negative; anything at or below zero is rounding.
                    if w <= 0.0 {
                        continue;
                    }
                    total[p] += w;
                    let last = per_point - 1;
                    if w <= slots[last].0 {
                        dropped[p] += w;
                        continue;
                    }
                    dropped[p] += slots[last].0;
                    slots[last] = (w, batch[k]);
                    // Keep the slots sorted, largest first: one insertion step.
                    let mut i = last;
                    while i > 0 && slots[i].0 > slots[i - 1].0 {
                        slots.swap(i, i - 1);
                        i -= 1;
                    }
                }
            }
        }
        let mut out_i = Vec::with_capacity(n * per_point);
        let mut out_w = Vec::with_capacity(n * per_point);
        for p in 0..n {
            let slots = &best[p * per_point..(p + 1) * per_point];
            let kept: f32 = slots.iter().map(|s| s.0).sum();
            let scale = if kept > 0.0 { total[p] / kept } else { 0.0 };
            if total[p] > 0.0 {
                dropped_max = dropped_max.max(dropped[p] / total[p]);
            }
            for &(w, j) in slots {
                out_i.push(j);
                out_w.push(w * scale);
            }
        }
        Ok(RefinedInfluences {
            influences: Influences::from_packed(out_i, out_w, per_point),
            max_dropped_weight: dropped_max,
        })
    }
}
