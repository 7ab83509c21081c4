//! Closed cages.

use curvenet_geom::PolyMesh;
use glam::Vec3;
use std::collections::HashMap;

/// The cube `[-1, 1]³` with each face split into `n × n` quads, outward winding (USD's
/// right-handed default). `cube(1)` is the 8-point, 6-quad cage; `cube(41)` has 10 086 faces.
pub fn cube(n: u32) -> PolyMesh {
    let n = n.max(1);
    let mut points: Vec<Vec3> = Vec::new();
    let mut index = HashMap::new();
    let mut face_counts = Vec::new();
    let mut face_indices = Vec::new();
    // Each face: an origin corner and two edge directions whose cross product points out.
    let faces = [
        (Vec3::new(1.0, -1.0, -1.0), Vec3::Y, Vec3::Z),
        (Vec3::new(-1.0, -1.0, -1.0), Vec3::Z, Vec3::Y),
        (Vec3::new(-1.0, 1.0, -1.0), Vec3::Z, Vec3::X),
        (Vec3::new(-1.0, -1.0, -1.0), Vec3::X, Vec3::Z),
        (Vec3::new(-1.0, -1.0, 1.0), Vec3::X, Vec3::Y),
        (Vec3::new(-1.0, -1.0, -1.0), Vec3::Y, Vec3::X),
    ];
    let step = 2.0 / n as f32;
    for (origin, du, dv) in faces {
        let mut id = |i: u32, j: u32, points: &mut Vec<Vec3>| -> u32 {
            let p = origin + du * (i as f32 * step) + dv * (j as f32 * step);
            // Shared edges and corners are one point: key on the lattice coordinates.
            let key = ((p + Vec3::ONE) / step).round().as_ivec3().to_array();
            *index.entry(key).or_insert_with(|| {
                points.push(p);
                points.len() as u32 - 1
            })
        };
        for j in 0..n {
            for i in 0..n {
                let q = [
                    id(i, j, &mut points),
                    id(i + 1, j, &mut points),
                    id(i + 1, j + 1, &mut points),
                    id(i, j + 1, &mut points),
                ];
                face_counts.push(4);
                face_indices.extend(q);
            }
        }
    }
    PolyMesh {
        points,
        face_counts,
        face_indices,
    }
}

/// The regular octahedron with vertices `±r` on the axes: eight triangles, outward winding.
pub fn octahedron(r: f32) -> PolyMesh {
    let points = vec![
        Vec3::X * r,
        Vec3::Y * r,
        -Vec3::X * r,
        -Vec3::Y * r,
        Vec3::Z * r,
        -Vec3::Z * r,
    ];
    let face_indices = vec![
        0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 1, 0, 5, 2, 1, 5, 3, 2, 5, 0, 3, 5,
    ];
    PolyMesh {
        points,
        face_counts: vec![3; 8],
        face_indices,
    }
}
