//! [`LimitSurface`] in a build without OpenSubdiv: the same API, and construction always fails
//! with [`SubdivError::NotBuilt`], so callers need no `cfg` of their own.

use crate::{LimitOptions, LimitPoint, SubdivError, SubdivMesh};
use curvenet_geom::glam::Vec3;
use curvenet_geom::Surface;
use std::convert::Infallible;

/// The limit surface of a subdivision mesh (unavailable in this build).
#[derive(Clone, Debug)]
pub struct LimitSurface {
    never: Infallible,
}

impl LimitSurface {
    /// Always [`SubdivError::NotBuilt`] in this build.
    pub fn new(_m: &SubdivMesh, _options: &LimitOptions) -> Result<LimitSurface, SubdivError> {
        Err(SubdivError::NotBuilt)
    }

    pub fn closest(&self, _p: Vec3) -> Result<LimitPoint, SubdivError> {
        match self.never {}
    }

    pub fn evaluate(&self, _face: usize, _u: f32, _v: f32) -> Result<(Vec3, Vec3), SubdivError> {
        match self.never {}
    }

    pub fn num_patches(&self) -> usize {
        match self.never {}
    }

    pub fn surface(&self) -> &Surface {
        match self.never {}
    }

    pub fn into_surface(self) -> Surface {
        match self.never {}
    }
}
