//! Rig policy for the profile deformer: what a curvenet and its mesh ask of the solver's bind.
//! The solver crate takes plain options; which options a rig implies is the evaluator's call, and
//! `check` binds with the same ones so that what it reports is what a bake would meet.

use curvenet_geom::Scheme;
use curvenet_model::{Curvenet, MeshPrim};
use curvenet_profile::deformer::{DeformerOptions, Reach};

/// The options a rig asks for: the curvenet's reach (`dropoffDistance`: 0 derives it, inf lifts it); its `surfaceTolerance`, where authored and
/// looser than the samples' default (1 % of the diagonal); and — on a mesh whose scheme
/// subdivides — room for samples to stand off the cage. A curvenet drawn on the limit surface a
/// renderer shows lies inside a coarse cage by up to about an edge length; the cut binds to the
/// cage and the offset-preserving targets carry that distance along, so the default would refuse
/// what is a correct rig.
pub fn profile_options(mesh: &MeshPrim, curvenet: &Curvenet) -> DeformerOptions {
    let mut options = DeformerOptions {
        reach: Reach::from_dropoff(f64::from(curvenet.profile.dropoff_distance)),
        ..DeformerOptions::default()
    };
    let tolerance = f64::from(curvenet.surface_tolerance);
    if tolerance.is_finite() && tolerance > 0.0 {
        options.bind.max_distance_ratio = options.bind.max_distance_ratio.max(tolerance);
    }
    if mesh.subdivision != Scheme::None {
        let d = f64::from(mesh.mesh.bounds().diagonal());
        let edge = f64::from(mesh.mesh.mean_edge_length());
        if d > 0.0 && edge.is_finite() {
            options.bind.max_distance_ratio = options.bind.max_distance_ratio.max(edge / d);
        }
    }
    options
}
