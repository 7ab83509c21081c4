//! The one rule for polygon and vertex normals, shared by [`crate::Surface`] (tangent planes for
//! drawing and binding) and [`crate::PolyMesh::vertex_normals`] (normals written with deformed
//! points), so a mesh has the same normals wherever they are asked for.
//!
//! * A polygon has an area when its Newell vector area is finite and more than 1e-7 of its
//!   perimeter squared; its normal is then that area's direction.
//! * A polygon without area takes the direction of its neighbours' (vertex-sharing polygons')
//!   summed areas, else its first fan triangle that has a direction, else +Z.
//! * A vertex takes the area-weighted sum of its polygons' normals; where those cancel or none
//!   has an area, the mean of its polygons' normals, else +Z.

use glam::Vec3;

/// Vertex → polygon adjacency: the polygons using each vertex, in ascending order (a polygon that
/// uses a vertex twice is listed twice).
#[derive(Clone, Debug)]
pub(crate) struct VertexFaces {
    pub(crate) starts: Vec<usize>,
    pub(crate) faces: Vec<u32>,
}

impl VertexFaces {
    /// For `num_points` vertices and polygons `face_starts[f]..face_starts[f + 1]` of
    /// `face_indices` (every index below `num_points`).
    pub(crate) fn new(num_points: usize, face_starts: &[usize], face_indices: &[u32]) -> Self {
        let mut starts = vec![0usize; num_points + 1];
        for &v in face_indices {
            starts[v as usize + 1] += 1;
        }
        for v in 0..num_points {
            starts[v + 1] += starts[v];
        }
        let mut fill = starts.clone();
        let mut faces = vec![0u32; face_indices.len()];
        for f in 0..face_starts.len() - 1 {
            for &v in &face_indices[face_starts[f]..face_starts[f + 1]] {
                faces[fill[v as usize]] = f as u32;
                fill[v as usize] += 1;
            }
        }
        // Filled in ascending face order already; the sort only settles repeated vertices.
        for v in 0..num_points {
            faces[starts[v]..starts[v + 1]].sort_unstable();
        }
        VertexFaces { starts, faces }
    }

    pub(crate) fn of(&self, v: usize) -> &[u32] {
        &self.faces[self.starts[v]..self.starts[v + 1]]
    }
}

/// A polygon's vector area (Newell's method: exact for planar polygons, stable for slightly
/// warped ones) and its perimeter.
pub(crate) fn vector_area(points: &[Vec3], face: &[u32]) -> (Vec3, f32) {
    let mut area = Vec3::ZERO;
    let mut perimeter = 0.0f32;
    for k in 0..face.len() {
        let a = points[face[k] as usize];
        let b = points[face[(k + 1) % face.len()] as usize];
        area += a.cross(b);
        perimeter += a.distance(b);
    }
    (area * 0.5, perimeter)
}

/// Whether a polygon with vector-area length `area` and `perimeter` has an area of its own.
pub(crate) fn has_area(area: f32, perimeter: f32) -> bool {
    area.is_finite() && area > 1e-7 * perimeter * perimeter && area > 0.0
}

/// Whether a triangle's doubled vector area `cross` is too small, relative to its longest edge, to
/// give a direction.
pub(crate) fn is_degenerate(cross: Vec3, longest_edge: f32) -> bool {
    let len = cross.length();
    !len.is_finite() || len <= 1e-6 * longest_edge * longest_edge || len == 0.0
}

/// The unit normal of the fan triangle (`face[0]`, `face[k]`, `face[k + 1]`), if it has one.
pub(crate) fn fan_triangle_normal(points: &[Vec3], face: &[u32], k: usize) -> Option<Vec3> {
    let a = points[face[0] as usize];
    let (b, c) = (points[face[k] as usize], points[face[k + 1] as usize]);
    let cross = (b - a).cross(c - a);
    let edge = a.distance(b).max(b.distance(c)).max(c.distance(a));
    (!is_degenerate(cross, edge)).then(|| cross.normalize())
}

/// Polygon normals by the rule above; `face(f)` gives polygon `f`'s vertices.
pub(crate) fn face_normals<'a>(
    points: &[Vec3],
    face: impl Fn(usize) -> &'a [u32],
    vector_areas: &[Vec3],
    with_area: &[bool],
    adjacency: &VertexFaces,
) -> Vec<Vec3> {
    (0..vector_areas.len())
        .map(|f| {
            if with_area[f] {
                return vector_areas[f] / vector_areas[f].length();
            }
            let vs = face(f);
            let mut sum = Vec3::ZERO;
            for &v in vs {
                for &g in adjacency.of(v as usize) {
                    if with_area[g as usize] {
                        sum += vector_areas[g as usize];
                    }
                }
            }
            let n = sum.normalize_or_zero();
            if n != Vec3::ZERO {
                return n;
            }
            (1..vs.len() - 1)
                .find_map(|k| fan_triangle_normal(points, vs, k))
                .unwrap_or(Vec3::Z)
        })
        .collect()
}

/// Vertex normals by the rule above.
pub(crate) fn vertex_normals(
    adjacency: &VertexFaces,
    vector_areas: &[Vec3],
    with_area: &[bool],
    face_normals: &[Vec3],
) -> Vec<Vec3> {
    (0..adjacency.starts.len() - 1)
        .map(|v| {
            let fs = adjacency.of(v);
            let weighted: Vec3 = fs
                .iter()
                .filter(|&&f| with_area[f as usize])
                .map(|&f| vector_areas[f as usize])
                .sum();
            let n = weighted.normalize_or_zero();
            if n != Vec3::ZERO {
                return n;
            }
            let mean: Vec3 = fs.iter().map(|&f| face_normals[f as usize]).sum();
            let n = mean.normalize_or_zero();
            if n == Vec3::ZERO {
                Vec3::Z
            } else {
                n
            }
        })
        .collect()
}
