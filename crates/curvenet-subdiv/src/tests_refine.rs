//! [`Refinement`]: primvars, per-face data and skinning influences follow the points.

use super::*;
use curvenet_model::Influences;
use curvenet_testkit as testkit;

fn cube(n: u32) -> SubdivMesh {
    SubdivMesh {
        mesh: testkit::cube(n),
        ..SubdivMesh::default()
    }
}

fn flat(points: &[Vec3]) -> Vec<f32> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

#[test]
fn vertex_data_refines_like_the_points() {
    let m = cube(2);
    for level in 0..=3 {
        let r = Refinement::new(&m, level).unwrap();
        let (plain, _) = refine_uniform(&m, level).unwrap();
        assert_eq!(r.mesh, plain);
        let again = r.vertex_data(3, flat(&m.mesh.points), false).unwrap();
        assert_eq!(again, flat(&r.mesh.mesh.points));
        // A constant field stays constant under the scheme's (affine) weights.
        let ones = r
            .vertex_data(1, vec![2.5; m.mesh.points.len()], false)
            .unwrap();
        assert!(ones.iter().all(|&v| (v - 2.5).abs() < 1e-5));
    }
}

/// OpenSubdiv's C shim refines tuples of 1 to 4 floats and aborts the process on any other
/// length: wider data (16 influence channels, as CesiumMan's skin has) is refined in groups and
/// equals each channel refined alone, at every level, both ways.
#[test]
fn data_wider_than_four_floats_refines_channel_by_channel() {
    let m = cube(2);
    let n = m.mesh.points.len();
    for width in [5usize, 7, 16] {
        let data: Vec<f32> = (0..n * width)
            .map(|i| ((i * 37) % 101) as f32 * 0.01)
            .collect();
        for level in 1..=2 {
            let r = Refinement::new(&m, level).unwrap();
            for varying in [false, true] {
                let wide = r.vertex_data(width, data.clone(), varying).unwrap();
                let refined_n = r.mesh.mesh.points.len();
                assert_eq!(wide.len(), refined_n * width);
                for c in 0..width {
                    let channel: Vec<f32> = (0..n).map(|v| data[v * width + c]).collect();
                    let alone = r.vertex_data(1, channel, varying).unwrap();
                    for v in 0..refined_n {
                        assert_eq!(wide[v * width + c], alone[v], "width {width}, channel {c}");
                    }
                }
            }
        }
    }
    // A buffer of the wrong length is refused, not read past its end.
    let r = Refinement::new(&m, 1).unwrap();
    assert!(r.vertex_data(3, vec![0.0; 5], false).is_err());
}

#[test]
fn varying_data_is_linear() {
    let m = cube(1);
    let r = Refinement::new(&m, 1).unwrap();
    let lin = r.vertex_data(3, flat(&m.mesh.points), true).unwrap();
    let smooth = r.vertex_data(3, flat(&m.mesh.points), false).unwrap();
    // Linear weights put the refined cage's points on the cube's faces; the scheme's pull the
    // corners inwards.
    let on_cube = |v: &[f32]| {
        v.chunks(3)
            .all(|p| p.iter().any(|c| (c.abs() - 1.0).abs() < 1e-6))
    };
    assert!(on_cube(&lin));
    assert!(!on_cube(&smooth));
    // Each face's centre (the refined vertex OpenSubdiv numbers first) is its corners' mean.
    for f in 0..6 {
        let corners = &m.mesh.face_indices[f * 4..f * 4 + 4];
        let mean = corners
            .iter()
            .map(|&i| m.mesh.points[i as usize])
            .sum::<Vec3>()
            / 4.0;
        let got = Vec3::from_slice(&lin[f * 3..f * 3 + 3]);
        assert!(got.distance(mean) < 1e-6, "face {f}: {got} vs {mean}");
    }
}

#[test]
fn face_data_follows_the_cage_face() {
    let m = cube(1);
    let r = Refinement::new(&m, 2).unwrap();
    let ids: Vec<u32> = (0..6).flat_map(|f| [f * 10, f * 10 + 1]).collect();
    let out = r.face_data(2, &ids).unwrap();
    assert_eq!(out.len(), 2 * r.mesh.mesh.num_faces());
    for (f, pair) in out.chunks(2).enumerate() {
        assert_eq!(pair, [r.cage_faces[f] * 10, r.cage_faces[f] * 10 + 1]);
    }
    assert!(matches!(
        r.face_data(2, &ids[..10]),
        Err(SubdivError::DataLength { .. })
    ));
}

/// Two joints blended along x: refined points keep two influences that sum to one, and the
/// second joint's weight is that weight refined as a primvar.
#[test]
fn influences_refine_as_weights_and_keep_their_layout() {
    let m = cube(3);
    let t: Vec<f32> = m.mesh.points.iter().map(|p| (p.x + 1.0) / 2.0).collect();
    let indices: Vec<u32> = t.iter().flat_map(|_| [1, 4]).collect();
    let weights: Vec<f32> = t.iter().flat_map(|&t| [1.0 - t, t]).collect();
    let r = Refinement::new(&m, 2).unwrap();
    let inf = r
        .influences(&Influences::from_packed(indices, weights, 2))
        .unwrap();
    let n = r.mesh.mesh.points.len();
    let (out_i, out_w) = inf.influences.arrays();
    assert_eq!(
        (out_i.len(), out_w.len(), inf.influences.per_point()),
        (2 * n, 2 * n, 2)
    );
    assert_eq!(inf.max_dropped_weight, 0.0);
    let t_refined = r.vertex_data(1, t, false).unwrap();
    for (p, (js, ws)) in out_i.chunks_exact(2).zip(out_w.chunks_exact(2)).enumerate() {
        assert!((ws[0] + ws[1] - 1.0).abs() < 1e-5);
        assert!(ws[0] >= ws[1], "largest first");
        let w4: f32 = js
            .iter()
            .zip(ws)
            .filter(|(&j, _)| j == 4)
            .map(|(_, &w)| w)
            .sum();
        assert!((w4 - t_refined[p]).abs() < 1e-5, "point {p}");
    }
}

/// Rigid parts (one joint per point) meet at a seam: refined points near it blend several joints
/// and keep the heaviest, renormalised, and the report says how much was cut (at most half, at
/// an edge point between two parts).
#[test]
fn influences_cut_to_the_heaviest_joints() {
    let m = cube(4);
    let indices: Vec<u32> = m
        .mesh
        .points
        .iter()
        .map(|p| {
            if p.x < -0.3 {
                0
            } else if p.x < 0.3 {
                1
            } else {
                2
            }
        })
        .collect();
    let weights = vec![1.0; indices.len()];
    let r = Refinement::new(&m, 1).unwrap();
    let cage = Influences::from_packed(indices.clone(), weights.clone(), 1);
    let inf = r.influences(&cage).unwrap();
    assert!(inf.max_dropped_weight > 0.0 && inf.max_dropped_weight <= 0.5 + 1e-6);
    let (out_i, out_w) = inf.influences.arrays();
    assert!(out_w.iter().all(|&w| (w - 1.0).abs() < 1e-5));
    // Far from a seam a refined point keeps the joint of the cage points around it.
    for (p, &j) in r.mesh.mesh.points.iter().zip(out_i) {
        if p.x < -0.8 {
            assert_eq!(j, 0);
        } else if p.x > 0.8 {
            assert_eq!(j, 2);
        }
    }
    let short = Influences::from_packed(indices[1..].to_vec(), weights[1..].to_vec(), 1);
    assert!(matches!(
        r.influences(&short),
        Err(SubdivError::DataLength { .. })
    ));
    // Rigid influences follow no point: they come back unchanged.
    let rigid = Influences::new(&[2], &[1.0], 1, true, m.mesh.points.len(), None, 3).unwrap();
    let same = r.influences(&rigid).unwrap();
    assert_eq!((same.influences, same.max_dropped_weight), (rigid, 0.0));
}
