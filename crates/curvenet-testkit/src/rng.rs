//! Deterministic pseudo-random numbers.

use glam::{DVec3, Vec3};

/// A fixed seed gives the same numbers on every run and platform, with no dependency.
///
/// [`Rng::new`] is xorshift64* (Vigna 2016). [`Rng::lcg`] is the 64-bit linear congruential
/// generator (Knuth's MMIX constants) that curvenet-profile's tests were tuned with; it keeps
/// their random inputs, and new tests should use `new`. Both share every other method.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    lcg: bool,
}

impl Rng {
    /// xorshift64* from `seed`; zero (xorshift's fixed point) is replaced by a fixed constant.
    pub fn new(seed: u64) -> Rng {
        let state = if seed == 0 {
            0x9e37_79b9_7f4a_7c15
        } else {
            seed
        };
        Rng { state, lcg: false }
    }

    /// The linear congruential stream from `seed` (see the type's documentation).
    pub fn lcg(seed: u64) -> Rng {
        Rng {
            state: seed,
            lcg: true,
        }
    }

    /// 64 random bits; the high ones are the better ones for both generators.
    pub fn next_u64(&mut self) -> u64 {
        if self.lcg {
            self.state = self
                .state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            self.state
        } else {
            self.state ^= self.state >> 12;
            self.state ^= self.state << 25;
            self.state ^= self.state >> 27;
            self.state.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
    }

    /// Uniform in `[0, 1)`, from the top 24 bits.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[0, 1)`, from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range_f32(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    /// Uniform in `[lo, hi)`.
    pub fn range_f64(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Each coordinate uniform in `[lo, hi)`, drawn x, y, z.
    pub fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        let x = self.range_f32(lo, hi);
        let y = self.range_f32(lo, hi);
        Vec3::new(x, y, self.range_f32(lo, hi))
    }

    /// Each coordinate uniform in `[lo, hi)`, drawn x, y, z.
    pub fn dvec3(&mut self, lo: f64, hi: f64) -> DVec3 {
        let x = self.range_f64(lo, hi);
        let y = self.range_f64(lo, hi);
        DVec3::new(x, y, self.range_f64(lo, hi))
    }
}
