//! Welding vertices that share a position before the deformer sees the mesh.
//!
//! Meshes exported for real-time use (glTF, hence many USD assets) split vertices along UV and
//! normal seams: the surface is closed, but its topology has a boundary along every seam, and a
//! curve drawn across a seam would "run off the mesh". The deformer binds and solves on the
//! welded mesh — one vertex per distinct position — and every copy of a welded vertex takes its
//! result, so seams stay closed as they were.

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

impl Weld {
    /// Welds exactly coincident vertices of `mesh` (bitwise equal positions: seams repeat the
    /// same value) and returns the welded mesh, or `None` when nothing coincides.
    pub fn new(mesh: &PolyMesh) -> Option<(Weld, PolyMesh)> {
        let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.points.len());
        let mut of_input = Vec::with_capacity(mesh.points.len());
        let mut first_input = Vec::new();
        for (i, p) in mesh.points.iter().enumerate() {
            // +0.0 and -0.0 are one position.
            let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits);
            let w = *index.entry(key).or_insert_with(|| {
                first_input.push(i as u32);
                (first_input.len() - 1) as u32
            });
            of_input.push(w);
        }
        if first_input.len() == mesh.points.len() {
            return None;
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
    fn nothing_to_weld_is_none() {
        let mesh = PolyMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], &[3], &[0, 1, 2]).unwrap();
        assert!(Weld::new(&mesh).is_none());
    }
}
