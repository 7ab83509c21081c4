//! A bake's bytes do not depend on how many threads it had: the profile deformer's solve splits
//! its factor between two threads where it can, and must give the bits one thread gives.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_eval::bake::{bake, Sampling};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

fn arm() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/arm/shot.usda")
}

/// Bakes the arm (a profile curvenet layered on skinning) on a rayon pool of `threads`.
fn bake_on(threads: usize, out: &Path) -> Vec<u8> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        bake(&arm(), out, Sampling::frames(1.0, 24.0), |_, _| {
            ControlFlow::Continue(())
        })
    })
    .unwrap();
    std::fs::read(out).unwrap()
}

#[test]
fn one_thread_and_two_bake_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let one = bake_on(1, &dir.path().join("one.usdc"));
    let two = bake_on(2, &dir.path().join("two.usdc"));
    assert!(one.len() > 1000, "a bake of 24 frames: {} bytes", one.len());
    assert!(
        one == two,
        "the bakes differ ({} and {} bytes)",
        one.len(),
        two.len()
    );
}
