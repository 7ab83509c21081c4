//! Fixtures for the curvenet crates' tests, examples and benchmarks: one home for the meshes and
//! random numbers they all need, so that a fix or a new option reaches every test at once.
//!
//! * [`Grid`]: a square grid of quads, triangles or mixed polygons, with a height function;
//! * [`Tube`]: an open (or capped) tube about the y or z axis, in `f32` or `f64`;
//! * [`cube`] and [`octahedron`]: closed cages for subdivision and exact-surface tests;
//! * [`Rng`]: deterministic pseudo-random numbers (xorshift64*), no dependency;
//! * [`example_copy`]: a temporary copy of one of the project's example stages, to edit.
//!
//! Coordinates are computed the way the crates' own builders did before they moved here, so the
//! tests kept their geometry bit for bit: spans are interpolated with integer weights,
//! `(lo·(n − i) + hi·i) / n`, which is exact for the dyadic and small-integer extents the tests
//! use and exactly symmetric when `lo = −hi`.

mod cages;
mod grid;
mod rng;
mod tube;

pub use cages::{cube, octahedron};
pub use grid::{Grid, Tess};
pub use rng::Rng;
pub use tube::{Axis, Real, Tube};

/// A temporary copy of the stage files (`.usda`) of `examples/NAME`, for tests that edit them.
///
/// # Panics
/// When the example cannot be read or copied: a fixture that is not there fails the test.
#[allow(clippy::unwrap_used)] // a missing fixture is a failed test
pub fn example_copy(name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "usda") {
            std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// `i / n` of the way from `lo` to `hi`, with integer weights (see the crate documentation).
fn lerp_steps<T: Real>(lo: T, hi: T, i: u32, n: u32) -> T {
    (lo * T::from_u32(n - i) + hi * T::from_u32(i)) / T::from_u32(n)
}

#[cfg(test)]
mod tests;
