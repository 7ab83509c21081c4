//! Subdivision surfaces for curvenet: the surface a renderer shows for a USD mesh.
//!
//! USD meshes are Catmull-Clark surfaces unless they say otherwise, and renderers draw the
//! *limit* surface, not the cage. This crate answers, for a [`SubdivMesh`] (a [`PolyMesh`] cage
//! plus its scheme, boundary rule, creases and corners — plain data, no USD):
//!
//! * [`refine_uniform`]: the cage refined N times (topology, positions, and the refined crease
//!   sharpness, so the refined mesh has the same limit surface);
//! * [`Refinement`]: the same, keeping the refiner so that per-vertex data (primvars), per-face
//!   data and skinning influences follow the points;
//! * [`LimitSurface`]: closest point, normal and (patch face, u, v) on the limit surface, and a
//!   [`Surface`] whose closest points land on it, for the authoring operations;
//! * [`authoring_surface`]: the surface to draw on for a mesh, whatever its scheme.
//!
//! The work is done by Pixar's OpenSubdiv (through `opensubdiv-petite`) behind the cargo
//! feature `opensubdiv`, which needs Debian's `cmake` and `libclang-dev` to build. Without it
//! the crate still builds with no system package: [`refine_uniform`] and [`LimitSurface::new`]
//! fail with [`SubdivError::NotBuilt`], and [`authoring_surface`] falls back to the cage with a
//! warning saying so (drawing keeps working, on the surface the user would get from
//! `subdivisionScheme = "none"`). [`OPENSUBDIV`] says which build this is.

#[cfg(feature = "opensubdiv")]
mod limit;
#[cfg(not(feature = "opensubdiv"))]
mod limit_off;
#[cfg(feature = "opensubdiv")]
mod osd;
mod refine;

#[cfg(feature = "opensubdiv")]
pub use limit::LimitSurface;
#[cfg(not(feature = "opensubdiv"))]
pub use limit_off::LimitSurface;
pub use refine::{RefinedInfluences, Refinement};
// The description of a subdivision mesh is plain geometry; re-exported so users of this crate
// need not name two crates.
pub use curvenet_geom::subdivision::{
    Boundary, Corner, CreaseEdge, Scheme, SubdivMesh, TagArray, TagError, Tags, TriangleRule,
    INFINITELY_SHARP,
};

use curvenet_geom::glam::Vec3;
use curvenet_geom::{MeshError, PolyMesh, Surface, SurfaceError};

/// Whether this build has OpenSubdiv (the `opensubdiv` feature).
pub const OPENSUBDIV: bool = cfg!(feature = "opensubdiv");

/// The deepest uniform refinement [`refine_uniform`] makes: each level multiplies the face
/// count by about 4, so level 8 of a 10k-face cage would be 650M faces (far more than
/// [`MAX_REFINED_FACES`] allows).
pub const MAX_LEVEL: u32 = 8;

/// The most faces a uniform refinement may have ([`refined_face_count`]): 2²⁵, 33.5M. A
/// refinement peaks at about 330 bytes per refined face (OpenSubdiv's tables for every level
/// plus the result; measured on a 10k-quad cube at levels 3 and 4), so this is about 11 GB.
/// OpenSubdiv cannot report running out of memory (`std::bad_alloc` escapes the C shim and
/// terminates the process) and counts with C `int`s; beyond this, [`refine_uniform`] and
/// [`Refinement::new`] fail with [`SubdivError::TooManyFaces`] instead. (A 200k-face character
/// refines to level 3, 12.8M faces.)
pub const MAX_REFINED_FACES: usize = 1 << 25;

/// The most vertices a face may have, and the most faces or edges a vertex may touch:
/// OpenSubdiv's `Vtr::VALENCE_LIMIT` (its local indices are 16 bits). OpenSubdiv refuses a mesh
/// beyond it, printing the reason on stdout; [`SubdivError::FaceTooLarge`] and
/// [`SubdivError::ValenceTooHigh`] say it instead.
pub const MAX_VALENCE: usize = 0xffff;

/// Why a subdivision query could not be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SubdivError {
    #[error(
        "this build has no OpenSubdiv: rebuild with the `opensubdiv` cargo feature (needs Debian cmake and libclang-dev)"
    )]
    NotBuilt,
    #[error("subdivisionScheme is \"none\": the cage is the surface")]
    NotSubdivided,
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Surface(#[from] SurfaceError),
    #[error("loop subdivision needs triangles, but face {face} has {count} vertices")]
    LoopNeedsTriangles { face: usize, count: usize },
    #[error("a crease or corner names a vertex out of range for {points} points")]
    TagOutOfRange { points: usize },
    #[error("{what} {index} has a sharpness that is not a number")]
    SharpnessNaN { what: &'static str, index: usize },
    #[error("face {face} has {count} vertices; OpenSubdiv takes at most {MAX_VALENCE}")]
    FaceTooLarge { face: usize, count: usize },
    #[error(
        "vertex {vertex} touches {valence} faces or edges; OpenSubdiv takes at most {MAX_VALENCE}"
    )]
    ValenceTooHigh { vertex: usize, valence: usize },
    #[error("refinement level {level} would make {faces} faces; the most is {MAX_REFINED_FACES}")]
    TooManyFaces { level: u32, faces: usize },
    #[error("the mesh has no faces")]
    Empty,
    #[error("no face has a limit surface (interpolateBoundary = none on an open mesh?)")]
    NoLimitSurface,
    #[error("refinement level {0} is deeper than {MAX_LEVEL}")]
    LevelTooDeep(u32),
    #[error("the limit surface could not be evaluated on patch {face}")]
    Evaluation { face: usize },
    #[error("the data has {actual} values; the mesh needs {expected}")]
    DataLength { expected: usize, actual: usize },
    #[error("OpenSubdiv: {0}")]
    OpenSubdiv(String),
}

/// How finely [`LimitSurface`] tessellates each patch for its first guess.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LimitOptions {
    /// Grid divisions per patch side (an `n × n` grid of quads, or a triangle of side `n`).
    pub tessellation: u32,
}

impl Default for LimitOptions {
    fn default() -> LimitOptions {
        LimitOptions { tessellation: 4 }
    }
}

/// A point of the limit surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitPoint {
    pub position: Vec3,
    /// Unit limit normal, on the side the face winding gives (as [`Surface`]'s normals).
    pub normal: Vec3,
    /// Distance from the query point.
    pub distance: f32,
    /// The cage face the point lies on.
    pub cage_face: usize,
    /// The patch face: the cage face itself when every cage face is a quad (a triangle for
    /// Loop), else a face of the cage's level-1 refinement, inside `cage_face`.
    pub patch_face: usize,
    /// (u, v) in the patch face: [0, 1]² for quads (u along the face's first edge, v towards its
    /// last vertex), the triangle u, v ≥ 0, u + v ≤ 1 for Loop's triangles.
    pub uv: [f32; 2],
}

/// `m` refined `level` times (level 0 is `m` itself): OpenSubdiv's uniform refinement, with the
/// positions refined by its primvar refiner and the sharpness of every refined edge and vertex
/// carried into the result's tags, so the refined mesh, subdivided with the same scheme, has the
/// same limit surface. A `none` mesh is refined bilinearly (planar polygons stay where they are).
/// Also returns, for each refined face, the cage face it lies in.
pub fn refine_uniform(m: &SubdivMesh, level: u32) -> Result<(SubdivMesh, Vec<u32>), SubdivError> {
    if level > MAX_LEVEL {
        return Err(SubdivError::LevelTooDeep(level));
    }
    #[cfg(feature = "opensubdiv")]
    {
        osd::refine_uniform(m, level)
    }
    #[cfg(not(feature = "opensubdiv"))]
    {
        let _ = m;
        Err(SubdivError::NotBuilt)
    }
}

/// The surface to draw on for `m`: the limit surface for the subdividing schemes, the cage for
/// `none`. In a build without OpenSubdiv a subdividing mesh gets its cage, with a warning that
/// says curves will sit on the cage rather than on the surface the renderer shows.
pub fn authoring_surface(m: &SubdivMesh) -> Result<(Surface, Option<String>), SubdivError> {
    if m.scheme == Scheme::None {
        return Ok((Surface::new(&m.mesh)?, None));
    }
    match LimitSurface::new(m, &LimitOptions::default()) {
        Ok(limit) => Ok((limit.into_surface(), None)),
        Err(SubdivError::NotBuilt) => Ok((
            Surface::new(&m.mesh)?,
            Some(format!(
                "this curvenet build has no OpenSubdiv, so knots snap to the {} mesh's cage, not to the limit surface renderers show",
                scheme_token(m.scheme)
            )),
        )),
        Err(e) => Err(e),
    }
}

/// USD's token for `scheme`.
pub fn scheme_token(scheme: Scheme) -> &'static str {
    match scheme {
        Scheme::CatmullClark => "catmullClark",
        Scheme::Loop => "loop",
        Scheme::Bilinear => "bilinear",
        Scheme::None => "none",
    }
}

/// Number of faces of a uniform refinement, from the cage's face sizes alone: the first level
/// splits an n-gon into n quads (Catmull-Clark, bilinear) or a triangle into 4 (Loop); every
/// level after multiplies by 4.
pub fn refined_face_count(cage: &PolyMesh, scheme: Scheme, level: u32) -> usize {
    if level == 0 {
        return cage.face_counts.len();
    }
    let first: usize = match scheme {
        Scheme::Loop => cage.face_counts.len().saturating_mul(4),
        _ => cage.face_counts.iter().map(|&c| c as usize).sum(),
    };
    // Saturating: a count too large for `usize` is still too large.
    first.saturating_mul(4usize.saturating_pow(level - 1))
}

#[cfg(test)]
#[cfg(feature = "opensubdiv")]
mod tests;
#[cfg(test)]
#[cfg(feature = "opensubdiv")]
mod tests_guard;
#[cfg(test)]
#[cfg(not(feature = "opensubdiv"))]
mod tests_off;
#[cfg(test)]
#[cfg(feature = "opensubdiv")]
mod tests_refine;
