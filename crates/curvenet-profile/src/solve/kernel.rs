//! Triangular solves with a faer supernodal Cholesky factor for a handful of right-hand sides.
//!
//! faer's own solve hands every supernode to its dense triangular-solve and matrix-product
//! kernels; with 3 or 9 columns and the many small supernodes of a surface mesh, that dispatch
//! costs more than the arithmetic. Here each right-hand side row is a `[f64; K]` and each factor
//! entry becomes one K-wide fused multiply-add, so a solve streams the factor once forward and
//! once backward. (Blocking a supernode's columns two or four at a time, so that each row below
//! is loaded once per block, was measured slower at 94k: the solve waits on memory, not on
//! arithmetic.)
//!
//! The elimination tree is split once into two groups of subtrees and a top
//! (`partition.rs`); the groups can run on two threads, and they run the same arithmetic in the
//! same order on one, so the thread count never changes a bit. The caller keeps its rows in its
//! own (mesh) order, where its face loops touch them with good locality, and the solve permutes
//! them in and out once.

mod dense;
mod partition;

use dense::{backward_dense, forward_dense, scale, sub_mul};
use partition::{Partition, Plan, Subtree};
use std::ops::Range;

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::traits::pulp::{Arch, Simd, WithSimd};

/// A copy of the supernodal structure, checked once so that the solves cannot index out of
/// range.
#[derive(Debug)]
pub(crate) struct Layout {
    n: usize,
    /// Supernode s spans columns `starts[s]..starts[s + 1]`.
    starts: Vec<usize>,
    /// Rows below the diagonal block of supernode s: `pattern[pat_ptr[s]..pat_ptr[s + 1]]`, as
    /// `mapped` holds them.
    pat_ptr: Vec<usize>,
    /// Supernode s's values, column-major with (width + pattern) rows:
    /// `values[val_ptr[s]..val_ptr[s + 1]]`, in the values [`Layout::new`] returns.
    val_ptr: Vec<usize>,
    /// Row i of the permuted system is unknown `fwd[i]`.
    fwd: Vec<usize>,
    /// The widest instruction set this CPU offers (detected once), for [`Layout::solve`].
    arch: Arch,
    partition: Partition,
    /// Per pattern entry (indexed like `pattern`): for a supernode in a group's subtree, the row
    /// relative to the subtree's first column, or, for the rows in the top, the row's index in
    /// `partition.top_rows` (its offset from their start); for a top supernode, the row itself.
    mapped: Vec<usize>,
    /// Per supernode, how many of its pattern entries are rows of its own subtree (all of them
    /// for a top supernode); the rest, which come after them, are top rows.
    local: Vec<usize>,
}

impl Layout {
    /// Reads and checks the structure; `None` if the factor is not supernodal or anything in it
    /// is inconsistent with `values`. The values come back in the layout's own order.
    pub(crate) fn new(
        symbolic: &SymbolicCholesky<usize>,
        values: &[f64],
    ) -> Option<(Layout, Vec<f64>)> {
        let n = symbolic.nrows();
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            return None;
        };
        let ns = sn.n_supernodes();
        let begin = sn.supernode_begin();
        let end = sn.supernode_end();
        let row_ptr = sn.col_ptr_for_row_idx();
        let nnz = sn.nnz_per_super();
        let col_ptr_val = sn.col_ptr_for_val();
        let rows = sn.row_idx();
        if begin.len() != ns || end.len() != ns || nnz.len() < ns || row_ptr.len() < ns {
            return None;
        }
        if col_ptr_val.len() != ns + 1 {
            return None;
        }
        let mut starts = Vec::with_capacity(ns + 1);
        let mut pat_ptr = Vec::with_capacity(ns + 1);
        let mut pattern = Vec::new();
        let mut val_ptr = Vec::with_capacity(ns + 1);
        starts.push(0);
        pat_ptr.push(0);
        val_ptr.push(*col_ptr_val.first()?);
        for s in 0..ns {
            let (b, e) = (*begin.get(s)?, *end.get(s)?);
            if b != *starts.last()? || e <= b || e > n {
                return None;
            }
            let p0 = *row_ptr.get(s)?;
            let pat = rows.get(p0..p0.checked_add(*nnz.get(s)?)?)?;
            if pat.iter().any(|&r| r < e || r >= n) || pat.windows(2).any(|w| w[0] >= w[1]) {
                return None;
            }
            pattern.extend_from_slice(pat);
            let (v0, v1) = (*col_ptr_val.get(s)?, *col_ptr_val.get(s + 1)?);
            let width = e - b;
            if v1 < v0 || v1 - v0 != (width + pat.len()).checked_mul(width)? {
                return None;
            }
            starts.push(e);
            pat_ptr.push(pattern.len());
            val_ptr.push(v1);
        }
        if *starts.last()? != n || *val_ptr.last()? != values.len() || *val_ptr.first()? != 0 {
            return None;
        }
        let fwd = match symbolic.perm() {
            Some(perm) => {
                let (fwd, _) = perm.arrays();
                if fwd.len() != n || fwd.iter().any(|&i| i >= n) {
                    return None;
                }
                fwd.to_vec()
            }
            None => (0..n).collect(),
        };
        let parent = parents(&starts, &pat_ptr, &pattern, n);
        let lens: Vec<usize> = pat_ptr.windows(2).map(|w| w[1] - w[0]).collect();
        let arrangement = Plan::new(&parent, &starts, &lens)
            .arrange(&parent)
            .or_else(|| Plan::sequential(ns).arrange(&parent))?;
        let order = Relabel::new(
            &arrangement.order,
            &starts,
            &pat_ptr,
            &pattern,
            &val_ptr,
            &fwd,
        )?;
        let values = order.values(values);
        let val_ptr = order.val_starts();
        let partition = Partition::new(&arrangement, &order.starts);
        let (mapped, local) = map_patterns(&partition, &order.pat_ptr, &order.pattern)?;
        let layout = Layout {
            n,
            starts: order.starts,
            pat_ptr: order.pat_ptr,
            val_ptr,
            fwd: order.fwd,
            arch: Arch::new(),
            partition,
            mapped,
            local,
        };
        Some((layout, values))
    }

    /// Solves K x = b in place for rows in the caller's order, through the lane's rows in the
    /// factor's order; `threads` lets the two groups of the tree run side by side. Returns false
    /// (and does nothing) if a buffer does not fit.
    pub(crate) fn solve_unpermuted<const K: usize, const P: usize>(
        &self,
        values: &[f64],
        rhs: &mut [[f64; K]],
        lane: &mut Lane<P>,
        threads: bool,
    ) -> bool {
        if rhs.len() != self.n || !lane.fits(self) || K > P {
            return false;
        }
        for (w, &u) in lane.work.iter_mut().zip(&self.fwd) {
            w[..K].copy_from_slice(&rhs[u]);
        }
        let Lane { work, tmp, out } = lane;
        // A small factor solves faster on one thread than it takes to hand half to another.
        let threads = threads && values.len() >= MIN_SPLIT_VALUES;
        self.solve(values, work, tmp, out, threads);
        for (w, &u) in lane.work.iter().zip(&self.fwd) {
            rhs[u].copy_from_slice(&w[..K]);
        }
        true
    }

    /// How many rows the top of the tree has: the length of a lane's collected updates.
    #[cfg(test)]
    pub(crate) fn top_rows(&self) -> usize {
        self.partition.top_rows.len()
    }

    /// The rows in each group's subtrees, and in the top.
    #[cfg(test)]
    pub(crate) fn split_sizes(&self) -> ([usize; 2], usize) {
        let rows = |g: &[Subtree]| g.iter().map(|t| t.cols.len()).sum();
        let p = &self.partition;
        ([rows(&p.groups[0]), rows(&p.groups[1])], p.top_rows.len())
    }

    /// The longest below-diagonal pattern of a supernode: the scratch rows a solve needs.
    pub(crate) fn scratch_rows(&self) -> usize {
        self.pat_ptr
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// Solves L Lᵀ x = b in place, b given per permuted row: the groups forward, the top forward
    /// and backward, the groups backward. The checks in [`Layout::new`] keep every index in
    /// range as long as `values` are the ones the layout was checked against and the buffers
    /// come from [`Lane::new`]; otherwise nothing happens (the caller's workspace checks make
    /// that unreachable).
    pub(crate) fn solve<const K: usize>(
        &self,
        values: &[f64],
        x: &mut [[f64; K]],
        tmp: &mut [Vec<[f64; K]>; 2],
        out: &mut [Vec<[f64; K]>; 2],
        threads: bool,
    ) {
        self.solve_with(self.arch, values, x, tmp, out, threads);
    }

    /// [`Layout::solve`] without the SIMD dispatch: the plain build only.
    #[cfg(test)]
    pub(crate) fn solve_scalar<const K: usize>(
        &self,
        values: &[f64],
        x: &mut [[f64; K]],
        tmp: &mut [Vec<[f64; K]>; 2],
        out: &mut [Vec<[f64; K]>; 2],
    ) {
        self.solve_with(Arch::Scalar, values, x, tmp, out, false);
    }

    fn solve_with<const K: usize>(
        &self,
        arch: Arch,
        values: &[f64],
        x: &mut [[f64; K]],
        tmp: &mut [Vec<[f64; K]>; 2],
        out: &mut [Vec<[f64; K]>; 2],
        threads: bool,
    ) {
        let total = self.val_ptr.last().copied().unwrap_or(0);
        let top = self.partition.top_rows.len();
        let scratch = self.scratch_rows();
        let fits = x.len() == self.n
            && values.len() == total
            && tmp.iter().all(|t| t.len() >= scratch)
            && out.iter().all(|o| o.len() == top);
        if !fits {
            return;
        }
        // The loops below are plain scalar code over [f64; K] rows. Run through pulp's safe
        // dispatch (faer's own), they are also compiled with AVX2 and FMA enabled and that copy
        // is picked at run time where the CPU has it. Every multiply-add is fused (`mul_add`) in
        // both copies, so they give the same bits.
        let [tmp0, tmp1] = tmp;
        let [out0, out1] = out;
        {
            let [x0, x1] = self.group_rows(x);
            let pass = |g, xs, tmp, out| {
                arch.dispatch(GroupPass {
                    layout: self,
                    values,
                    group: g,
                    xs,
                    tmp,
                    dir: Direction::Forward(out),
                })
            };
            let (t0, t1) = (&mut tmp0[..], &mut tmp1[..]);
            let (o0, o1) = (&mut out0[..], &mut out1[..]);
            run_both(threads, || pass(0, x0, t0, o0), || pass(1, x1, t1, o1));
        }
        arch.dispatch(TopPass {
            layout: self,
            values,
            x: &mut *x,
            tmp: &mut tmp0[..],
            out0: &mut out0[..],
            out1: &out1[..],
        });
        let [x0, x1] = self.group_rows(x);
        let top_values = &out0[..];
        let pass = |g, xs, tmp: &mut [[f64; K]]| {
            arch.dispatch(GroupPass {
                layout: self,
                values,
                group: g,
                xs,
                tmp,
                dir: Direction::Backward(top_values),
            });
        };
        // The backward groups read the top's rows from `top_values`, which TopPass filled.
        let (t0, t1) = (&mut tmp0[..], &mut tmp1[..]);
        run_both(threads, || pass(0, x0, t0), || pass(1, x1, t1));
    }

    /// x split into each group's subtrees' rows, in the groups' order.
    fn group_rows<'a, const K: usize>(
        &self,
        x: &'a mut [[f64; K]],
    ) -> [Vec<&'a mut [[f64; K]]>; 2] {
        let mut spans: Vec<(usize, &Subtree)> = self
            .partition
            .groups
            .iter()
            .enumerate()
            .flat_map(|(g, ts)| ts.iter().map(move |t| (g, t)))
            .collect();
        spans.sort_by_key(|(_, t)| t.cols.start);
        let mut rows = [Vec::new(), Vec::new()];
        let mut rest = x;
        let mut at = 0;
        for (g, t) in spans {
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(t.cols.start - at);
            let (mine, tail) = tail.split_at_mut(t.cols.len());
            rows[g].push(mine);
            rest = tail;
            at = t.cols.end;
        }
        rows
    }

    /// What supernode s's forward and backward steps read: its end column counted from `base`,
    /// its pattern's own-subtree rows (counted likewise) and top rows, and its values.
    #[inline(always)]
    fn node<'a>(&'a self, values: &'a [f64], s: usize, base: usize) -> Node<'a> {
        let idx = &self.mapped[self.pat_ptr[s]..self.pat_ptr[s + 1]];
        let (own, top) = idx.split_at(self.local[s]);
        Node {
            end: self.starts[s + 1] - base,
            own,
            top,
            vals: &values[self.val_ptr[s]..self.val_ptr[s + 1]],
        }
    }

    /// Supernode s forward, its rows in `xs` counted from column `base`: the diagonal block,
    /// then its updates to the rows below, in `xs` or (top rows) added to `out`.
    #[inline(always)]
    fn forward_node<const K: usize>(
        &self,
        values: &[f64],
        s: usize,
        xs: &mut [[f64; K]],
        base: usize,
        tmp: &mut [[f64; K]],
        out: &mut [[f64; K]],
    ) {
        let Node {
            end,
            own,
            top,
            vals,
        } = self.node(values, s, base);
        let (head, below) = xs.split_at_mut(end);
        let node = &mut head[self.starts[s] - base..];
        let width = node.len();
        if width == 1 {
            // A lone column (most supernodes of a surface mesh): straight to its rows.
            scale(&mut node[0], 1.0 / vals[0]);
            let y = node[0];
            let (l_own, l_top) = vals[1..].split_at(own.len());
            for (&r, &l) in own.iter().zip(l_own) {
                sub_mul(&mut below[r - end], l, &y);
            }
            for (&r, &l) in top.iter().zip(l_top) {
                sub_mul(&mut out[r], l, &y);
            }
            return;
        }
        let tmp = &mut tmp[..own.len() + top.len()];
        forward_dense(vals, width, node, tmp);
        let (t_own, t_top) = tmp.split_at(own.len());
        for (&r, t) in own.iter().zip(t_own) {
            add(&mut below[r - end], t);
        }
        for (&r, t) in top.iter().zip(t_top) {
            add(&mut out[r], t);
        }
    }

    /// Supernode s backward: the rows below (in `xs`, or top rows in `top_values`) gathered,
    /// their contribution taken off, then the diagonal block in reverse.
    #[inline(always)]
    fn backward_node<const K: usize>(
        &self,
        values: &[f64],
        s: usize,
        xs: &mut [[f64; K]],
        base: usize,
        tmp: &mut [[f64; K]],
        top_values: &[[f64; K]],
    ) {
        let Node {
            end,
            own,
            top,
            vals,
        } = self.node(values, s, base);
        let (head, below) = xs.split_at_mut(end);
        let node = &mut head[self.starts[s] - base..];
        let width = node.len();
        if width == 1 {
            let (l_own, l_top) = vals[1..].split_at(own.len());
            let mut acc = node[0];
            for (&r, &l) in own.iter().zip(l_own) {
                sub_mul(&mut acc, l, &below[r - end]);
            }
            for (&r, &l) in top.iter().zip(l_top) {
                sub_mul(&mut acc, l, &top_values[r]);
            }
            scale(&mut acc, 1.0 / vals[0]);
            node[0] = acc;
            return;
        }
        let tmp = &mut tmp[..own.len() + top.len()];
        let (t_own, t_top) = tmp.split_at_mut(own.len());
        for (t, &r) in t_own.iter_mut().zip(own) {
            *t = below[r - end];
        }
        for (t, &r) in t_top.iter_mut().zip(top) {
            *t = top_values[r];
        }
        backward_dense(vals, width, node, tmp);
    }
}

/// A supernode as [`Layout::node`] reads it.
struct Node<'a> {
    end: usize,
    own: &'a [usize],
    top: &'a [usize],
    vals: &'a [f64],
}

/// The factor size (stored values) from which two threads share a solve: bench_profile's 1k
/// cylinder (12 k values) took twice as long on two as on one; bench_solve's 22k (0.76 M) went
/// from 4.7 + 3.5 ms to 2.9 + 2.1.
const MIN_SPLIT_VALUES: usize = 100_000;

/// Runs `a` and `b`, side by side on two threads when `threads` (rayon's pool), else one after
/// the other; either way each does the same arithmetic.
fn run_both(threads: bool, a: impl FnOnce() + Send, b: impl FnOnce() + Send) {
    if threads {
        rayon::join(a, b);
    } else {
        a();
        b();
    }
}

/// One group's subtrees, forward or backward, packaged for [`Arch::dispatch`].
struct GroupPass<'a, 'x, const K: usize> {
    layout: &'a Layout,
    values: &'a [f64],
    group: usize,
    xs: Vec<&'x mut [[f64; K]]>,
    tmp: &'a mut [[f64; K]],
    dir: Direction<'a, K>,
}

enum Direction<'a, const K: usize> {
    /// Where the updates to the top rows are collected (zeroed first).
    Forward(&'a mut [[f64; K]]),
    /// The top rows' solved values.
    Backward(&'a [[f64; K]]),
}

impl<const K: usize> WithSimd for GroupPass<'_, '_, K> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let GroupPass {
            layout,
            values,
            group,
            xs,
            tmp,
            dir,
        } = self;
        let subtrees = &layout.partition.groups[group];
        match dir {
            Direction::Forward(out) => {
                out.fill([0.0; K]);
                for (t, x) in subtrees.iter().zip(xs) {
                    for s in t.nodes.clone() {
                        layout.forward_node(values, s, x, t.cols.start, tmp, out);
                    }
                }
            }
            Direction::Backward(top_values) => {
                for (t, x) in subtrees.iter().zip(xs) {
                    for s in t.nodes.clone().rev() {
                        layout.backward_node(values, s, x, t.cols.start, tmp, top_values);
                    }
                }
            }
        }
    }
}

/// The top of the tree, packaged for [`Arch::dispatch`]: the groups' updates added in a fixed
/// order, the top forward and backward, and its rows copied out for the groups' backward pass.
struct TopPass<'a, const K: usize> {
    layout: &'a Layout,
    values: &'a [f64],
    x: &'a mut [[f64; K]],
    tmp: &'a mut [[f64; K]],
    /// The groups' updates to the top rows; `out0` is then overwritten with the top rows'
    /// solved values.
    out0: &'a mut [[f64; K]],
    out1: &'a [[f64; K]],
}

impl<const K: usize> WithSimd for TopPass<'_, K> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let TopPass {
            layout,
            values,
            x,
            tmp,
            out0,
            out1,
        } = self;
        let rows = layout.partition.top_rows.clone();
        for ((r, a), b) in rows.clone().zip(out0.iter()).zip(out1.iter()) {
            add(&mut x[r], a);
            add(&mut x[r], b);
        }
        for s in layout.partition.top.clone() {
            layout.forward_node(values, s, x, 0, tmp, &mut []);
        }
        for s in layout.partition.top.clone().rev() {
            layout.backward_node(values, s, x, 0, tmp, &[]);
        }
        out0.copy_from_slice(&x[rows]);
    }
}

/// Buffers for solving K columns: the rows in the factor's order, and per group the gathered
/// rows and the updates to the top. K may exceed the caller's columns: rows of a multiple of
/// four vectorise whole (AVX2 holds four), and the padding stays zero.
#[derive(Debug)]
pub(crate) struct Lane<const K: usize> {
    work: Vec<[f64; K]>,
    tmp: [Vec<[f64; K]>; 2],
    out: [Vec<[f64; K]>; 2],
}

impl<const K: usize> Lane<K> {
    pub(crate) fn new(layout: &Layout) -> Lane<K> {
        let scratch = || vec![[0.0; K]; layout.scratch_rows()];
        let top = || vec![[0.0; K]; layout.partition.top_rows.len()];
        Lane {
            work: vec![[0.0; K]; layout.n],
            tmp: [scratch(), scratch()],
            out: [top(), top()],
        }
    }

    fn fits(&self, layout: &Layout) -> bool {
        let scratch = layout.scratch_rows();
        self.work.len() == layout.n
            && self.tmp.iter().all(|t| t.len() >= scratch)
            && self
                .out
                .iter()
                .all(|o| o.len() == layout.partition.top_rows.len())
    }
}

#[inline(always)]
fn add<const K: usize>(y: &mut [f64; K], x: &[f64; K]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += x;
    }
}

/// Each supernode's parent in the elimination tree: the supernode of its pattern's first row.
fn parents(starts: &[usize], pat_ptr: &[usize], pattern: &[usize], n: usize) -> Vec<Option<usize>> {
    let ns = starts.len() - 1;
    let mut node_of_col = vec![0usize; n];
    for s in 0..ns {
        node_of_col[starts[s]..starts[s + 1]].fill(s);
    }
    (0..ns)
        .map(|s| {
            pattern[pat_ptr[s]..pat_ptr[s + 1]]
                .first()
                .map(|&r| node_of_col[r])
        })
        .collect()
}

/// Each pattern entry mapped as [`Layout::mapped`] says, and each supernode's count of rows in
/// its own subtree; `None` if a grouped supernode had a row outside its subtree and the top.
fn map_patterns(
    partition: &Partition,
    pat_ptr: &[usize],
    pattern: &[usize],
) -> Option<(Vec<usize>, Vec<usize>)> {
    let top = &partition.top_rows;
    let mut mapped = pattern.to_vec();
    let mut local: Vec<usize> = pat_ptr.windows(2).map(|w| w[1] - w[0]).collect();
    for t in partition.groups.iter().flatten() {
        for s in t.nodes.clone() {
            let range = pat_ptr[s]..pat_ptr[s + 1];
            let own = pattern[range.clone()].partition_point(|&r| r < t.cols.end);
            local[s] = own;
            for (i, m) in mapped[range].iter_mut().enumerate() {
                *m = if i < own {
                    m.checked_sub(t.cols.start)?
                } else if top.contains(m) {
                    *m - top.start
                } else {
                    return None;
                };
            }
        }
    }
    Some((mapped, local))
}

/// The supernodes renumbered as an [`partition::Arrangement`] orders them, columns with them,
/// so that each group's subtree is one range of supernodes and of columns (faer numbers
/// children before parents but does not keep subtrees together). Along any path to a root both
/// numberings increase, so each pattern, which is such a path's columns, stays sorted.
struct Relabel {
    starts: Vec<usize>,
    pat_ptr: Vec<usize>,
    pattern: Vec<usize>,
    val_ptr: Vec<Range<usize>>,
    fwd: Vec<usize>,
}

impl Relabel {
    /// The supernodes' values in the new order, so that a solve streams them front to back.
    fn values(&self, values: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(values.len());
        for r in &self.val_ptr {
            out.extend_from_slice(&values[r.clone()]);
        }
        out
    }

    /// Where each supernode's values start in [`Relabel::values`], and the end.
    fn val_starts(&self) -> Vec<usize> {
        let mut starts = Vec::with_capacity(self.val_ptr.len() + 1);
        starts.push(0);
        for r in &self.val_ptr {
            starts.push(starts[starts.len() - 1] + r.len());
        }
        starts
    }

    fn new(
        order: &[usize],
        starts: &[usize],
        pat_ptr: &[usize],
        pattern: &[usize],
        val_ptr: &[usize],
        fwd: &[usize],
    ) -> Option<Relabel> {
        let n = fwd.len();
        let ns = order.len();
        let mut new_col = vec![0usize; n];
        let mut out = Relabel {
            starts: vec![0],
            pat_ptr: vec![0],
            pattern: Vec::with_capacity(pattern.len()),
            val_ptr: Vec::with_capacity(ns),
            fwd: Vec::with_capacity(n),
        };
        for &s in order {
            let at = out.fwd.len();
            for (i, c) in (starts[s]..starts[s + 1]).enumerate() {
                new_col[c] = at + i;
                out.fwd.push(fwd[c]);
            }
            out.starts.push(out.fwd.len());
        }
        for &s in order {
            let before = out.pattern.len();
            out.pattern.extend(
                pattern[pat_ptr[s]..pat_ptr[s + 1]]
                    .iter()
                    .map(|&r| new_col[r]),
            );
            if out.pattern[before..].windows(2).any(|w| w[0] >= w[1]) {
                return None;
            }
            out.pat_ptr.push(out.pattern.len());
            out.val_ptr.push(val_ptr[s]..val_ptr[s + 1]);
        }
        Some(out)
    }
}
