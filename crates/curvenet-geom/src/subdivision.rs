//! The subdivision description of a mesh, as plain data: scheme, boundary rule and creases.
//!
//! USD authors creases as *chains*: `creaseIndices` lists the vertices of every crease one after
//! another, `creaseLengths` how many vertices each has, and `creaseSharpnesses` one value per
//! crease or one per crease edge. OpenSubdiv wants edges. [`Tags::from_chains`] expands the
//! chains into edges and checks every array, saying which one is wrong ([`TagArray`]) so the
//! reader can name the property.
//!
//! This is the description only; refinement and limit surfaces are `curvenet-subdiv`'s.

use crate::PolyMesh;

/// Sharpness at which OpenSubdiv (and USD) treat a crease or corner as infinitely sharp.
pub const INFINITELY_SHARP: f32 = 10.0;

/// USD's `subdivisionScheme`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scheme {
    /// USD's fallback: the surface a renderer shows is the Catmull-Clark limit surface.
    #[default]
    CatmullClark,
    /// Loop subdivision; every face must be a triangle.
    Loop,
    /// Bilinear subdivision: flat (ruled) patches through the cage's quads.
    Bilinear,
    /// The polygons themselves.
    None,
}

/// USD's `interpolateBoundary`: how the limit surface treats the mesh's boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Boundary {
    /// Faces on the boundary have no limit surface.
    None,
    /// The boundary is a smooth B-spline curve through the boundary vertices' limits.
    EdgeOnly,
    /// As `EdgeOnly`, and corners (vertices of a single face) are interpolated. USD's fallback.
    #[default]
    EdgeAndCorner,
}

/// USD's `triangleSubdivisionRule` (Catmull-Clark only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TriangleRule {
    #[default]
    CatmullClark,
    /// Pixar's modified weights that keep triangles rounder.
    Smooth,
}

/// One sharp or semi-sharp edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CreaseEdge {
    pub vertices: [u32; 2],
    /// 0 is smooth; [`INFINITELY_SHARP`] (or more) is a hard crease.
    pub sharpness: f32,
}

/// One sharp or semi-sharp vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    pub vertex: u32,
    pub sharpness: f32,
}

/// Everything besides the polygons that shapes a mesh's limit surface.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Tags {
    pub boundary: Boundary,
    pub triangle_rule: TriangleRule,
    pub creases: Vec<CreaseEdge>,
    pub corners: Vec<Corner>,
}

/// A control mesh with its subdivision description.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SubdivMesh {
    pub mesh: PolyMesh,
    pub scheme: Scheme,
    pub tags: Tags,
}

/// Which USD array a crease or corner problem is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TagArray {
    CreaseIndices,
    CreaseLengths,
    CreaseSharpnesses,
    CornerIndices,
    CornerSharpnesses,
}

/// A malformed crease or corner array.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct TagError {
    pub array: TagArray,
    pub message: String,
}

fn tag_err(array: TagArray, message: impl Into<String>) -> TagError {
    TagError {
        array,
        message: message.into(),
    }
}

fn vertex(array: TagArray, at: usize, v: i32, points: usize) -> Result<u32, TagError> {
    if v < 0 || v as usize >= points {
        return Err(tag_err(
            array,
            format!("element {at} = {v} is out of range for {points} points"),
        ));
    }
    Ok(v as u32)
}

fn sharpness(array: TagArray, at: usize, s: f32) -> Result<f32, TagError> {
    if !s.is_finite() {
        return Err(tag_err(array, format!("element {at} is not finite ({s})")));
    }
    // Negative sharpness means "smooth" to OpenSubdiv; keep it out of the data.
    Ok(s.max(0.0))
}

impl Tags {
    /// Expands USD's crease chains and corner lists for a mesh of `points` points, checking that
    /// every index is a point, every chain has at least two vertices, the lengths add up, and
    /// the sharpnesses are finite and one per crease or one per crease edge.
    pub fn from_chains(
        points: usize,
        crease_indices: &[i32],
        crease_lengths: &[i32],
        crease_sharpnesses: &[f32],
        corner_indices: &[i32],
        corner_sharpnesses: &[f32],
    ) -> Result<(Vec<CreaseEdge>, Vec<Corner>), TagError> {
        use TagArray::*;
        let mut total = 0usize;
        let mut edges = 0usize;
        for (i, &n) in crease_lengths.iter().enumerate() {
            if n < 2 {
                return Err(tag_err(
                    CreaseLengths,
                    format!("crease {i} has {n} vertices; a crease needs at least 2"),
                ));
            }
            total += n as usize;
            edges += n as usize - 1;
        }
        if total != crease_indices.len() {
            return Err(tag_err(
                CreaseIndices,
                format!(
                    "creaseLengths add up to {total} but creaseIndices has {} entries",
                    crease_indices.len()
                ),
            ));
        }
        let per_crease = crease_sharpnesses.len() == crease_lengths.len();
        if !per_crease && crease_sharpnesses.len() != edges {
            return Err(tag_err(
                CreaseSharpnesses,
                format!(
                    "has {} values; it needs one per crease ({}) or one per crease edge ({edges})",
                    crease_sharpnesses.len(),
                    crease_lengths.len()
                ),
            ));
        }
        let mut creases = Vec::with_capacity(edges);
        let (mut start, mut edge) = (0usize, 0usize);
        for (c, &n) in crease_lengths.iter().enumerate() {
            let chain = &crease_indices[start..start + n as usize];
            for k in 0..chain.len() - 1 {
                let a = vertex(CreaseIndices, start + k, chain[k], points)?;
                let b = vertex(CreaseIndices, start + k + 1, chain[k + 1], points)?;
                let si = if per_crease { c } else { edge };
                let s = sharpness(CreaseSharpnesses, si, crease_sharpnesses[si])?;
                if a != b {
                    creases.push(CreaseEdge {
                        vertices: [a, b],
                        sharpness: s,
                    });
                }
                edge += 1;
            }
            start += n as usize;
        }
        if corner_indices.len() != corner_sharpnesses.len() {
            return Err(tag_err(
                CornerSharpnesses,
                format!(
                    "has {} values for {} cornerIndices",
                    corner_sharpnesses.len(),
                    corner_indices.len()
                ),
            ));
        }
        let corners = corner_indices
            .iter()
            .zip(corner_sharpnesses)
            .enumerate()
            .map(|(i, (&v, &s))| {
                Ok(Corner {
                    vertex: vertex(CornerIndices, i, v, points)?,
                    sharpness: sharpness(CornerSharpnesses, i, s)?,
                })
            })
            .collect::<Result<Vec<_>, TagError>>()?;
        Ok((creases, corners))
    }

    /// Whether nothing beyond the fallbacks is authored.
    pub fn is_default(&self) -> bool {
        *self == Tags::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_expand_to_edges_with_per_crease_or_per_edge_sharpness() {
        let (c, k) =
            Tags::from_chains(6, &[0, 1, 2, 3, 4], &[3, 2], &[2.0, 10.0], &[5], &[3.0]).unwrap();
        let pairs: Vec<_> = c.iter().map(|e| (e.vertices, e.sharpness)).collect();
        assert_eq!(pairs, vec![([0, 1], 2.0), ([1, 2], 2.0), ([3, 4], 10.0)]);
        assert_eq!(
            k,
            vec![Corner {
                vertex: 5,
                sharpness: 3.0
            }]
        );
        let (c, _) =
            Tags::from_chains(6, &[0, 1, 2, 3, 4], &[3, 2], &[1.0, 2.0, 3.0], &[], &[]).unwrap();
        let s: Vec<f32> = c.iter().map(|e| e.sharpness).collect();
        assert_eq!(s, vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn malformed_arrays_name_the_array() {
        let err = |r: Result<_, TagError>| r.unwrap_err().array;
        assert_eq!(
            err(Tags::from_chains(4, &[0, 1], &[3], &[1.0], &[], &[])),
            TagArray::CreaseIndices
        );
        assert_eq!(
            err(Tags::from_chains(4, &[0], &[1], &[1.0], &[], &[])),
            TagArray::CreaseLengths
        );
        assert_eq!(
            err(Tags::from_chains(4, &[0, 9], &[2], &[1.0], &[], &[])),
            TagArray::CreaseIndices
        );
        assert_eq!(
            err(Tags::from_chains(
                4,
                &[0, 1, 2],
                &[3],
                &[1.0, 2.0, 3.0],
                &[],
                &[]
            )),
            TagArray::CreaseSharpnesses
        );
        assert_eq!(
            err(Tags::from_chains(4, &[0, 1], &[2], &[f32::NAN], &[], &[])),
            TagArray::CreaseSharpnesses
        );
        assert_eq!(
            err(Tags::from_chains(4, &[], &[], &[], &[-1], &[1.0])),
            TagArray::CornerIndices
        );
        assert_eq!(
            err(Tags::from_chains(4, &[], &[], &[], &[1], &[])),
            TagArray::CornerSharpnesses
        );
        let e = Tags::from_chains(4, &[0, 9], &[2], &[1.0], &[], &[]).unwrap_err();
        assert_eq!(e.array, TagArray::CreaseIndices);
        assert!(e.message.contains("element 1 = 9"), "{e}");
    }
}
