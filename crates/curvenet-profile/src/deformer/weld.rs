//! Welding seams before the deformer sees the mesh.
//!
//! Meshes exported for real-time use (glTF, hence many USD assets) split vertices along UV and
//! normal seams: the surface is closed, but its topology has a boundary along every seam, and a
//! curve drawn across a seam would "run off the mesh". The deformer binds and solves on the
//! welded mesh and every copy of a welded vertex takes its result, so seams stay closed.
//!
//! Only seams are welded: two boundary edges (each used by one face) whose end points coincide
//! exactly, in opposite directions — the two sides of one cut through a surface — and only where
//! that pairing is unambiguous. Vertices that merely share a position (a double-sided card's two
//! faces, separate shells touching) are left apart. Surfaces modelled touching along an open edge
//! at bind time (closed lips with coincident vertices) look exactly like a seam and are sewn
//! where the curvenet reaches them; model a gap, or keep them in separate meshes.

use crate::union_find::UnionFind;
use curvenet_geom::mesh::PolyMesh;
use glam::Vec3;
use std::collections::HashMap;

/// Which welded vertex each input vertex became.
#[derive(Clone, Debug, PartialEq)]
pub struct Weld {
    /// Per input vertex, its welded vertex.
    pub of_input: Vec<u32>,
    /// Per welded vertex, the first input vertex at its position.
    pub first_input: Vec<u32>,
}

/// A position, bit for bit.
type Key = [u32; 3];

fn key(p: Vec3) -> Key {
    // +0.0 and -0.0 are one position.
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

impl Weld {
    /// Welds the seams of `mesh` and returns the welded mesh, or `None` when it has none.
    pub fn new(mesh: &PolyMesh) -> Option<(Weld, PolyMesh)> {
        // Directed edges of every face, and how many faces use each undirected edge.
        let mut directed: Vec<(u32, u32)> = Vec::with_capacity(mesh.face_indices.len());
        for face in mesh.faces() {
            for (k, &a) in face.iter().enumerate() {
                directed.push((a, face[(k + 1) % face.len()]));
            }
        }
        let mut uses: HashMap<(u32, u32), u32> = HashMap::with_capacity(directed.len());
        for &(a, b) in &directed {
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
        // Boundary edges by the positions of their ends, in their direction.
        let point = |v: u32| mesh.points.get(v as usize).copied().unwrap_or(Vec3::NAN);
        let mut by_ends: HashMap<(Key, Key), Vec<(u32, u32)>> = HashMap::new();
        for &(a, b) in &directed {
            if uses.get(&(a.min(b), a.max(b))) == Some(&1) {
                by_ends
                    .entry((key(point(a)), key(point(b))))
                    .or_default()
                    .push((a, b));
            }
        }
        let mut seams = UnionFind::new(mesh.points.len());
        let mut welded_any = false;
        for (ends, here) in &by_ends {
            let Some(there) = by_ends.get(&(ends.1, ends.0)) else {
                continue;
            };
            // One edge each way: a seam. More is ambiguous (a non-manifold stack); leave it.
            let ([(a, b)], [(c, d)]) = (here.as_slice(), there.as_slice()) else {
                continue;
            };
            if a == d || b == c {
                continue;
            }
            for (u, v) in [(*a, *d), (*b, *c)] {
                welded_any |= seams.union(u as usize, v as usize);
            }
        }
        if !welded_any {
            return None;
        }
        let mut index = vec![u32::MAX; mesh.points.len()];
        let mut of_input = Vec::with_capacity(mesh.points.len());
        let mut first_input = Vec::new();
        for v in 0..mesh.points.len() as u32 {
            let root = seams.find(v as usize);
            if index[root] == u32::MAX {
                index[root] = first_input.len() as u32;
                first_input.push(v);
            }
            of_input.push(index[root]);
        }
        let points = first_input
            .iter()
            .map(|&i| mesh.points[i as usize])
            .collect();
        let face_indices = mesh
            .face_indices
            .iter()
            .map(|&v| of_input[v as usize])
            .collect();
        let welded = PolyMesh {
            points,
            face_counts: mesh.face_counts.clone(),
            face_indices,
        };
        Some((
            Weld {
                of_input,
                first_input,
            },
            welded,
        ))
    }

    /// Welded positions from per-input positions: each welded vertex takes the mean of its
    /// copies (which agree on a seam that earlier deformers kept closed).
    pub fn gather(&self, input: &[Vec3]) -> Vec<Vec3> {
        let mut sum = vec![Vec3::ZERO; self.first_input.len()];
        let mut count = vec![0u32; self.first_input.len()];
        for (p, &w) in input.iter().zip(&self.of_input) {
            sum[w as usize] += *p;
            count[w as usize] += 1;
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| *s / c.max(1) as f32)
            .collect()
    }

    /// Per-input positions from welded ones.
    pub fn scatter(&self, welded: &[Vec3], out: &mut [Vec3]) {
        for (o, &w) in out.iter_mut().zip(&self.of_input) {
            if let Some(p) = welded.get(w as usize) {
                *o = *p;
            }
        }
    }

    /// As [`Weld::scatter`], except that the copies of the welded vertices `keep` names take
    /// their own `incoming` positions: what the deformer leaves alone keeps each copy where it
    /// came in, not at the mean the weld solved with.
    pub(crate) fn scatter_keeping(
        &self,
        welded: &[Vec3],
        incoming: &[Vec3],
        keep: impl Fn(u32) -> bool,
        out: &mut [Vec3],
    ) {
        self.scatter(welded, out);
        for ((o, p), &w) in out.iter_mut().zip(incoming).zip(&self.of_input) {
            if keep(w) {
                *o = *p;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seam_is_welded_and_every_copy_follows() {
        // Two quads sharing an edge whose two vertices are duplicated (a UV seam).
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let mesh = PolyMesh::new(points, &[4, 4], &[0, 1, 2, 3, 4, 5, 6, 7]).unwrap();
        let (weld, welded) = Weld::new(&mesh).unwrap();
        assert_eq!(welded.points.len(), 6);
        assert_eq!(weld.of_input[4], weld.of_input[1]);
        assert_eq!(weld.of_input[7], weld.of_input[2]);
        assert_eq!(&welded.face_indices[4..], &[1, 4, 5, 2]);
        let moved: Vec<Vec3> = welded.points.iter().map(|p| *p * 2.0).collect();
        let mut out = vec![Vec3::ZERO; 8];
        weld.scatter(&moved, &mut out);
        assert_eq!(out[4], out[1]);
        assert_eq!(out[4], Vec3::new(2.0, 0.0, 0.0));
        let back = weld.gather(&out);
        assert_eq!(back, moved);
    }

    #[test]
    fn touching_surfaces_that_are_no_seam_stay_apart() {
        // A double-sided card: two triangles on the same three points, wound opposite ways.
        // Their edges coincide in opposite directions but the vertices are shared already; and
        // two quads meeting at one corner only share a position, no edge.
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(1.0, 2.0, 0.0),
        ];
        let corner = PolyMesh::new(points, &[4, 4], &[0, 1, 2, 3, 4, 5, 6, 7]).unwrap();
        assert!(Weld::new(&corner).is_none(), "a shared corner is no seam");
        // Two coincident edges both wound the same way (a fold, not a cut): no seam either.
        let points = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
        ];
        let same_way = PolyMesh::new(points, &[3, 3], &[0, 1, 2, 3, 4, 5]).unwrap();
        assert!(Weld::new(&same_way).is_none());
    }

    #[test]
    fn nothing_to_weld_is_none() {
        let mesh = PolyMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], &[3], &[0, 1, 2]).unwrap();
        assert!(Weld::new(&mesh).is_none());
    }
}
