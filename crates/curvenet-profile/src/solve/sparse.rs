//! Assembling K and B.

use super::SolveError;
use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};

/// A column-major sparse matrix from triplets, duplicates summed. Written here rather than with
/// faer's `try_new_from_triplets` because that sorts all triplets at once, which was the largest
/// part of assembling K on big meshes; bucketing by column first leaves only short per-column
/// sorts (a column holds one vertex's one-ring).
pub(super) fn sparse(
    nrows: usize,
    ncols: usize,
    triplets: &[Triplet<usize, usize, f64>],
) -> Result<SparseColMat<usize, f64>, SolveError> {
    let bad = |t: &Triplet<usize, usize, f64>| t.row >= nrows || t.col >= ncols;
    if triplets.iter().any(bad) {
        return Err(SolveError::Faer("a matrix entry is out of range".into()));
    }
    let mut start = vec![0usize; ncols + 1];
    for t in triplets {
        start[t.col + 1] += 1;
    }
    for c in 0..ncols {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut bucket = vec![(0usize, 0.0f64); triplets.len()];
    for t in triplets {
        bucket[fill[t.col]] = (t.row, t.val);
        fill[t.col] += 1;
    }
    let mut col_ptr = Vec::with_capacity(ncols + 1);
    let mut row_idx = Vec::with_capacity(triplets.len());
    let mut values = Vec::with_capacity(triplets.len());
    col_ptr.push(0);
    for c in 0..ncols {
        let column = &mut bucket[start[c]..start[c + 1]];
        column.sort_unstable_by_key(|e| e.0);
        for &(r, v) in column.iter() {
            if row_idx.len() > col_ptr[c] && row_idx.last() == Some(&r) {
                if let Some(last) = values.last_mut() {
                    *last += v;
                }
            } else {
                row_idx.push(r);
                values.push(v);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let symbolic = SymbolicSparseColMat::new_checked(nrows, ncols, col_ptr, None, row_idx);
    Ok(SparseColMat::new(symbolic, values))
}
