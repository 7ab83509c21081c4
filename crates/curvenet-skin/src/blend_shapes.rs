//! Blend shapes with UsdSkel's arithmetic (`UsdSkelBlendShapeQuery::ComputeSubShapeWeights`,
//! `UsdSkelApplyBlendShape`): weighted offsets added to a prim's rest points and normals, before
//! skinning.

use crate::CHUNK;
use curvenet_model::{BlendShape, BlendShapes};
use glam::Vec3;
use rayon::prelude::*;

/// UsdSkel's tolerance for weights: a sub-shape weight this close to 0 adds nothing, and sub-shapes
/// this close in weight are not interpolated between.
const EPS: f32 = 1e-6;

/// Which of a blend shape's offsets a sub-shape weight scales.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubShape {
    /// The shape's own `offsets` (reached at weight 1).
    Primary,
    /// `inbetweens[i]`.
    Inbetween(usize),
}

/// What weight `w` of `shape` comes to, sub-shape by sub-shape. Without inbetweens the primary
/// shape takes `w` as it is (negative, or past 1, extrapolating). With them, the weight falls
/// between two neighbours among the rest shape (weight 0), the primary (1) and the inbetweens,
/// and is split between the two linearly; outside them it extrapolates from the nearest two.
pub fn sub_shape_weights(shape: &BlendShape, w: f32) -> Vec<(SubShape, f32)> {
    if shape.inbetweens.is_empty() {
        return vec![(SubShape::Primary, w)];
    }
    // In weight order; equal weights keep UsdSkel's listing order (primary, rest, inbetweens).
    let mut subs: Vec<(f32, Option<SubShape>)> = vec![(1.0, Some(SubShape::Primary)), (0.0, None)];
    subs.extend(
        (shape.inbetweens.iter().enumerate())
            .map(|(i, b)| (b.weight, Some(SubShape::Inbetween(i)))),
    );
    subs.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
    let above = subs.partition_point(|s| s.0 <= w);
    let (lo, hi) = match above {
        0 => (0, 1),
        n if n == subs.len() => (n - 2, n - 1),
        n => (n - 1, n),
    };
    let ((lo_w, lo_shape), (hi_w, hi_shape)) = (subs[lo], subs[hi]);
    let span = hi_w - lo_w;
    let mut out = Vec::with_capacity(2);
    if span > EPS {
        let alpha = (w - lo_w) / span;
        let near = |x: f64| (f64::from(alpha) - x).abs() < f64::from(EPS);
        if let Some(s) = lo_shape.filter(|_| !near(1.0)) {
            out.push((s, (1.0 - f64::from(alpha)) as f32));
        }
        if let Some(s) = hi_shape.filter(|_| !near(0.0)) {
            out.push((s, alpha));
        }
    }
    out
}

/// Adds each shape at its weight (`weights` in `shapes.names` order) to `points`, and its
/// normal offsets to `normals`, which are then renormalised, as UsdSkel deforms a prim before
/// skinning it. Normals are left as they are when no shape has normal offsets.
pub fn apply(
    shapes: &BlendShapes,
    weights: &[f32],
    points: &mut [Vec3],
    normals: Option<&mut [Vec3]>,
) {
    let has_normal_offsets = shapes.shapes.iter().any(|s| {
        !s.normal_offsets.is_empty() || s.inbetweens.iter().any(|b| !b.normal_offsets.is_empty())
    });
    let mut normals = normals.filter(|_| has_normal_offsets);
    for (shape, &w) in shapes.shapes.iter().zip(weights) {
        let indices = shape.point_indices.as_deref();
        for (sub, sw) in sub_shape_weights(shape, w) {
            let (offsets, normal_offsets) = match sub {
                SubShape::Primary => (&shape.offsets, &shape.normal_offsets),
                SubShape::Inbetween(i) => {
                    let b = &shape.inbetweens[i];
                    (&b.offsets, &b.normal_offsets)
                }
            };
            add(points, offsets, indices, sw);
            if let Some(n) = normals.as_deref_mut() {
                add(n, normal_offsets, indices, sw);
            }
        }
    }
    if let Some(n) = normals {
        n.par_iter_mut().for_each(|v| *v /= v.length().max(1e-10));
    }
}

/// `values += weight · offsets`, through `indices` for a sparse shape. A weight within UsdSkel's
/// tolerance of 0, or unauthored offsets, add nothing.
fn add(values: &mut [Vec3], offsets: &[Vec3], indices: Option<&[u32]>, weight: f32) {
    if offsets.is_empty() || weight.abs() < EPS {
        return;
    }
    match indices {
        Some(indices) => {
            for (&i, &o) in indices.iter().zip(offsets) {
                if let Some(v) = values.get_mut(i as usize) {
                    *v += o * weight;
                }
            }
        }
        None => values
            .par_chunks_mut(CHUNK)
            .zip(offsets.par_chunks(CHUNK))
            .for_each(|(v, o)| {
                for (v, &o) in v.iter_mut().zip(o) {
                    *v += o * weight;
                }
            }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvenet_model::Inbetween;

    /// A one-point shape: primary +x, inbetweens at the given weights, inbetween i moving by
    /// (0, i + 1, 0).
    fn shape(inbetween_weights: &[f32]) -> BlendShape {
        BlendShape {
            path: "/S".into(),
            offsets: vec![Vec3::X],
            inbetweens: inbetween_weights
                .iter()
                .enumerate()
                .map(|(i, &weight)| Inbetween {
                    name: format!("inbetweens:b{i}"),
                    weight,
                    offsets: vec![Vec3::new(0.0, i as f32 + 1.0, 0.0)],
                    normal_offsets: vec![],
                })
                .collect(),
            ..Default::default()
        }
    }

    #[test]
    fn without_inbetweens_the_weight_passes_through() {
        for w in [-1.5, 0.0, 0.3, 1.0, 2.5] {
            assert_eq!(
                sub_shape_weights(&shape(&[]), w),
                vec![(SubShape::Primary, w)]
            );
        }
    }

    #[test]
    fn inbetweens_split_the_weight_between_neighbours_and_extrapolate_outside() {
        use SubShape::{Inbetween as In, Primary};
        // Sorted: in0 at -0.5, rest at 0, in1 at 0.5, primary at 1, in2 at 1.5.
        let s = shape(&[-0.5, 0.5, 1.5]);
        let cases: &[(f32, &[(SubShape, f32)])] = &[
            (-2.0, &[(In(0), 4.0)]),
            (-0.5, &[(In(0), 1.0)]),
            (-0.25, &[(In(0), 0.5)]),
            (0.0, &[]),
            (0.25, &[(In(1), 0.5)]),
            (0.5, &[(In(1), 1.0)]),
            (0.75, &[(In(1), 0.5), (Primary, 0.5)]),
            (1.0, &[(Primary, 1.0)]),
            (1.25, &[(Primary, 0.5), (In(2), 0.5)]),
            (3.0, &[(Primary, -3.0), (In(2), 4.0)]),
        ];
        for (w, want) in cases {
            let got = sub_shape_weights(&s, *w);
            assert_eq!(got.len(), want.len(), "weight {w}: {got:?}");
            for ((gs, gw), (ws, ww)) in got.iter().zip(*want) {
                assert_eq!(gs, ws, "weight {w}");
                assert!((gw - ww).abs() < 1e-6, "weight {w}: {gw} != {ww}");
            }
        }
    }

    #[test]
    fn sparse_and_dense_shapes_add_their_weighted_offsets() {
        let mut dense = shape(&[]);
        dense.offsets = vec![Vec3::X, Vec3::Y, Vec3::Z];
        let sparse = BlendShape {
            path: "/T".into(),
            offsets: vec![Vec3::splat(2.0)],
            point_indices: Some(vec![2]),
            ..Default::default()
        };
        let shapes = BlendShapes {
            skeleton: 0,
            names: vec!["a".into(), "b".into()],
            shapes: vec![dense, sparse],
        };
        let mut points = vec![Vec3::ZERO; 3];
        apply(&shapes, &[0.5, -1.0], &mut points, None);
        assert_eq!(
            points,
            vec![
                Vec3::new(0.5, 0.0, 0.0),
                Vec3::new(0.0, 0.5, 0.0),
                Vec3::new(-2.0, -2.0, -1.5)
            ]
        );
        // A weight within tolerance of 0 adds nothing at all.
        let mut again = points.clone();
        apply(&shapes, &[1e-7, 0.0], &mut again, None);
        assert_eq!(again, points);
    }

    #[test]
    fn normal_offsets_apply_then_normals_are_renormalised() {
        let s = BlendShape {
            path: "/S".into(),
            normal_offsets: vec![Vec3::new(0.0, 2.0, 0.0)],
            ..Default::default()
        };
        let shapes = BlendShapes {
            skeleton: 0,
            names: vec!["s".into()],
            shapes: vec![s],
        };
        let mut points = vec![Vec3::ONE];
        let mut normals = vec![Vec3::new(2.0, 0.0, 0.0)];
        apply(&shapes, &[1.0], &mut points, Some(&mut normals));
        assert_eq!(points, vec![Vec3::ONE], "no point offsets");
        assert!(normals[0].abs_diff_eq(Vec3::new(1.0, 1.0, 0.0).normalize(), 1e-6));
        // Shapes without normal offsets leave normals exactly as given.
        let mut plain = shapes.clone();
        plain.shapes[0].normal_offsets.clear();
        let mut n = vec![Vec3::new(2.0, 0.0, 0.0)];
        apply(&plain, &[1.0], &mut points, Some(&mut n));
        assert_eq!(n, vec![Vec3::new(2.0, 0.0, 0.0)]);
    }
}
