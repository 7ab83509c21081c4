//! curvenet's USD edge.
//!
//! * [`read`]: a composed stage (through openusd) into the plain-data scene model, plus the
//!   per-frame values the evaluator asks for — joint poses and transforms at a time code.
//! * [`schema`]: the curvenet schema's fallback values, read from the same generated schema file
//!   that Pixar's USD loads as a plugin, so there is one source of truth.
//! * [`layer`]: authoring layers — the one spec builder, atomic save, relative asset paths.
//! * [`bake`]: writing baked layers (sublayer the input, `over` specs with time samples).
//! * [`refine`]: a uniform refinement's USD side, on plain data: reading what it carries along,
//!   writing the refined layer (the subdivision itself is `curvenet_eval::refine`).
//! * [`rig`]: editing one rig layer: curvenet specs and their UsdSkel bindings.
//! * [`anim`]: keying animators' adjustments (`CurvenetAdjustment` xformOps) in an animation
//!   layer.
//! * [`settings`]: a curvenet's settings by name: parsing typed values, the schema's
//!   declarations and fallbacks, which ones a stage authors.
//! * [`tokens`]: every property name and token the crate uses, and the model enums' tokens.
//! * [`write`]: atomic, buffered layer output.
//! * [`value`]: converting USD values to the project's types and to JSON, with errors that name
//!   the property.
//!
//! Nothing outside this crate touches openusd.

pub mod anim;
pub mod bake;
pub mod error;
pub mod layer;
pub mod read;
pub mod refine;
pub mod rig;
pub mod schema;
pub mod settings;
pub mod tokens;
pub mod value;
pub mod write;

pub use error::UsdError;
pub use read::StageReader;
