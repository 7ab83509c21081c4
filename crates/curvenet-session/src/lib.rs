//! Editing curvenet rigs in USD.
//!
//! A [`Session`] opens a composed stage (to read the mesh, the skeleton and the curvenet as they
//! compose) and one layer to write (the rig layer the user names; by default the stage's root
//! layer). Authoring operations run on plain data ([`curvenet_author::BoundCurvenet`] against a
//! [`curvenet_geom::Surface`] of the mesh, both in the curvenet prim's local space); the session
//! then authors the result into the edit layer and nothing else, and saves it atomically.
//! Positions users type (stroke ends, slide offsets, mirror planes) are in world space, as a
//! viewport shows them.
//!
//! Animators' adjustments ([`Op::Adjust`]) are keyed in a second layer, the animation layer
//! ([`Session::with_anim_layer`]); without one, an adjust is refused ([`NO_ANIM_LAYER`]) rather
//! than written into the rig layer, since layering keeps rigging and animation apart.
//!
//! [`Session::new_curvenet`] proposes where a new curvenet on a mesh goes (a free name under
//! its SkelRoot) and its rest pose; [`Session::joint_names`] lists the joints a curvenet binds
//! to, which every face names as riggers type them ([`curvenet_author::resolve_joint`]).
//!
//! Every face (CLI verbs, editor, Python) builds an [`Op`] and calls [`Session::apply`]: the CLI
//! from its flags with [`parse`]'s parsers, the editor and Python by deserialising its JSON form
//! (`{"op": "slide", "curvenet": ..., "knot": 3, "by": [0, 0, 0.05]}`), read through the same
//! parsers, so each argument is checked once, in one place. The
//! session keeps what it stored, so a later [`Session::load`] continues from the edit, and
//! [`Session::pending_layers`] hands the unsaved layers to readers that preview them
//! (`StageReader::open_with_overrides`, `Evaluator::open_with_overrides`) on
//! [`Session::edit_stage`].
//!
//! [`Session::snapshot`] and [`Session::restore`] return to an earlier state of the edit (an
//! editor's undo and redo) without replaying what led there.
//!
//! A new layer is sublayered into the stage's root layer on save when that root is a text
//! layer; a character asset handed over as a package (`.usdz`) or a binary crate file is never
//! rewritten: saving writes a stage file beside the edit layer instead (`rig.stage.usda`, which
//! sublayers the new layers over the asset), and [`Session::edit_stage`] names it
//! ([`stage_file`]).

mod anim;
mod naming;
mod op;
mod op_json;
pub mod parse;
mod session;
mod snapshot;
pub mod stage_file;

pub use anim::NO_ANIM_LAYER;
pub use curvenet_usd::anim::AdjustValues;
pub use naming::{JointSearch, NewCurvenet, NEW_CURVENET_STEM};
pub use op::{NetCounts, Op, OpDetail, OpOutcome, SplitPoint};
pub use op_json::OpJsonError;
pub use session::{
    EditError, Loaded, Session, SkinSource, NO_LAYER_FOR_BINARY, NO_LAYER_FOR_PACKAGE,
};
pub use snapshot::Snapshot;
