//! The dense part of a supernode: its diagonal block and the rows below it. Values are faer's:
//! column-major, each column the full height of the supernode (its width, then its pattern), the
//! diagonal block's upper triangle unused.

/// Forward, L y = b on the supernode's own rows `xs` (its width), leaving −L_below·y in `tmp`
/// (one row per pattern entry) for the caller to scatter, so that each row there is touched
/// once per supernode rather than once per column.
#[inline(always)]
pub(super) fn forward_dense<const K: usize>(
    vals: &[f64],
    width: usize,
    xs: &mut [[f64; K]],
    tmp: &mut [[f64; K]],
) {
    let height = vals.len() / width;
    tmp.fill([0.0; K]);
    for (c, l) in vals.chunks_exact(height).enumerate() {
        scale(&mut xs[c], 1.0 / l[c]);
        let y = xs[c];
        for (x, &lv) in xs[c + 1..].iter_mut().zip(&l[c + 1..width]) {
            sub_mul(x, lv, &y);
        }
        for (t, &lv) in tmp.iter_mut().zip(&l[width..]) {
            sub_mul(t, lv, &y);
        }
    }
}

/// Backward, Lᵀ x = y on the supernode's own rows `xs`, the rows below already solved and
/// gathered in `tmp` (one per pattern entry): columns last to first.
#[inline(always)]
pub(super) fn backward_dense<const K: usize>(
    vals: &[f64],
    width: usize,
    xs: &mut [[f64; K]],
    tmp: &[[f64; K]],
) {
    let height = vals.len() / width;
    for (c, l) in vals.chunks_exact(height).enumerate().rev() {
        let (head, solved) = xs.split_at_mut(c + 1);
        let mut acc = head[c];
        for (s, &lv) in solved.iter().zip(&l[c + 1..width]) {
            sub_mul(&mut acc, lv, s);
        }
        for (t, &lv) in tmp.iter().zip(&l[width..]) {
            sub_mul(&mut acc, lv, t);
        }
        scale(&mut acc, 1.0 / l[c]);
        head[c] = acc;
    }
}

/// y −= l·x, fused per entry.
#[inline(always)]
pub(super) fn sub_mul<const K: usize>(y: &mut [f64; K], l: f64, x: &[f64; K]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y = (-l).mul_add(*x, *y);
    }
}

#[inline(always)]
pub(super) fn scale<const K: usize>(y: &mut [f64; K], a: f64) {
    for y in y.iter_mut() {
        *y *= a;
    }
}
