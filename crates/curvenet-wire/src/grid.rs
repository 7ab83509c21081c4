//! A uniform grid over the wires' inflated piece boxes, rebuilt every frame.
//!
//! Written by hand: the workspace's dependencies here are glam, rayon and thiserror, none of which
//! has a spatial index, and what is needed is small — a few hundred boxes rasterised into cells in
//! compressed-row form, rebuilt each frame in well under a millisecond. (parry3d's BVH indexes
//! shapes for ray and closest-point queries on a different glam, and would not be cheaper to
//! rebuild per frame than this.)
//!
//! Exactness: a wire is listed in every cell that any of its piece boxes overlaps, and a point is
//! looked up in the cell that contains it, with the same floor arithmetic on both sides, which is
//! monotonic — so a point inside a box always finds that box's wire in its cell. The wire
//! evaluation rejects points outside all its piece boxes before any other work, so the grid never
//! drops a wire that could have contributed: culled and unculled evaluation agree bit for bit.

// `!(a < b)` is meant where it appears: a NaN must fail the test, not pass it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::batch::V3;
use super::eval::FrameWire;
use glam::{Vec3A, Vec4};

/// The grid never has more cells than this (the cell size grows instead); below 2²³, so cell
/// indices are exact in f32 and `candidates4` may convert them through the mantissa.
const MAX_CELLS: f32 = 4.0e6;
/// Cells per piece box the grid may have.
const MAX_CELLS_PER_BOX: f32 = 256.0;
/// Nor more (cell, wire) entries than this.
const MAX_ENTRIES: f64 = 1.6e7;

#[derive(Debug)]
pub(super) enum Grid {
    /// No wires: nothing is in reach.
    Empty,
    /// The boxes are too large for a grid (non-finite extent), or the unculled reference: every
    /// wire is a candidate.
    All(Vec<u32>),
    Cells {
        origin: Vec3A,
        inv_h: f32,
        dims: [usize; 3],
        dims_f: Vec3A,
        /// `(1, nx, nx·ny)`: the cell index is `trunc(c) · strides`.
        strides: Vec3A,
        start: Vec<u32>,
        items: Vec<u32>,
    },
}

/// Cell range covered by `[lo, hi]` along each axis (inclusive), computed as points are.
/// Coordinates are non-negative here, so truncation is the floor (and cheaper than `floor` on
/// baseline x86-64, which lacks `roundps`).
fn cell_range(lo: Vec3A, hi: Vec3A, origin: Vec3A, inv_h: f32) -> ([usize; 3], [usize; 3]) {
    let a = ((lo - origin) * inv_h).max(Vec3A::ZERO);
    let b = ((hi - origin) * inv_h).max(Vec3A::ZERO);
    (
        [a.x as usize, a.y as usize, a.z as usize],
        [b.x as usize, b.y as usize, b.z as usize],
    )
}

impl Grid {
    /// Every wire a candidate for every point: the unculled reference.
    pub(super) fn all(wires: usize) -> Grid {
        Grid::All((0..wires as u32).collect())
    }

    /// Indexes `wires`. Cells are about as wide as the mean piece box (so a box covers a few
    /// cells and a cell meets few boxes), enlarged until the grid has at most
    /// `MAX_CELLS_PER_BOX` cells per box (a dense grid over sparse wires would mostly be empty,
    /// and it is cleared every frame) and the caps hold.
    pub(super) fn build(wires: &[FrameWire]) -> Grid {
        if wires.is_empty() {
            return Grid::Empty;
        }
        let all = || Grid::all(wires.len());
        let lo = wires
            .iter()
            .fold(Vec3A::splat(f32::INFINITY), |m, w| m.min(w.lo));
        let hi = wires
            .iter()
            .fold(Vec3A::splat(f32::NEG_INFINITY), |m, w| m.max(w.hi));
        let extent = hi - lo;
        let boxes = (wires.len() * super::eval::PIECES) as f32;
        let mean = wires
            .iter()
            .flat_map(|w| w.piece_boxes())
            .fold(0.0f32, |m, (a, b)| m + (b - a).max_element())
            / boxes;
        if !extent.is_finite() || !(mean > 0.0) || !mean.is_finite() {
            return all();
        }
        let max_cells = (boxes * MAX_CELLS_PER_BOX).clamp(4096.0, MAX_CELLS);
        let mut h = mean;
        let (inv_h, dims) = loop {
            let inv_h = 1.0 / h;
            let d = (extent * inv_h).floor() + Vec3A::ONE; // (once per frame: `floor` is fine)
            let cells = d.x * d.y * d.z;
            if d.is_finite() && cells <= max_cells {
                let dims = [d.x as usize, d.y as usize, d.z as usize];
                let entries: f64 = wires
                    .iter()
                    .flat_map(|w| w.piece_boxes())
                    .map(|(a, b)| {
                        let (a, b) = cell_range(a, b, lo, inv_h);
                        (0..3)
                            .map(|i| (b[i].min(dims[i] - 1) + 1 - a[i].min(dims[i] - 1)) as f64)
                            .product::<f64>()
                    })
                    .sum();
                if entries <= MAX_ENTRIES {
                    break (inv_h, dims);
                }
            }
            h *= 1.5;
            if !h.is_finite() {
                return all();
            }
        };
        let n = dims[0] * dims[1] * dims[2];
        // (cell, wire) pairs, each once, in increasing wire order; then a counting sort by cell,
        // stable, so each cell lists its wires in increasing order — the order of the unculled
        // loop, which keeps the sums identical.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut cells: Vec<u32> = Vec::new();
        for (wi, w) in wires.iter().enumerate() {
            cells.clear();
            for (a, b) in w.piece_boxes() {
                let (a, b) = cell_range(a, b, lo, inv_h);
                for z in a[2].min(dims[2] - 1)..=b[2].min(dims[2] - 1) {
                    for y in a[1].min(dims[1] - 1)..=b[1].min(dims[1] - 1) {
                        for x in a[0].min(dims[0] - 1)..=b[0].min(dims[0] - 1) {
                            cells.push(((z * dims[1] + y) * dims[0] + x) as u32);
                        }
                    }
                }
            }
            cells.sort_unstable();
            cells.dedup();
            pairs.extend(cells.iter().map(|&c| (c, wi as u32)));
        }
        let mut start = vec![0u32; n + 1];
        for &(c, _) in &pairs {
            start[c as usize + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        // Fill, using `start[c]` as the cursor of cell c; afterwards it holds the end of c, so
        // shifting by one restores the starts.
        let mut items = vec![0u32; pairs.len()];
        for &(c, wi) in &pairs {
            let slot = &mut start[c as usize];
            items[*slot as usize] = wi;
            *slot += 1;
        }
        start.copy_within(0..n, 1);
        start[0] = 0;
        Grid::Cells {
            origin: lo,
            inv_h,
            dims,
            dims_f: Vec3A::new(dims[0] as f32, dims[1] as f32, dims[2] as f32),
            strides: Vec3A::new(1.0, dims[0] as f32, (dims[0] * dims[1]) as f32),
            start,
            items,
        }
    }

    /// [`candidates`](Self::candidates) for four points, computing their cells in the lanes of
    /// `Vec4`s — the same arithmetic lane by lane.
    #[inline]
    pub(super) fn candidates4(&self, pts: &[Vec3A; 4]) -> [&[u32]; 4] {
        match self {
            Grid::Empty => [&[]; 4],
            Grid::All(all) => [all; 4],
            Grid::Cells {
                origin,
                inv_h,
                dims_f,
                strides,
                start,
                items,
                ..
            } => {
                let p = V3::from_points(pts);
                let inv = Vec4::splat(*inv_h);
                let cx = (p.x - Vec4::splat(origin.x)) * inv;
                let cy = (p.y - Vec4::splat(origin.y)) * inv;
                let cz = (p.z - Vec4::splat(origin.z)) * inv;
                let inside = cx.cmpge(Vec4::ZERO)
                    & cy.cmpge(Vec4::ZERO)
                    & cz.cmpge(Vec4::ZERO)
                    & cx.cmplt(Vec4::splat(dims_f.x))
                    & cy.cmplt(Vec4::splat(dims_f.y))
                    & cz.cmplt(Vec4::splat(dims_f.z));
                let index = cx.trunc() * Vec4::splat(strides.x)
                    + cy.trunc() * Vec4::splat(strides.y)
                    + cz.trunc() * Vec4::splat(strides.z);
                // An integer-valued float below 2²³ plus 2²³ has the integer in its low mantissa
                // bits: the conversion without the saturating checks of `as`.
                let index = (index + Vec4::splat(8_388_608.0))
                    .to_array()
                    .map(|f| (f.to_bits() & 0x7F_FFFF) as usize);
                let bits = inside.bitmask();
                std::array::from_fn(|l| {
                    if bits >> l & 1 == 0 {
                        return &[][..];
                    }
                    let i = index[l];
                    let (a, b) = (start[i] as usize, start[i + 1] as usize);
                    items.get(a..b).unwrap_or(&[])
                })
            }
        }
    }

    /// The wires whose piece boxes may hold `p`, in increasing order.
    #[cfg(test)]
    pub(super) fn candidates(&self, p: Vec3A) -> &[u32] {
        match self {
            Grid::Empty => &[],
            Grid::All(all) => all,
            Grid::Cells {
                origin,
                inv_h,
                dims_f,
                strides,
                start,
                items,
                ..
            } => {
                // The same arithmetic as `cell_range`: truncation of a non-negative coordinate.
                let c = (p - *origin) * *inv_h;
                if !(c.cmpge(Vec3A::ZERO).all() && c.cmplt(*dims_f).all()) {
                    return &[];
                }
                // In range and non-negative, so truncation is the floor; the index is computed in
                // f32, exactly (integers below 2²⁴: the grid has at most 4M cells), with one
                // conversion instead of three.
                let i = c.trunc().dot(*strides) as i32 as usize;
                let (a, b) = (start[i] as usize, start[i + 1] as usize);
                items.get(a..b).unwrap_or(&[])
            }
        }
    }

    /// Cells in the grid (0 when there is none), for reports.
    pub(super) fn cells(&self) -> usize {
        match self {
            Grid::Cells { dims, .. } => dims[0] * dims[1] * dims[2],
            _ => 0,
        }
    }
}
