//! Uniform refinement of arbitrary subdivision meshes (`subdiv_input.rs`) to levels 0..3, then
//! per-vertex data of arbitrary widths (OpenSubdiv's shim takes 1..4 floats and aborts on more),
//! per-face data and skinning influences carried through it. Every call returns an error or a
//! well-formed answer: no abort inside OpenSubdiv, no panic.
#![no_main]
use curvenet_model::Influences;
use curvenet_subdiv::{refined_face_count, Refinement, Scheme};
use libfuzzer_sys::fuzz_target;

#[path = "subdiv_input.rs"]
mod subdiv_input;
use subdiv_input::{subdiv_mesh, Bytes};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let level = b.below(4) as u32;
    let input = subdiv_mesh(&mut b);
    let m = &input.mesh;
    let Ok(r) = Refinement::new(m, level) else {
        return;
    };

    // The refined mesh is well-formed, and has the faces its cage predicts.
    let refined = &r.mesh.mesh;
    let n = refined.points.len();
    let total: usize = refined.face_counts.iter().map(|&c| c as usize).sum();
    assert_eq!(total, refined.face_indices.len());
    assert!(refined.face_indices.iter().all(|&i| (i as usize) < n));
    assert!(refined.face_counts.iter().all(|&c| c >= 3));
    assert_eq!(
        refined.face_counts.len(),
        refined_face_count(&m.mesh, m.scheme, level)
    );
    if m.scheme == Scheme::Loop {
        assert!(refined.face_counts.iter().all(|&c| c == 3));
    }
    assert_eq!(r.cage_faces.len(), refined.face_counts.len());
    let cage_faces = m.mesh.face_counts.len();
    assert!(r.cage_faces.iter().all(|&f| (f as usize) < cage_faces));
    // The schemes' weights are convex: moderate finite points refine to finite points.
    if !input.huge {
        assert!(
            refined.points.iter().all(|p| p.is_finite()),
            "non-finite refined point"
        );
    }
    let cage_points = m.mesh.points.len();
    // Refined tags are OpenSubdiv's sharp edges and vertices (level 0 keeps the input's).
    if level > 0 {
        for tag in &r.mesh.tags.creases {
            assert!(tag.vertices.iter().all(|&v| (v as usize) < n));
            assert!(tag.sharpness > 0.0);
        }
        assert!(r
            .mesh
            .tags
            .corners
            .iter()
            .all(|c| (c.vertex as usize) < n && c.sharpness > 0.0));
    }

    // Per-vertex data of any width, sometimes of the wrong length.
    for _ in 0..3 {
        let width = match b.u8() {
            255 => 1 << 63, // wraps `width * points` to 0 for an even point count
            w => w as usize % 20,
        };
        let varying = b.u8() % 2 == 1;
        let len = match b.u8() % 8 {
            0 => (width.wrapping_mul(cage_points)).saturating_sub(1),
            _ => width.wrapping_mul(cage_points),
        };
        if len > 1 << 16 {
            // Only the huge width gets here (an odd point count): the call must refuse it.
            assert!(r.vertex_data(width, Vec::new(), varying).is_err());
            continue;
        }
        let values: Vec<f32> = (0..len)
            .map(|i| ((i * 7 + b.u8() as usize) % 13) as f32 - 6.0)
            .collect();
        let matches = width.checked_mul(cage_points) == Some(len);
        match r.vertex_data(width, values, varying) {
            Ok(out) => {
                assert!(matches, "data of the wrong length was accepted");
                assert_eq!(out.len(), width * n);
                if width > 0 {
                    assert!(out.iter().all(|v| v.is_finite()));
                }
            }
            Err(e) => assert!(!matches, "data of the right length refused: {e}"),
        }
    }

    // Per-face data follows the cage face.
    let per_face: Vec<u32> = (0..cage_faces as u32).collect();
    let faces = r.face_data(1, &per_face).expect("one value per cage face");
    assert_eq!(faces, r.cage_faces);

    // Skinning influences: 1..4 per point over up to 40 joints.
    let per_point = b.below(4) + 1;
    let joints = 40;
    let indices: Vec<i32> = (0..per_point * cage_points)
        .map(|_| b.below(joints) as i32)
        .collect();
    let weights: Vec<f32> = (0..per_point * cage_points)
        .map(|_| b.u8() as f32 / 255.0)
        .collect();
    if let Ok(inf) = Influences::new(
        &indices,
        &weights,
        per_point as i64,
        false,
        cage_points,
        None,
        joints,
    ) {
        let out = r
            .influences(&inf)
            .expect("influences laid out for the cage");
        assert_eq!(out.influences.per_point(), per_point);
        assert_eq!(out.influences.arrays().0.len(), per_point * n);
        assert!(out.max_dropped_weight.is_finite());
    }
});
