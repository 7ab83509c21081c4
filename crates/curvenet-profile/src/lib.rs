//! The profile deformer: character articulation through profile curves (de Goes, Sheffler and
//! Fleischer, SIGGRAPH 2022), on plain data.
//!
//! Bound once in the projection pose, evaluated per frame with one fixed factorisation:
//!
//! * [`analysis`]: the curvenet's topology — intersections, anchors, curves, isolated loops —
//!   and the counter-clockwise order of curves around each intersection.
//! * [`sampling`]: samples per spline and arc-length resampling, fixed in the projection pose.
//! * [`frames`]: per-segment, per-side scaled frames and deformation gradients (the hinge).
//! * [`cut`]: the cut-cell binding — the mesh cut along the samples into the solver's cut mesh,
//!   and each sample's closest-point projection onto the surface ([`cut::Cut`]).
//! * [`laplacian`]: the de Goes–Butts–Desbrun polygon Laplacian per face.
//! * [`solve`]: assembling K = VᵀLV, factoring it once, and the harmonic and Poisson steps.
//! * [`deformer`]: the per-frame pipeline — bind in the projection pose, then posed samples →
//!   frames → gradients and offset-preserving targets → harmonic and Poisson steps.
//!
//! The deformer layers on a mesh that earlier deformers moved, from either rest pose: the drawn
//! pose (`projection`) or the incoming mesh itself (`preceding`), whose surface the bound cut mesh
//! and samples are carried onto every frame ([`deformer::warp`]). The evaluator (crate
//! `curvenet-eval`) binds one per profile curvenet when a stage opens.

pub mod analysis;
pub mod cut;
pub mod deformer;
pub mod frames;
pub mod laplacian;
pub mod sampling;
pub mod solve;
mod union_find;
