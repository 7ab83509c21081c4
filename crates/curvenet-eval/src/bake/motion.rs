//! Velocities and accelerations for renderers' motion blur (`bake --velocities`), derived from
//! the deformation itself: finite differences of the evaluated points over evenly spaced samples.
//!
//! The rule, per sample time `t` of a bake sampled `h` time codes apart, is that of the whole
//! animation, however the bake is split: the neighbours `t - h` and `t + h` are evaluated where
//! the stage animates (its `startTimeCode..endTimeCode`, else its animation's samples), even
//! beyond the range being written, and the differences are central between them; at the ends of
//! the animation they are one-sided. So the first and last frames of a `--frames` sub-range, or
//! of each `--chunk`, get the velocities the whole shot has there.

use super::Sampling;
use crate::evaluator::Evaluator;
use curvenet_usd::bake::BakedPrim;
use glam::Vec3;
use std::ops::Range;
use std::path::Path;

/// What a bake writes beside the points for motion blur.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Motion {
    /// UsdGeom `velocities`, in units per second.
    pub velocities: bool,
    /// UsdGeom `accelerations`, in units per second squared (with velocities: UsdGeom reads
    /// accelerations only beside them).
    pub accelerations: bool,
}

impl Motion {
    /// Whether anything is derived at all.
    pub fn any(self) -> bool {
        self.velocities || self.accelerations
    }

    /// How many samples beyond each end of a range the differences read: one for a velocity,
    /// two for an acceleration (whose one-sided form at an end reaches two samples in).
    pub fn reach(self) -> usize {
        match (self.velocities, self.accelerations) {
            (_, true) => 2,
            (true, false) => 1,
            (false, false) => 0,
        }
    }
}

/// The samples a bake of `written` (ascending, `step` apart) evaluates beyond it for the
/// differences: up to `reach` on each side, as far as they stay within `animated` (the stage's
/// first and last animated time code). Returns (before, after), each ascending.
pub fn padding(
    written: &[f64],
    step: f64,
    animated: Option<(f64, f64)>,
    reach: usize,
) -> (Vec<f64>, Vec<f64>) {
    let (Some(&first), Some(&last), Some((lo, hi))) = (written.first(), written.last(), animated)
    else {
        return (Vec::new(), Vec::new());
    };
    // Sample times are start + k·step in f64; allow for rounding at the animation's ends.
    let slack = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
    let before = (1..=reach)
        .rev()
        .map(|k| first - k as f64 * step)
        .filter(|&t| t >= lo - slack)
        .collect();
    let after = (1..=reach)
        .map(|k| last + k as f64 * step)
        .filter(|&t| t <= hi + slack)
        .collect();
    (before, after)
}

/// How a bake derives velocities: from samples `step` time codes (`dt` seconds) apart, reaching
/// beyond the written ones as far as the stage animates.
pub(super) struct MotionPlan {
    pub motion: Motion,
    step: f64,
    dt: f64,
    /// The stage's first and last animated time code, if it has any.
    animated: Option<(f64, f64)>,
    /// Per point slot: whether it gets velocities (not when its topology changes over time).
    pub moving: Vec<bool>,
}

impl MotionPlan {
    pub fn new(eval: &Evaluator, sampling: Sampling) -> MotionPlan {
        // UsdGeom reads accelerations only beside velocities, so asking for them asks for both.
        let asked = sampling.motion;
        let motion = Motion {
            velocities: asked.velocities || asked.accelerations,
            accelerations: asked.accelerations,
        };
        let tcps = eval.reader_ref().time_range().time_codes_per_second;
        let animated = eval
            .default_frames()
            .ok()
            .and_then(|f| Some((*f.first()?, *f.last()?)));
        MotionPlan {
            motion,
            step: sampling.step,
            dt: sampling.step / tcps,
            animated,
            moving: Vec::new(),
        }
    }

    /// The samples beyond `frames` that the differences read.
    pub fn padding(&self, frames: &[f64]) -> (Vec<f64>, Vec<f64>) {
        padding(frames, self.step, self.animated, self.motion.reach())
    }

    /// Point slot `i`, with empty series for what it gets.
    pub fn series(&self, mut prim: BakedPrim, i: usize, capacity: usize) -> BakedPrim {
        if self.moving.get(i).copied().unwrap_or(false) {
            let empty = |wanted: bool| wanted.then(|| Vec::with_capacity(capacity));
            prim.velocities = empty(self.motion.velocities);
            prim.accelerations = empty(self.motion.accelerations);
        }
        prim
    }

    /// Fills each moving point slot's velocities (and accelerations) from its points and the
    /// samples evaluated just `before` and `after` them (per sample, per slot). Returns a
    /// warning for each slot whose point count changes over time, which gets none.
    pub fn derive(
        &self,
        stage: &Path,
        slots: &mut [BakedPrim],
        before: &[Vec<Vec<Vec3>>],
        after: &[Vec<Vec<Vec3>>],
    ) -> Vec<String> {
        let mut warnings = Vec::new();
        for (s, slot) in slots.iter_mut().enumerate() {
            if slot.velocities.is_none() {
                continue;
            }
            let seq: Vec<&[Vec3]> = before
                .iter()
                .map(|f| f[s].as_slice())
                .chain(slot.points.iter().map(Vec::as_slice))
                .chain(after.iter().map(|f| f[s].as_slice()))
                .collect();
            if seq.windows(2).any(|w| w[0].len() != w[1].len()) {
                warnings.push(format!(
                    "{}: {}: its point count changes over time, so no velocities are written \
                     for it",
                    stage.display(),
                    slot.path
                ));
                (slot.velocities, slot.accelerations) = (None, None);
                continue;
            }
            let written = before.len()..before.len() + slot.points.len();
            let accelerations = self.motion.accelerations;
            let derived = differentiate(&seq, written, self.dt, accelerations);
            let (v, a): (Vec<_>, Vec<_>) = derived
                .into_iter()
                .map(|d| (d.velocities, d.accelerations))
                .unzip();
            slot.velocities = Some(v);
            if accelerations {
                slot.accelerations = Some(a.into_iter().flatten().collect());
            }
        }
        warnings
    }
}

/// One sample's derivatives, per point.
#[derive(Clone, Debug, PartialEq)]
pub struct Derivatives {
    pub velocities: Vec<Vec3>,
    /// `None` unless asked for.
    pub accelerations: Option<Vec<Vec3>>,
}

/// The derivatives at `seq[written]`, where `seq` holds one prim's points at evenly spaced
/// samples `dt` seconds apart (all of the same length) and ends only where the animation does:
/// central differences inside `seq`, one-sided at its ends. One sample alone does not move.
pub fn differentiate(
    seq: &[&[Vec3]],
    written: Range<usize>,
    dt: f64,
    accelerations: bool,
) -> Vec<Derivatives> {
    written
        .map(|i| Derivatives {
            velocities: velocity(seq, i, dt),
            accelerations: accelerations.then(|| acceleration(seq, i, dt)),
        })
        .collect()
}

fn velocity(seq: &[&[Vec3]], i: usize, dt: f64) -> Vec<Vec3> {
    let n = seq.len();
    let (a, b, span) = match (i, n) {
        (_, 0 | 1) => return vec![Vec3::ZERO; seq.first().map_or(0, |s| s.len())],
        (0, _) => (0, 1, 1.0),
        (i, n) if i == n - 1 => (i - 1, i, 1.0),
        (i, _) => (i - 1, i + 1, 2.0),
    };
    let scale = (1.0 / (span * dt)) as f32;
    seq[a]
        .iter()
        .zip(seq[b])
        .map(|(p, q)| (*q - *p) * scale)
        .collect()
}

fn acceleration(seq: &[&[Vec3]], i: usize, dt: f64) -> Vec<Vec3> {
    let n = seq.len();
    // The second difference centred on `mid`: `i` itself inside, the nearest one at an end.
    let mid = match (i, n) {
        (_, 0..=2) => return vec![Vec3::ZERO; seq.first().map_or(0, |s| s.len())],
        (0, _) => 1,
        (i, n) if i == n - 1 => i - 1,
        (i, _) => i,
    };
    let scale = (1.0 / (dt * dt)) as f32;
    let (a, b, c) = (seq[mid - 1], seq[mid], seq[mid + 1]);
    a.iter()
        .zip(b)
        .zip(c)
        .map(|((p, q), r)| (*p - 2.0 * *q + *r) * scale)
        .collect()
}

#[cfg(test)]
mod tests;
