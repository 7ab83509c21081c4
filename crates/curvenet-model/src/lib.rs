//! The scene model: what the evaluator needs from a composed stage, as plain `Send` data.
//!
//! The USD crate fills these structures once per stage; time-varying values (joint poses,
//! transforms) are asked of the stage per frame. Prims are named by their path strings so that the
//! model carries no USD types and can cross threads.

pub mod blend_shapes;
pub mod curvenet;
pub mod influences;
pub mod param;
pub mod scene;
pub mod settings;
pub mod skeleton;

pub use blend_shapes::{BlendShape, BlendShapes, Inbetween, WeightMap};
pub use curvenet::{
    Basis, Curvenet, CurvenetError, DeformerMethod, ProfileParams, RestPose, WireParams,
};
pub use influences::{InfluenceError, Influences, WEIGHT_SUM_TOLERANCE};
pub use param::{Param, ParamError};
pub use scene::{
    frame_range_problem, frames_between, samples_between, sampling_problem, AdjustmentPrim,
    AnimationPrim, CurvenetPrim, MeshPrim, NormalsPrimvar, PointBasedPrim, RigidPrim, Scene,
    SkelBinding, SkeletonPrim, SkinningMethod, TimeRange, Unskinned,
};
pub use settings::ParamValue;
pub use skeleton::{AnimMap, JointPose, SkelError, Skeleton};
