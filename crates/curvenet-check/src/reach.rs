//! Whether a profile curvenet reaches too far: at a few of the stage's frames, how much it moves
//! the points that lie far beyond its curves. The method spreads any disagreement between the
//! posed curves and the surface they come in on over everything it reaches, so a curvenet with no
//! limit whose knots do not follow the skin moves the whole body; this says so before a bake.

use crate::{finding, Finding};
use curvenet_eval::{CurvenetEffect, Evaluator};
use curvenet_model::{DeformerMethod, Scene};
use curvenet_profile::deformer::{Reach, ReachField};
use curvenet_usd::{tokens, StageReader, UsdError};
use glam::Vec3;

/// Frames sampled, spread evenly over the stage's range (its first and last included).
pub const FRAMES: usize = 8;
/// A point "moves" when it moves more than this part of its mesh's bounding-box diagonal.
pub const MOVE: f32 = 0.01;
/// "Far beyond the curves": more than this many times the reach the curvenet would derive for
/// itself (its own size; [`Reach::Auto`]). Points beyond one derived reach do not move at all
/// under the default, so a finding means a set reach or none.
pub const FAR: f64 = 2.0;

/// What one curvenet did beyond [`FAR`] at its worst sampled frame.
#[derive(Default)]
struct Worst {
    /// Points moved more than [`MOVE`] there, and the frame.
    moved: usize,
    time: f64,
    /// The largest move at any sampled frame, in mesh units.
    largest: f32,
}

/// The `reaches-too-far` findings of the profile curvenets `evaluator` binds; `far`, per
/// curvenet, its vertices to watch ([`far_vertices`]).
pub(crate) fn reach_findings(
    evaluator: &mut Evaluator,
    far: &[Option<Vec<u32>>],
) -> Result<Vec<Finding>, UsdError> {
    if far.iter().all(Option::is_none) {
        return Ok(Vec::new());
    }
    let worst = worst_moves(evaluator, far)?;
    let scene = evaluator.scene();
    let mut out = Vec::new();
    for (c, w) in worst.iter().enumerate() {
        if w.moved == 0 {
            continue;
        }
        let net = &scene.curvenets[c];
        let Some(mesh) = scene
            .meshes
            .iter()
            .find(|m| Some(&m.path) == net.surface.as_ref())
        else {
            continue;
        };
        let n = mesh.mesh.points.len().max(1);
        let diagonal = mesh.mesh.bounds().diagonal().max(f32::MIN_POSITIVE);
        out.push(finding(
            &net.path,
            Some(tokens::PROFILE_DROPOFF_DISTANCE),
            "reaches-too-far",
            format!(
                "moves {:.1} % of {}'s points by more than {} % of its diagonal at time {}, \
                 far beyond its curves (over {FAR} times its own size from them); the largest \
                 move is {:.1} % of the diagonal. Limit its reach with {} (0, the fallback, \
                 derives one from the curvenet; inf is no limit), or bind its knots by the skin \
                 (curvenet bind --from-skin)",
                100.0 * w.moved as f64 / n as f64,
                mesh.path,
                MOVE * 100.0,
                w.time,
                100.0 * w.largest / diagonal,
                tokens::PROFILE_DROPOFF_DISTANCE,
            ),
        ));
    }
    Ok(out)
}

/// Per curvenet, its worst move of `far` vertices over the sampled frames.
fn worst_moves(
    evaluator: &mut Evaluator,
    far: &[Option<Vec<u32>>],
) -> Result<Vec<Worst>, UsdError> {
    let frames = evaluator.default_frames()?;
    let diagonals: Vec<f32> = (evaluator.scene().meshes.iter())
        .map(|m| m.mesh.bounds().diagonal())
        .collect();
    let mut worst: Vec<Worst> = far.iter().map(|_| Worst::default()).collect();
    for time in sampled(&frames) {
        // A frame the evaluator cannot make is a bake's error to report, not this check's.
        let Ok(effects) = evaluator.curvenet_effects(time) else {
            continue;
        };
        for CurvenetEffect {
            curvenet,
            mesh,
            before,
            after,
        } in effects
        {
            let Some(far) = &far[curvenet] else { continue };
            let (moved, largest) = moves(far, &before, &after, MOVE * diagonals[mesh]);
            let w = &mut worst[curvenet];
            if moved > w.moved {
                (w.moved, w.time) = (moved, time);
            }
            w.largest = w.largest.max(largest);
        }
    }
    Ok(worst)
}

/// Per curvenet, the vertices of its mesh (at rest) beyond [`FAR`] derived reaches of its
/// curves; `None` for a curvenet not tested (not a profile curvenet, or on no mesh).
pub(crate) fn far_vertices(
    reader: &mut StageReader,
    scene: &Scene,
) -> Result<Vec<Option<Vec<u32>>>, UsdError> {
    let t = scene.time.start;
    let mut out = Vec::with_capacity(scene.curvenets.len());
    for c in &scene.curvenets {
        let mesh = c
            .surface
            .as_ref()
            .and_then(|s| scene.meshes.iter().find(|m| &m.path == s));
        let Some(mesh) = mesh.filter(|_| c.curvenet.deformer == DeformerMethod::Profile) else {
            out.push(None);
            continue;
        };
        let to_mesh =
            reader.local_to_world(&mesh.path, t)?.inverse() * reader.local_to_world(&c.path, t)?;
        let mut net = c.curvenet.clone();
        for p in &mut net.points {
            *p = to_mesh.transform_point3(p.as_dvec3()).as_vec3();
        }
        let edge = f64::from(mesh.mesh.mean_edge_length());
        out.push(
            ReachField::new(&net, Reach::Auto, edge, FAR)
                .map(|field| field.beyond(&mesh.mesh.points))
                .filter(|v| !v.is_empty()),
        );
    }
    Ok(out)
}

/// Of the vertices `far`, how many move more than `limit` from `before` to `after`, and the
/// largest move.
fn moves(far: &[u32], before: &[Vec3], after: &[Vec3], limit: f32) -> (usize, f32) {
    let mut moved = 0;
    let mut largest = 0.0f32;
    for &v in far {
        let (Some(a), Some(b)) = (before.get(v as usize), after.get(v as usize)) else {
            continue;
        };
        let d = a.distance(*b);
        moved += usize::from(d > limit);
        largest = largest.max(d);
    }
    (moved, largest)
}

/// At most [`FRAMES`] of `frames`, evenly spread, first and last included.
fn sampled(frames: &[f64]) -> Vec<f64> {
    if frames.len() <= FRAMES {
        return frames.to_vec();
    }
    let last = frames.len() - 1;
    let mut out: Vec<f64> = (0..FRAMES)
        .map(|i| frames[(i * last + (FRAMES - 1) / 2) / (FRAMES - 1)])
        .collect();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_sampled_evenly_with_both_ends() {
        let frames: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = sampled(&frames);
        assert_eq!(s.len(), FRAMES);
        assert_eq!((s[0], s[FRAMES - 1]), (1.0, 100.0));
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(sampled(&[3.0, 4.0]), vec![3.0, 4.0]);
    }

    #[test]
    fn only_far_vertices_that_move_count() {
        let before = vec![Vec3::ZERO; 4];
        let mut after = before.clone();
        after[0].x = 5.0; // moved, but not far
        after[2].x = 0.5;
        after[3].x = 0.05;
        assert_eq!(moves(&[1, 2, 3], &before, &after, 0.1), (1, 0.5));
    }
}
