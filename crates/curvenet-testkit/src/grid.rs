//! Square grids.

use crate::lerp_steps;
use curvenet_geom::PolyMesh;
use glam::Vec3;

/// How a [`Grid`] cell becomes faces. Cell corners are `a = (i, j)`, `b = (i + 1, j)`,
/// `c = (i + 1, j + 1)`, `d = (i, j + 1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tess {
    /// One quad `a b c d` per cell.
    Quads,
    /// Two triangles `a b c`, `a c d` per cell (split along the a–c diagonal).
    Triangles,
    /// Rows `j % 3` of quads, triangles and hexagons (two cells merged, `a b b' c' c d`, with two
    /// flat corners; a row's odd last cell stays a quad): a polygon mix on a flat grid.
    Mixed,
}

/// An `n × n` grid of cells over the square `[lo, hi]²` in the xy plane, with `z = height(x, y)`.
/// Points are row-major (`(i, j)` is point `j (n + 1) + i`) and faces counter-clockwise seen from
/// +z, cell by cell in the same order.
///
/// ```
/// let m = curvenet_testkit::Grid::new(2).extent(-1.0, 1.0).mesh();
/// assert_eq!((m.points.len(), m.face_counts.len()), (9, 4));
/// ```
pub struct Grid {
    n: u32,
    lo: f32,
    hi: f32,
    tess: Tess,
    height: Box<dyn Fn(f32, f32) -> f32>,
}

impl Grid {
    /// `n × n` unit quads from the origin (`[0, n]²`), flat.
    pub fn new(n: u32) -> Grid {
        Grid {
            n,
            lo: 0.0,
            hi: n as f32,
            tess: Tess::Quads,
            height: Box::new(|_, _| 0.0),
        }
    }

    /// Spans `[lo, hi]²` instead.
    pub fn extent(self, lo: f32, hi: f32) -> Grid {
        Grid { lo, hi, ..self }
    }

    /// Splits the cells this way instead of into quads.
    pub fn tess(self, tess: Tess) -> Grid {
        Grid { tess, ..self }
    }

    /// Lifts each point to `z = height(x, y)`.
    pub fn height(self, height: impl Fn(f32, f32) -> f32 + 'static) -> Grid {
        Grid {
            height: Box::new(height),
            ..self
        }
    }

    pub fn mesh(&self) -> PolyMesh {
        let n = self.n;
        let mut points = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
        for j in 0..=n {
            let y = lerp_steps(self.lo, self.hi, j, n);
            for i in 0..=n {
                let x = lerp_steps(self.lo, self.hi, i, n);
                points.push(Vec3::new(x, y, (self.height)(x, y)));
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let (mut face_counts, mut face_indices) = (Vec::new(), Vec::new());
        for j in 0..n {
            let row = match self.tess {
                Tess::Quads => 0,
                Tess::Triangles => 1,
                Tess::Mixed => j % 3,
            };
            let mut i = 0;
            while i < n {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                match row {
                    1 => {
                        face_counts.extend([3, 3]);
                        face_indices.extend([a, b, c, a, c, d]);
                    }
                    2 if i + 2 <= n => {
                        face_counts.push(6);
                        face_indices.extend([a, b, id(i + 2, j), id(i + 2, j + 1), c, d]);
                        i += 1;
                    }
                    _ => {
                        face_counts.push(4);
                        face_indices.extend([a, b, c, d]);
                    }
                }
                i += 1;
            }
        }
        PolyMesh {
            points,
            face_counts,
            face_indices,
        }
    }
}
