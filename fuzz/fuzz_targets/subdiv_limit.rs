//! The limit surface of arbitrary subdivision meshes (`subdiv_input.rs`): `LimitSurface::new`,
//! then closest points (some queries NaN or infinite), evaluation at arbitrary (face, u, v) (some
//! outside the patch, NaN, or on a patch that does not exist) and the authoring surface's
//! polished closest points. Every call returns an error or a sound answer: no abort inside
//! OpenSubdiv, no panic.
#![no_main]
use curvenet_subdiv::{LimitOptions, LimitSurface, Scheme};
use glam::Vec3;
use libfuzzer_sys::fuzz_target;

#[path = "subdiv_input.rs"]
mod subdiv_input;
use subdiv_input::{subdiv_mesh, Bytes};

/// A query coordinate: mostly around the cage, sometimes NaN or infinite.
fn query(b: &mut Bytes<'_>) -> f32 {
    match b.u8() {
        255 => f32::NAN,
        254 => f32::INFINITY,
        v => (v as i8) as f32 / 10.0,
    }
}

/// A patch parameter: mostly in [0, 1], sometimes a little outside, or NaN.
fn param(b: &mut Bytes<'_>) -> f32 {
    match b.u8() {
        255 => f32::NAN,
        v => v as f32 / 200.0 - 0.1,
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let tessellation = b.below(6) as u32;
    let input = subdiv_mesh(&mut b);
    let m = &input.mesh;
    let Ok(limit) = LimitSurface::new(m, &LimitOptions { tessellation }) else {
        return;
    };
    assert_ne!(
        m.scheme,
        Scheme::None,
        "a `none` mesh has no limit surface to build"
    );
    let np = limit.num_patches();
    let triangles = m.scheme == Scheme::Loop;
    let in_domain = |u: f32, v: f32| {
        u >= 0.0
            && v >= 0.0
            && if triangles {
                u + v <= 1.0
            } else {
                u <= 1.0 && v <= 1.0
            }
    };
    for _ in 0..4 {
        let p = Vec3::new(query(&mut b), query(&mut b), query(&mut b));
        if let Ok(at) = limit.closest(p) {
            assert!(p.is_finite(), "a closest point to a non-finite query");
            // Near f32's limit sums of control points may overflow; otherwise all is finite.
            if !input.huge {
                assert!(at.position.is_finite() && at.normal.is_finite());
                assert!(at.distance.is_finite() && at.distance >= 0.0);
            }
            assert!(at.patch_face < np);
            assert!(at.cage_face < m.mesh.face_counts.len());
            let [u, v] = at.uv;
            let e = 1e-5;
            assert!(
                u >= -e && v >= -e && u <= 1.0 + e && v <= 1.0 + e,
                "uv {u} {v}"
            );
            assert!(
                !triangles || u + v <= 1.0 + e,
                "uv {u} {v} past the triangle"
            );
        }
        if let Ok(s) = limit.surface().closest(p) {
            assert!(input.huge || s.position.is_finite());
        }
    }
    for _ in 0..4 {
        let face = match b.u8() {
            255 => usize::MAX,
            f => f as usize % (np + 2),
        };
        let (u, v) = (param(&mut b), param(&mut b));
        let answer = limit.evaluate(face, u, v);
        if face >= np || !in_domain(u, v) {
            assert!(
                answer.is_err(),
                "evaluated outside the patches: {face} {u} {v}"
            );
        }
        if let Ok((position, normal)) = answer {
            assert!(input.huge || (position.is_finite() && normal.is_finite()));
        }
    }
});
