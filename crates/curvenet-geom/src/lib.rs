//! Geometry for curvenet.
//!
//! This crate holds the geometric quantities every other crate shares — polygon meshes and their
//! validation, their subdivision description (scheme, boundary rules, creases, corners), bounding
//! boxes, cubic segments, and the conversion between USD's row-vector matrices and glam's
//! column-vector ones — and nothing that knows about USD files, skeletons or deformers.
//!
//! Points are `f32` (as USD stores them); transforms are `f64` (as USD stores them) and are
//! narrowed to `f32` only at the innermost loop where a deformer applies them.

pub mod bounds;
pub mod curve;
pub mod exact;
pub mod mesh;
mod normals;
pub mod subdivision;
pub mod surface;
pub mod xform;

pub use bounds::Aabb;
pub use curve::{CubicBezier, Vector};
pub use exact::{ExactPoint, ExactSurface};
pub use glam;
pub use mesh::{MeshError, PolyMesh};
pub use subdivision::{
    Boundary, Corner, CreaseEdge, Scheme, SubdivMesh, TagArray, TagError, Tags, TriangleRule,
    INFINITELY_SHARP,
};
pub use surface::{Surface, SurfaceError, SurfacePoint};
