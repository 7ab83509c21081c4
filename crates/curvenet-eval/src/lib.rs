//! The curvenet evaluator.
//!
//! Shaped like a scene filter: [`Evaluator::open`] reads a composed stage once and binds what
//! does not change over time (topology, rest points, joint influences, skeleton topology); then
//! [`Evaluator::evaluate`] returns the deformed points of every deformed prim at any stage time
//! code. Skinning follows UsdSkel (linear blend); the curvenet deformers plug in after it. The
//! CLI's `bake`, the pipeline tools and an interactive editor all call this one API.
//!
//! [`bake`] drives an evaluator over a frame range and writes the baked layer; [`refine`] drives
//! OpenSubdiv's uniform refinement of a stage's meshes and writes the refined layer.
//!
//! Errors are [`EvalError`]s: a USD input problem ([`UsdError`]), or a deformer that refused a
//! curvenet, both naming the file, prim and property.

pub mod bake;
mod binds;
mod deformers;
mod error;
mod evaluator;
mod pose;
pub mod refine;
pub mod report;
mod rig_options;

pub use binds::{BindCache, BindStats, BINDS_PER_CURVENET};
pub use curvenet_usd::UsdError;
pub use error::EvalError;
pub use evaluator::inspect::{CurvenetEffect, SegmentAxes, SideAxes};
pub use evaluator::knot_frame::{rotate_xyz, rotate_xyz_degrees, KnotFrame};
pub use evaluator::{default_frames, Deformed, Evaluator, Frame, Moved};
pub use rig_options::profile_options;
