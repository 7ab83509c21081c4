//! An exact surface behind a tessellation: the hook that lets a [`Surface`] answer with points on
//! a smooth surface (a subdivision limit surface) rather than on its triangles.
//!
//! A [`Surface`] built with [`Surface::with_exact`] finds the closest point of its tessellation
//! first (BVH, as always) and hands it to the [`ExactSurface`] as the starting guess; the exact
//! surface moves it onto itself and supplies the true normal. Everything that takes a `&Surface`
//! (the authoring operations) then lands on the exact surface without knowing it exists. The
//! trait lives here, not with its implementation, so this crate needs nothing of OpenSubdiv.
//!
//! Length scales follow the *control* mesh, not the tessellation: handle sizes and snapping
//! thresholds are multiples of the local edge length, and a tessellation 4× finer than the cage
//! the artist modelled would shrink every handle 4×.
//!
//! [`Surface`]: crate::Surface
//! [`Surface::with_exact`]: crate::Surface::with_exact

use crate::SurfacePoint;
use glam::Vec3;

/// A point moved onto the exact surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactPoint {
    pub position: Vec3,
    /// Unit normal of the exact surface at `position`, on the side the tessellation's winding
    /// gives.
    pub normal: Vec3,
}

/// A smooth surface that a [`crate::Surface`]'s tessellation approximates.
pub trait ExactSurface: Send + Sync + std::fmt::Debug {
    /// The exact surface's closest point to `query`, starting from `near`, the tessellation's
    /// closest point (its `face` and `barycentric` locate it on the tessellation). `None` when
    /// it cannot improve on `near`; the surface then answers with the tessellation's point.
    fn project(&self, query: Vec3, near: &SurfacePoint) -> Option<ExactPoint>;

    /// The local edge length of the control mesh where tessellation polygon `face` lies.
    fn local_edge_length(&self, face: usize) -> Option<f32>;

    /// The area of the control-mesh polygon tessellation polygon `face` belongs to.
    fn face_area(&self, face: usize) -> Option<f32>;

    /// The control mesh's mean edge length.
    fn mean_edge_length(&self) -> f32;
}
