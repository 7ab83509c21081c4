//! The curvenet evaluator.
//!
//! Shaped like a scene filter: [`Evaluator::open`] reads a composed stage once and binds what
//! does not change over time (topology, rest points, joint influences, skeleton topology); then
//! [`Evaluator::evaluate`] returns the deformed points of every deformed prim at any stage time
//! code. Skinning follows UsdSkel (linear blend); the curvenet deformers plug in after it. The
//! CLI's `bake`, the pipeline tools and an interactive editor all call this one API.
//!
//! [`bake`] drives an evaluator over a frame range and writes the baked layer.

pub mod bake;
mod deformers;
mod evaluator;
mod pose;

pub use curvenet_usd::UsdError;
pub use evaluator::{default_frames, Deformed, Evaluator, Frame};
