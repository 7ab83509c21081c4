//! How far the profile deformer reaches (`curvenet:profile:dropoffDistance`).
//!
//! The method itself has no reach: the harmonic step spreads the curves' gradients over the whole
//! mesh component they touch, so a curvenet on one arm turns the whole body a little wherever its
//! posed curves disagree with the surface they come in on. A rig that profiles one region asks
//! for a radius instead. Vertices farther than it from every rest sample (samples are a fifth of
//! an edge apart, so that is the distance to the curves within that) are *pinned*: each
//! becomes a constraint of its own, with the identity gradient and the incoming position, so both
//! solves treat it as a boundary value and the deformation fades to it inside the radius. K is
//! built with the pins in place, once, like every other constraint.

use crate::solve::{CornerSource, CutMesh};
use glam::{DVec3, I64Vec3, Vec3};
use std::collections::HashMap;

/// The vertices of `points` farther than `radius` from every point of `samples`, ascending.
pub(crate) fn beyond(points: &[Vec3], samples: &[DVec3], radius: f64) -> Vec<u32> {
    if !(radius > 0.0 && radius.is_finite()) || samples.is_empty() {
        return Vec::new();
    }
    // A hash grid of cell `radius`: a vertex's near samples are in its cell's 27-neighbourhood.
    // Cells are i64 and clamped, so a tiny radius on a large mesh cannot overflow them.
    const LIMIT: f64 = 1e15;
    let cell = |p: DVec3| {
        (p / radius)
            .floor()
            .clamp(DVec3::splat(-LIMIT), DVec3::splat(LIMIT))
            .as_i64vec3()
    };
    let mut grid: HashMap<I64Vec3, Vec<DVec3>> = HashMap::new();
    for s in samples {
        grid.entry(cell(*s)).or_default().push(*s);
    }
    let r2 = radius * radius;
    let near = |p: DVec3| {
        let c = cell(p);
        (-1..=1).any(|x| {
            (-1..=1).any(|y| {
                (-1..=1).any(|z| {
                    grid.get(&(c + I64Vec3::new(x, y, z)))
                        .is_some_and(|ss| ss.iter().any(|s| s.distance_squared(p) <= r2))
                })
            })
        })
    };
    (0..points.len() as u32)
        .filter(|&v| !near(points[v as usize].as_dvec3()))
        .collect()
}

/// Turns every corner of the vertices `pins` into a corner of a new constraint (numbered after
/// the existing ones, in `pins` order) standing on that vertex. Vertices the curvenet already
/// stands on are left alone; returns the vertices pinned.
pub(crate) fn pin(cut: &mut CutMesh, pins: &[u32]) -> Vec<u32> {
    // The cut is the crate's own, validated, and the pins are vertices of its mesh.
    let mut on_curve = vec![false; cut.vertex_rest.len()];
    for c in &cut.corners {
        if let (CornerSource::Constraint { .. }, Some(v)) = (c.source, c.on_vertex) {
            on_curve[v as usize] = true;
        }
    }
    let pins: Vec<u32> = pins
        .iter()
        .copied()
        .filter(|&v| !on_curve[v as usize])
        .collect();
    let mut number = vec![u32::MAX; cut.vertex_rest.len()];
    for (j, &v) in pins.iter().enumerate() {
        number[v as usize] = (cut.num_constraints + j) as u32;
    }
    for c in &mut cut.corners {
        if let CornerSource::Vertex(v) = c.source {
            let k = number[v as usize];
            if k != u32::MAX {
                c.source = CornerSource::sample(k);
                c.on_vertex = Some(v);
            }
        }
    }
    cut.num_constraints += pins.len();
    pins
}

/// The targets of the pinned vertices `pins` on a mesh with vertex positions `points`: where
/// they stand there.
pub(crate) fn pin_targets(pins: &[u32], points: &[Vec3]) -> Vec<DVec3> {
    pins.iter()
        .map(|&v| points[v as usize].as_dvec3())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beyond_keeps_exactly_the_far_vertices() {
        let points: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.5, 0.0, 0.0))
            .collect();
        let samples = [DVec3::new(0.0, 0.3, 0.0), DVec3::new(1.0, 0.3, 0.0)];
        // Within 1.0 of a sample: x = 0, 0.5, 1.0, 1.5 (distances ≤ √(0.25 + 0.09) < 1).
        assert_eq!(beyond(&points, &samples, 1.0), vec![4, 5, 6, 7, 8, 9]);
        assert!(
            beyond(&points, &samples, 0.0).is_empty(),
            "0 means no reach limit"
        );
        assert!(beyond(&points, &[], 1.0).is_empty());
        // A radius tiny for the mesh's scale: grid cells far past i32, no overflow.
        let far = [Vec3::splat(1e6), Vec3::splat(-1e6)];
        assert_eq!(beyond(&far, &[DVec3::ZERO], 1e-12), vec![0, 1]);
    }

    #[test]
    fn pinned_vertices_become_constraints_everywhere_they_appear() {
        let mut cut = CutMesh::new(vec![DVec3::ZERO; 4], 2);
        use crate::solve::Corner;
        cut.push_face([
            Corner::vertex(0, DVec3::ZERO),
            Corner::vertex(1, DVec3::X),
            Corner::sample(0, DVec3::Y).on_vertex(2),
        ]);
        cut.push_face([
            Corner::vertex(1, DVec3::X),
            Corner::vertex(3, DVec3::ONE),
            Corner::sample(1, DVec3::Y).on_vertex(2),
        ]);
        // Vertex 2 carries the curve already: not pinned.
        let pinned = pin(&mut cut, &[1, 2]);
        assert_eq!(pinned, vec![1]);
        assert_eq!(cut.num_constraints, 3);
        let of_1: Vec<_> = cut
            .corners
            .iter()
            .filter(|c| c.on_vertex == Some(1))
            .collect();
        assert_eq!(of_1.len(), 2);
        assert!(of_1.iter().all(|c| c.source == CornerSource::sample(2)));
        assert!(!cut
            .corners
            .iter()
            .any(|c| c.source == CornerSource::Vertex(1)));
    }
}
