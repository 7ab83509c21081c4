//! The polygon Laplacian of de Goes, Butts and Desbrun ("Discrete differential operators on
//! polygonal meshes", SIGGRAPH 2020), one polygon at a time.
//!
//! For a polygon with corners X (n × 3, in order, possibly non-planar, possibly with repeated
//! positions where a crack doubles back):
//!
//! * D is the cyclic difference (row i: −1 at i, +1 at i+1), A the cyclic average (row i: ½ at i
//!   and i+1), E = DX the edge vectors;
//! * a = ½ Σ xᵢ × xᵢ₊₁ is the vector area, |a| the area, n = a/|a| the normal;
//! * G = −(1/|a|) \[n\]× Eᵀ A is the gradient (3 × n). Column i works out to
//!   (xᵢ₊₁ − xᵢ₋₁) × n / (2|a|), which is what we evaluate;
//! * the paper's sharp is U = (1/|a|)\[n\]×(AX − 1cᵀ)ᵀ (edge midpoints about the centroid c),
//!   with UD = G; its flat is V = E(I − nnᵀ), and the projection P = I − VU measures what the
//!   sharp loses. We only ever need P applied to exact one-forms, PD = D − VG, and because G is
//!   tangent (nᵀG = 0) that is Q = D − EG;
//! * the inner product on one-forms is M = |a| UᵀU + λ PᵀP, and the Laplacian L = DᵀMD becomes
//!   **L = |a| GᵀG + λ QᵀQ**, λ = 1 as the paper recommends.
//!
//! Sign convention: L is the *stiffness* matrix (the weak form of −Δ), symmetric positive
//! semi-definite with the constants in its kernel — the paper's convention. Some libraries (DGtal)
//! negate it. For any polygon, planar or not, G X = I − nnᵀ: G returns the tangential part of a
//! linear function's gradient. On a planar polygon that makes QX = 0 too, so the assembled L is
//! linear-precise; on a triangle Q vanishes altogether and L is the cotangent stiffness matrix.
//!
//! Units: G scales as 1/length, and both terms of L are dimensionless (|a|·|G|² and the
//! difference of dimensionless D and EG), so L does not change when the polygon is scaled.
//!
//! A polygon whose area vanishes against its perimeter has no normal and no gradient; it is
//! refused with [`LaplacianError::Degenerate`]. [`edge_laplacian`] is the fallback the solver uses
//! for such faces: λDᵀD, the part of L that survives without a tangent plane.

use glam::{DMat3, DVec3};

/// The weight of the stabilising term recommended by the paper.
pub const DEFAULT_LAMBDA: f64 = 1.0;

/// A polygon counts as degenerate when |a| ≤ this × perimeter². An equilateral triangle sits at
/// about 0.048; a sliver a cut-cell routine leaves beside a snapped vertex is still many orders
/// above this, so only faces that are flat-out collinear (or collapsed) land below it.
pub const DEGENERATE_AREA_RATIO: f64 = 1e-12;

/// Why a polygon's operators could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LaplacianError {
    #[error("a polygon needs at least 3 corners, this one has {count}")]
    TooFewCorners { count: usize },
    #[error("corner {corner} is not finite")]
    NonFinite { corner: usize },
    #[error("lambda = {lambda}: must be finite and greater than 0")]
    InvalidLambda { lambda: f64 },
    #[error("degenerate polygon: area {area:e} against perimeter {perimeter:e}")]
    Degenerate { area: f64, perimeter: f64 },
}

/// The operators of one polygon: its vector area, gradient and Laplacian.
#[derive(Clone, Debug, PartialEq)]
pub struct PolygonLaplacian {
    vector_area: DVec3,
    area: f64,
    normal: DVec3,
    gradient: Vec<DVec3>,
    matrix: Vec<f64>,
}

impl PolygonLaplacian {
    /// Builds the operators of the polygon with these corners; `lambda` weighs the stabilising
    /// term ([`DEFAULT_LAMBDA`] in the paper).
    pub fn new(corners: &[DVec3], lambda: f64) -> Result<PolygonLaplacian, LaplacianError> {
        let mut gradient = Vec::new();
        let mut matrix = Vec::new();
        let vector_area = polygon_laplacian_into(corners, lambda, &mut matrix, &mut gradient)?;
        let area = vector_area.length();
        Ok(PolygonLaplacian {
            vector_area,
            area,
            normal: vector_area / area,
            gradient,
            matrix,
        })
    }

    /// The number of corners.
    pub fn len(&self) -> usize {
        self.gradient.len()
    }

    /// Always false: a polygon has at least three corners.
    pub fn is_empty(&self) -> bool {
        self.gradient.is_empty()
    }

    /// a = ½ Σ xᵢ × xᵢ₊₁.
    pub fn vector_area(&self) -> DVec3 {
        self.vector_area
    }

    /// |a|.
    pub fn area(&self) -> f64 {
        self.area
    }

    /// a / |a|.
    pub fn normal(&self) -> DVec3 {
        self.normal
    }

    /// The columns of G: `gradient()[i]` is the gradient of the function that is 1 at corner i
    /// and 0 at the others.
    pub fn gradient(&self) -> &[DVec3] {
        &self.gradient
    }

    /// L as n × n values, row-major; exactly symmetric.
    pub fn matrix(&self) -> &[f64] {
        &self.matrix
    }

    /// L\[i\]\[j\], or `None` outside the polygon.
    pub fn entry(&self, i: usize, j: usize) -> Option<f64> {
        let n = self.len();
        (i < n && j < n).then(|| self.matrix[i * n + j])
    }

    /// G u for one value per corner; `None` when the lengths differ.
    pub fn apply_gradient(&self, values: &[f64]) -> Option<DVec3> {
        (values.len() == self.len()).then(|| {
            self.gradient
                .iter()
                .zip(values)
                .fold(DVec3::ZERO, |acc, (g, v)| acc + *g * *v)
        })
    }

    /// L u for one value per corner; `None` when the lengths differ.
    pub fn apply(&self, values: &[f64]) -> Option<Vec<f64>> {
        let n = self.len();
        (values.len() == n).then(|| {
            self.matrix
                .chunks_exact(n)
                .map(|row| row.iter().zip(values).map(|(l, v)| l * v).sum())
                .collect()
        })
    }
}

/// a = ½ Σ xᵢ × xᵢ₊₁, taken about the centroid so that polygons far from the origin do not lose
/// their digits to cancellation (the sum does not depend on the origin for a closed polygon).
pub fn vector_area(corners: &[DVec3]) -> DVec3 {
    let n = corners.len();
    if n < 3 {
        return DVec3::ZERO;
    }
    let c = centroid(corners);
    let mut a = DVec3::ZERO;
    for i in 0..n {
        let p = corners[i] - c;
        let q = corners[(i + 1) % n] - c;
        a += p.cross(q);
    }
    0.5 * a
}

/// The mean of the corners.
pub fn centroid(corners: &[DVec3]) -> DVec3 {
    if corners.is_empty() {
        return DVec3::ZERO;
    }
    corners.iter().copied().sum::<DVec3>() / corners.len() as f64
}

/// Writes L (row-major, n × n) into `matrix` and the columns of G into `gradient`, reusing their
/// allocations, and returns the vector area. On error both are left empty.
pub fn polygon_laplacian_into(
    corners: &[DVec3],
    lambda: f64,
    matrix: &mut Vec<f64>,
    gradient: &mut Vec<DVec3>,
) -> Result<DVec3, LaplacianError> {
    matrix.clear();
    gradient.clear();
    let n = corners.len();
    if n < 3 {
        return Err(LaplacianError::TooFewCorners { count: n });
    }
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(LaplacianError::InvalidLambda { lambda });
    }
    if let Some(corner) = corners.iter().position(|x| !x.is_finite()) {
        return Err(LaplacianError::NonFinite { corner });
    }

    let a = vector_area(corners);
    let area = a.length();
    let perimeter: f64 = (0..n)
        .map(|i| (corners[(i + 1) % n] - corners[i]).length())
        .sum();
    // Written so that a NaN area (overflowing coordinates) also counts as degenerate.
    if !(area > DEGENERATE_AREA_RATIO * perimeter * perimeter && area.is_finite()) {
        return Err(LaplacianError::Degenerate { area, perimeter });
    }
    let normal = a / area;

    gradient.extend((0..n).map(|i| {
        let next = corners[(i + 1) % n];
        let prev = corners[(i + n - 1) % n];
        (next - prev).cross(normal) / (2.0 * area)
    }));

    // QᵀQ with Q = D − EG (D the cyclic difference, row j the edge e_j = x_{j+1} − x_j), without
    // forming Q: expanding the product gives, for corners i and k,
    //   (QᵀQ)_ik = (DᵀD)_ik − d_i·g_k − d_k·g_i + g_i·(M g_k),
    // where DᵀD is 2 on the diagonal and −1 between cyclic neighbours, d_i = e_{i−1} − e_i is
    // row i of DᵀE (Dᵀ applied to the edges), and M = Σ_j e_j e_jᵀ. That is O(n²) per face instead
    // of the O(n³) product, which mattered for large n-gons (a 400-gon cap cost more than the
    // rest of a 94k-vertex mesh).
    let edge = |j: usize| corners[(j + 1) % n] - corners[j];
    let mut m = DMat3::ZERO;
    for j in 0..n {
        let e = edge(j);
        m += DMat3::from_cols(e * e.x, e * e.y, e * e.z);
    }
    let d: Vec<DVec3> = (0..n).map(|i| edge((i + n - 1) % n) - edge(i)).collect();
    let mg: Vec<DVec3> = gradient.iter().map(|g| m * *g).collect();
    matrix.resize(n * n, 0.0);
    for i in 0..n {
        for k in i..n {
            let dtd = if i == k {
                2.0
            } else if k == i + 1 || (i == 0 && k == n - 1) {
                -1.0
            } else {
                0.0
            };
            let qq = dtd - d[i].dot(gradient[k]) - d[k].dot(gradient[i]) + gradient[i].dot(mg[k]);
            let v = area * gradient[i].dot(gradient[k]) + lambda * qq;
            matrix[i * n + k] = v;
            matrix[k * n + i] = v;
        }
    }
    Ok(a)
}

/// λDᵀD for an n-gon, row-major: what the solver uses for a degenerate face. It keeps the
/// constants in the kernel and ties consecutive corners together, so a collapsed face neither
/// breaks the factorisation nor lets its corners drift apart; it is not linear-precise, which
/// costs nothing when the face has no extent to be precise over.
pub fn edge_laplacian(n: usize, lambda: f64) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    if n < 2 {
        return m;
    }
    for j in 0..n {
        let (a, b) = (j, (j + 1) % n);
        m[a * n + a] += lambda;
        m[b * n + b] += lambda;
        m[a * n + b] -= lambda;
        m[b * n + a] -= lambda;
    }
    m
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use curvenet_testkit::Rng;
    use faer::{Mat, Side};
    use glam::{DMat3, DQuat};

    /// A planar patch of the unit square mixing triangles, quads, pentagons and hexagons
    /// (convex and not): an m × m grid with jittered interior vertices, extra vertices pushed off
    /// some vertical edges (making one neighbour convex and the other concave), and some cells
    /// split into triangles. Faces are counter-clockwise seen from +z.
    pub(crate) struct PlanarPatch {
        pub points: Vec<DVec3>,
        pub faces: Vec<Vec<u32>>,
        pub boundary: Vec<bool>,
    }

    pub(crate) fn mixed_planar_patch(m: usize, seed: u64) -> PlanarPatch {
        let mut rng = Rng::lcg(seed);
        let h = 1.0 / m as f64;
        let grid = |i: usize, j: usize| (j * (m + 1) + i) as u32;
        let mut points = Vec::new();
        let mut boundary = Vec::new();
        for j in 0..=m {
            for i in 0..=m {
                let on_boundary = i == 0 || j == 0 || i == m || j == m;
                let jitter = if on_boundary {
                    DVec3::ZERO
                } else {
                    DVec3::new(rng.range_f64(-1.0, 1.0), rng.range_f64(-1.0, 1.0), 0.0) * 0.1 * h
                };
                points.push(DVec3::new(i as f64 * h, j as f64 * h, 0.0) + jitter);
                boundary.push(on_boundary);
            }
        }
        // Midpoints on interior vertical edges (x index i, rows j..j+1), pushed sideways.
        let mut mid = vec![None; (m + 1) * m];
        for j in 0..m {
            for i in 1..m {
                if (5 * i + 3 * j) % 4 < 2 {
                    let a = points[grid(i, j) as usize];
                    let b = points[grid(i, j + 1) as usize];
                    let side = if (i + j) % 2 == 0 { 0.3 } else { -0.3 };
                    mid[j * (m + 1) + i] = Some(points.len() as u32);
                    points.push(0.5 * (a + b) + DVec3::new(side * h, 0.0, 0.0));
                    boundary.push(false);
                }
            }
        }
        let mut faces = Vec::new();
        for j in 0..m {
            for i in 0..m {
                let (bl, br, tr, tl) = (
                    grid(i, j),
                    grid(i + 1, j),
                    grid(i + 1, j + 1),
                    grid(i, j + 1),
                );
                let mut poly = vec![bl, br];
                if let Some(v) = mid[j * (m + 1) + i + 1] {
                    poly.push(v);
                }
                poly.push(tr);
                poly.push(tl);
                if let Some(v) = mid[j * (m + 1) + i] {
                    poly.push(v);
                }
                match (poly.len(), (i + 3 * j) % 4) {
                    (4, 1) => {
                        faces.push(vec![bl, br, tr]);
                        faces.push(vec![bl, tr, tl]);
                    }
                    (4, 2) => {
                        faces.push(vec![bl, br, tl]);
                        faces.push(vec![br, tr, tl]);
                    }
                    _ => faces.push(poly),
                }
            }
        }
        PlanarPatch {
            points,
            faces,
            boundary,
        }
    }

    /// The dense assembly of the per-face Laplacians over a whole mesh.
    fn assemble(points: &[DVec3], faces: &[Vec<u32>]) -> Vec<f64> {
        let n = points.len();
        let mut l = vec![0.0; n * n];
        for f in faces {
            let x: Vec<DVec3> = f.iter().map(|&v| points[v as usize]).collect();
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            for (a, &va) in f.iter().enumerate() {
                for (b, &vb) in f.iter().enumerate() {
                    l[va as usize * n + vb as usize] += lf.entry(a, b).unwrap();
                }
            }
        }
        l
    }

    fn max_abs(m: &[f64]) -> f64 {
        m.iter().fold(0.0, |a, b| a.max(b.abs()))
    }

    /// Test polygons: a triangle, convex and non-convex planar polygons, a non-planar hexagon, a
    /// square with a crack running in from its bottom edge (a repeated corner), and one with a
    /// zero-length edge.
    fn samples() -> Vec<(&'static str, Vec<DVec3>)> {
        let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let mut rng = Rng::lcg(7);
        let hexagon: Vec<DVec3> = (0..6)
            .map(|k| {
                let t = k as f64 * std::f64::consts::TAU / 6.0;
                v(t.cos(), t.sin(), 0.3 * rng.range_f64(-1.0, 1.0))
            })
            .collect();
        vec![
            (
                "triangle",
                vec![v(0.1, 0.0, 0.0), v(1.3, 0.2, 0.1), v(0.4, 0.9, -0.2)],
            ),
            (
                "quad",
                vec![
                    v(0.0, 0.0, 0.0),
                    v(1.0, 0.0, 0.0),
                    v(1.2, 0.8, 0.0),
                    v(-0.1, 1.1, 0.0),
                ],
            ),
            (
                "concave pentagon",
                vec![
                    v(0.0, 0.0, 0.0),
                    v(2.0, 0.0, 0.0),
                    v(2.0, 2.0, 0.0),
                    v(1.0, 0.6, 0.0),
                    v(0.0, 2.0, 0.0),
                ],
            ),
            ("non-planar hexagon", hexagon),
            (
                "cracked square",
                vec![
                    v(0.0, 0.0, 0.0),
                    v(0.5, 0.0, 0.0),
                    v(0.5, 0.5, 0.0),
                    v(0.5, 0.0, 0.0),
                    v(1.0, 0.0, 0.0),
                    v(1.0, 1.0, 0.0),
                    v(0.0, 1.0, 0.0),
                ],
            ),
            (
                "zero-length edge",
                vec![
                    v(0.0, 0.0, 0.0),
                    v(1.0, 0.0, 0.0),
                    v(1.0, 0.0, 0.0),
                    v(1.0, 1.0, 0.0),
                    v(0.0, 1.0, 0.0),
                ],
            ),
        ]
    }

    /// The O(n²) expansion of QᵀQ against forming Q = D − EG and multiplying it out, on
    /// non-planar, uneven n-gons.
    #[test]
    fn the_expanded_product_equals_the_definition() {
        let mut rng = Rng::lcg(0x5eed);
        for n in 3..=12 {
            let corners: Vec<DVec3> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * (i as f64 + 0.3 * rng.range_f64(-1.0, 1.0))
                        / n as f64;
                    let r = 1.0 + 0.2 * rng.range_f64(-1.0, 1.0);
                    DVec3::new(r * a.cos(), r * a.sin(), 0.3 * rng.range_f64(-1.0, 1.0))
                })
                .collect();
            let lambda = 0.7;
            let (mut l, mut g) = (Vec::new(), Vec::new());
            let area = polygon_laplacian_into(&corners, lambda, &mut l, &mut g)
                .unwrap()
                .length();
            let mut q = vec![0.0; n * n];
            for j in 0..n {
                let e = corners[(j + 1) % n] - corners[j];
                for k in 0..n {
                    q[j * n + k] = -e.dot(g[k]);
                }
                q[j * n + j] -= 1.0;
                q[j * n + (j + 1) % n] += 1.0;
            }
            for i in 0..n {
                for k in 0..n {
                    let qq: f64 = (0..n).map(|j| q[j * n + i] * q[j * n + k]).sum();
                    let want = area * g[i].dot(g[k]) + lambda * qq;
                    assert!(
                        (l[i * n + k] - want).abs() < 1e-12 * (1.0 + want.abs()),
                        "n = {n}, ({i}, {k})"
                    );
                }
            }
        }
    }

    #[test]
    fn symmetric_with_constants_in_the_kernel() {
        for (name, x) in samples() {
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            let n = lf.len();
            let scale = max_abs(lf.matrix());
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(lf.entry(i, j), lf.entry(j, i), "{name}: not symmetric");
                }
            }
            let l1 = lf.apply(&vec![1.0; n]).unwrap();
            assert!(max_abs(&l1) <= 1e-13 * scale, "{name}: L·1 = {l1:?}");
            let g1 = lf.apply_gradient(&vec![1.0; n]).unwrap();
            assert!(
                g1.length() <= 1e-13 * lf.gradient()[0].length(),
                "{name}: G·1 = {g1}"
            );
        }
    }

    #[test]
    fn positive_semi_definite() {
        for (name, x) in samples() {
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            let n = lf.len();
            let m = Mat::from_fn(n, n, |i, j| lf.entry(i, j).unwrap());
            let eig = m.as_ref().self_adjoint_eigenvalues(Side::Lower).unwrap();
            let scale = max_abs(lf.matrix());
            assert!(
                eig[0] >= -1e-12 * scale,
                "{name}: smallest eigenvalue {}",
                eig[0]
            );
            // Only the constants in the kernel: the second eigenvalue is clearly positive.
            assert!(
                eig[1] > 1e-6 * scale,
                "{name}: kernel larger than the constants: {eig:?}"
            );
        }
        // Random quadratic forms on random non-planar polygons.
        let mut rng = Rng::lcg(11);
        for n in 3..10 {
            let x: Vec<DVec3> = (0..n)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / n as f64;
                    DVec3::new(t.cos(), t.sin(), 0.0) + 0.3 * rng.dvec3(-1.0, 1.0)
                })
                .collect();
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            let scale = max_abs(lf.matrix());
            for _ in 0..50 {
                let u: Vec<f64> = (0..n).map(|_| rng.range_f64(-1.0, 1.0)).collect();
                let lu = lf.apply(&u).unwrap();
                let q: f64 = u.iter().zip(&lu).map(|(a, b)| a * b).sum();
                assert!(q >= -1e-12 * scale * n as f64, "uᵀLu = {q}");
            }
        }
    }

    #[test]
    fn equals_the_cotangent_laplacian_on_triangles() {
        let mut rng = Rng::lcg(3);
        for _ in 0..20 {
            let x = [
                rng.dvec3(-1.0, 1.0),
                rng.dvec3(-1.0, 1.0),
                rng.dvec3(-1.0, 1.0),
            ];
            for lambda in [DEFAULT_LAMBDA, 0.1, 10.0] {
                let lf = PolygonLaplacian::new(&x, lambda).unwrap();
                let scale = max_abs(lf.matrix());
                for i in 0..3 {
                    let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                    // The edge j–k is opposite corner i; its weight is −½ cot of the angle at i.
                    let (u, v) = (x[j] - x[i], x[k] - x[i]);
                    let cot = u.dot(v) / u.cross(v).length();
                    let expected = -0.5 * cot;
                    let got = lf.entry(j, k).unwrap();
                    assert!(
                        (got - expected).abs() <= 1e-12 * scale,
                        "L[{j}][{k}] = {got}, cotan {expected}"
                    );
                }
                for i in 0..3 {
                    let off: f64 = (0..3)
                        .filter(|&j| j != i)
                        .map(|j| lf.entry(i, j).unwrap())
                        .sum();
                    assert!((lf.entry(i, i).unwrap() + off).abs() <= 1e-12 * scale);
                }
            }
        }
    }

    #[test]
    fn gradient_is_exact_for_linear_functions() {
        let mut rng = Rng::lcg(5);
        for (name, x) in samples() {
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            let n = lf.normal();
            for _ in 0..5 {
                let c = rng.dvec3(-1.0, 1.0);
                let values: Vec<f64> = x.iter().map(|p| c.dot(*p) + 0.7).collect();
                let g = lf.apply_gradient(&values).unwrap();
                // Always the tangential part, planar or not (G X = I − nnᵀ holds for any polygon)…
                let tangential = c - n * n.dot(c);
                assert!(
                    (g - tangential).length() <= 1e-12 * c.length(),
                    "{name}: G f = {g}, want {tangential}"
                );
                // …and on a planar polygon an in-plane gradient comes back unchanged.
                if name != "non-planar hexagon" {
                    let g = lf
                        .apply_gradient(&x.iter().map(|p| tangential.dot(*p)).collect::<Vec<_>>())
                        .unwrap();
                    assert!((g - tangential).length() <= 1e-12 * c.length(), "{name}");
                }
            }
        }
    }

    #[test]
    fn assembled_laplacian_is_linear_precise_on_a_planar_mesh() {
        let patch = mixed_planar_patch(6, 1);
        let sizes: Vec<usize> = patch.faces.iter().map(Vec::len).collect();
        for k in [3, 4, 5, 6] {
            assert!(
                sizes.contains(&k),
                "the patch should contain {k}-gons: {sizes:?}"
            );
        }
        // Tilt the patch out of the xy-plane so nothing relies on axis alignment.
        let rot = DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 1.1);
        let points: Vec<DVec3> = patch
            .points
            .iter()
            .map(|p| rot * *p + DVec3::new(3.0, -2.0, 5.0))
            .collect();
        let l = assemble(&points, &patch.faces);
        let n = points.len();
        let scale = max_abs(&l);
        let mut rng = Rng::lcg(9);
        for _ in 0..5 {
            let c = rng.dvec3(-1.0, 1.0);
            let f: Vec<f64> = points.iter().map(|p| c.dot(*p) - 1.5).collect();
            for v in 0..n {
                let lf: f64 = (0..n).map(|w| l[v * n + w] * f[w]).sum();
                if !patch.boundary[v] {
                    assert!(
                        lf.abs() <= 1e-12 * scale * 10.0,
                        "interior vertex {v}: (L f) = {lf}"
                    );
                }
            }
        }
    }

    #[test]
    fn scale_and_rigid_motion() {
        let mut rng = Rng::lcg(13);
        for (name, x) in samples() {
            let lf = PolygonLaplacian::new(&x, DEFAULT_LAMBDA).unwrap();
            let scale = max_abs(lf.matrix());
            for s in [1e-3, 0.5, 7.0, 1e4] {
                let rot = DMat3::from_quat(DQuat::from_scaled_axis(rng.dvec3(-1.0, 1.0)));
                let t = rng.dvec3(-1.0, 1.0) * 10.0;
                let y: Vec<DVec3> = x.iter().map(|p| s * (rot * *p) + t).collect();
                let ly = PolygonLaplacian::new(&y, DEFAULT_LAMBDA).unwrap();
                // L is dimensionless: unchanged under scale and rigid motion.
                for (a, b) in lf.matrix().iter().zip(ly.matrix()) {
                    assert!(
                        (a - b).abs() <= 1e-10 * scale,
                        "{name}, s = {s}: {a} vs {b}"
                    );
                }
                // G is 1/length and turns with the polygon.
                for (g, gy) in lf.gradient().iter().zip(ly.gradient()) {
                    let want = rot * *g / s;
                    assert!(
                        (want - *gy).length() <= 1e-10 * want.length().max(1.0 / s),
                        "{name}, s = {s}"
                    );
                }
                assert!((ly.area() - s * s * lf.area()).abs() <= 1e-12 * s * s * lf.area());
            }
        }
    }

    #[test]
    fn degenerate_and_invalid_polygons_are_refused() {
        let v = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let collinear = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(3.0, 0.0)];
        assert!(matches!(
            PolygonLaplacian::new(&collinear, DEFAULT_LAMBDA),
            Err(LaplacianError::Degenerate { .. })
        ));
        let collapsed = [v(1.0, 1.0); 4];
        assert!(matches!(
            PolygonLaplacian::new(&collapsed, DEFAULT_LAMBDA),
            Err(LaplacianError::Degenerate { .. })
        ));
        // A crack that runs out and back with nothing else: no area at all.
        let sliver = [v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(1.0, 0.0)];
        assert!(matches!(
            PolygonLaplacian::new(&sliver, DEFAULT_LAMBDA),
            Err(LaplacianError::Degenerate { .. })
        ));
        assert_eq!(
            PolygonLaplacian::new(&collinear[..2], DEFAULT_LAMBDA),
            Err(LaplacianError::TooFewCorners { count: 2 })
        );
        let nan = [v(0.0, 0.0), v(f64::NAN, 0.0), v(0.0, 1.0)];
        assert_eq!(
            PolygonLaplacian::new(&nan, DEFAULT_LAMBDA),
            Err(LaplacianError::NonFinite { corner: 1 })
        );
        let huge = [v(0.0, 0.0), v(1e200, 0.0), v(0.0, 1e200)];
        assert!(matches!(
            PolygonLaplacian::new(&huge, DEFAULT_LAMBDA),
            Err(LaplacianError::Degenerate { .. })
        ));
        let tri = [v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
        for lambda in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                PolygonLaplacian::new(&tri, lambda),
                Err(LaplacianError::InvalidLambda { .. })
            ));
        }
    }

    #[test]
    fn edge_fallback_is_symmetric_psd_with_constants_in_the_kernel() {
        for n in 3..8 {
            let m = edge_laplacian(n, 2.0);
            let mat = Mat::from_fn(n, n, |i, j| m[i * n + j]);
            let eig = mat.as_ref().self_adjoint_eigenvalues(Side::Lower).unwrap();
            assert!(eig[0].abs() < 1e-12 && eig[1] > 1e-3);
            for i in 0..n {
                assert!(m[i * n..(i + 1) * n].iter().sum::<f64>().abs() < 1e-15);
                for j in 0..n {
                    assert_eq!(m[i * n + j], m[j * n + i]);
                }
            }
        }
    }
}
