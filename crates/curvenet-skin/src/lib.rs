//! Skinning on plain data, with UsdSkel's semantics and arithmetic.
//!
//! * [`lbs`]: linear blend skinning of points and normals (`UsdSkelSkinPointsLBS`,
//!   `UsdSkelSkinNormalsLBS`).
//!
//! Reading skeletons and influences from USD is `curvenet-usd`'s job; sequencing skinning and the
//! curvenet deformers per frame is `curvenet-eval`'s.

pub mod lbs;
