//! The bridge to Pixar's OpenSubdiv (through `opensubdiv-petite`): topology refiners built from a
//! [`SubdivMesh`], and uniform refinement.
//!
//! Only the parts DESIGN §7 lists as working are used: `TopologyRefiner` with uniform
//! refinement, `PrimvarRefiner` and the Bfr surface factory (in [`crate::limit`]);
//! `PatchTable::evaluate_*` and `PatchMap::find_patch` are stubs in this release.

use crate::{Boundary, Corner, CreaseEdge, Scheme, SubdivError, SubdivMesh, Tags, TriangleRule};
use curvenet_geom::glam::Vec3;
use curvenet_geom::PolyMesh;
use opensubdiv_petite::far::{
    self, CreasingMethod, PrimvarRefiner, TopologyDescriptor, TopologyLevel, TopologyRefiner,
    TopologyRefinerOptions, TriangleSubdivision, UniformRefinementOptions,
};
use opensubdiv_petite::Index;

/// The OpenSubdiv scheme for `scheme`: `None` (the polygons) refines bilinearly, which keeps
/// planar polygons where they are.
fn osd_scheme(scheme: Scheme) -> far::Scheme {
    match scheme {
        Scheme::CatmullClark => far::Scheme::CatmullClark,
        Scheme::Loop => far::Scheme::Loop,
        Scheme::Bilinear | Scheme::None => far::Scheme::Bilinear,
    }
}

/// Checks what OpenSubdiv would otherwise panic on or reject without saying why.
pub(crate) fn check(m: &SubdivMesh) -> Result<(), SubdivError> {
    curvenet_geom::mesh::check_finite(&m.mesh.points)?;
    let n = m.mesh.points.len();
    let expected: usize = m.mesh.face_counts.iter().map(|&c| c as usize).sum();
    if expected != m.mesh.face_indices.len() {
        return Err(SubdivError::Mesh(
            curvenet_geom::MeshError::IndexCountMismatch {
                expected,
                actual: m.mesh.face_indices.len(),
            },
        ));
    }
    if let Some(at) = m.mesh.face_indices.iter().position(|&i| i as usize >= n) {
        return Err(SubdivError::Mesh(
            curvenet_geom::MeshError::IndexOutOfRange {
                at,
                index: m.mesh.face_indices[at].into(),
                points: n,
            },
        ));
    }
    if let Some(face) = m.mesh.face_counts.iter().position(|&c| c < 3) {
        return Err(SubdivError::Mesh(curvenet_geom::MeshError::FaceTooSmall {
            face,
            count: m.mesh.face_counts[face].into(),
        }));
    }
    if m.scheme == Scheme::Loop {
        if let Some(face) = m.mesh.face_counts.iter().position(|&c| c != 3) {
            return Err(SubdivError::LoopNeedsTriangles {
                face,
                count: m.mesh.face_counts[face] as usize,
            });
        }
    }
    let bad_crease = m
        .tags
        .creases
        .iter()
        .find(|c| c.vertices.iter().any(|&v| v as usize >= n));
    let bad_corner = m.tags.corners.iter().find(|c| c.vertex as usize >= n);
    if bad_crease.is_some() || bad_corner.is_some() {
        return Err(SubdivError::TagOutOfRange { points: n });
    }
    if m.mesh.face_counts.is_empty() {
        return Err(SubdivError::Empty);
    }
    Ok(())
}

/// A refiner for `m` (checked with [`check`] first).
pub(crate) fn refiner(m: &SubdivMesh) -> Result<TopologyRefiner, SubdivError> {
    check(m)?;
    let n = m.mesh.points.len();
    let mut descriptor = TopologyDescriptor::new(n, &m.mesh.face_counts, &m.mesh.face_indices)
        .map_err(|e| SubdivError::OpenSubdiv(e.to_string()))?;
    // The descriptor borrows these for as long as it lives.
    let crease_pairs: Vec<u32> = m.tags.creases.iter().flat_map(|c| c.vertices).collect();
    let crease_weights: Vec<f32> = m.tags.creases.iter().map(|c| c.sharpness).collect();
    let corner_vertices: Vec<u32> = m.tags.corners.iter().map(|c| c.vertex).collect();
    let corner_weights: Vec<f32> = m.tags.corners.iter().map(|c| c.sharpness).collect();
    if !crease_weights.is_empty() {
        descriptor.creases(&crease_pairs, &crease_weights);
    }
    if !corner_weights.is_empty() {
        descriptor.corners(&corner_vertices, &corner_weights);
    }
    let options = TopologyRefinerOptions {
        scheme: osd_scheme(m.scheme),
        boundary_interpolation: match m.tags.boundary {
            Boundary::None => None,
            Boundary::EdgeOnly => Some(far::BoundaryInterpolation::EdgeOnly),
            Boundary::EdgeAndCorner => Some(far::BoundaryInterpolation::EdgeAndCorner),
        },
        face_varying_linear_interpolation: None,
        // USD names no creasing method; Pixar's renderers use OpenSubdiv's default.
        creasing_method: CreasingMethod::Uniform,
        triangle_subdivision: match m.tags.triangle_rule {
            TriangleRule::CatmullClark => TriangleSubdivision::CatmullClark,
            TriangleRule::Smooth => TriangleSubdivision::Smooth,
        },
    };
    TopologyRefiner::new(descriptor, options).map_err(|e| {
        SubdivError::OpenSubdiv(format!(
            "{e} (OpenSubdiv rejected the topology: non-manifold or degenerate faces?)"
        ))
    })
}

/// The polygons of `level` with the point positions `points` (flat xyz).
fn level_mesh(level: &TopologyLevel<'_>, points: &[f32]) -> Result<PolyMesh, SubdivError> {
    let mut face_counts = Vec::with_capacity(level.face_count());
    let mut face_indices = Vec::with_capacity(level.face_vertex_count());
    for f in 0..level.face_count() {
        let vs = level
            .face_vertices(Index::from(f))
            .ok_or_else(|| SubdivError::OpenSubdiv(format!("refined face {f} has no vertices")))?;
        face_counts.push(vs.len() as u32);
        face_indices.extend(vs.iter().map(|v| v.0));
    }
    let points = points
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    Ok(PolyMesh {
        points,
        face_counts,
        face_indices,
    })
}

/// The sharp features of refined `level`, as tags for the refined mesh: OpenSubdiv's own
/// sharpness of every edge and vertex at that level (each level takes one off a semi-sharp
/// value), so that the refined mesh has the same limit surface as the cage. Boundary edges and
/// the corners `edgeAndCorner` makes sharp are left out: the boundary rule implies them.
fn level_tags(level: &TopologyLevel<'_>, tags: &Tags) -> Tags {
    let mut creases = Vec::new();
    for e in 0..level.edge_count() {
        let e = Index::from(e);
        let s = level.edge_sharpness(e);
        if s > 0.0 && !level.is_edge_boundary(e) {
            if let Some(&[a, b]) = level.edge_vertices(e) {
                creases.push(CreaseEdge {
                    vertices: [a.0, b.0],
                    sharpness: s,
                });
            }
        }
    }
    let mut corners = Vec::new();
    for v in 0..level.vertex_count() {
        let vi = Index::from(v);
        let s = level.vertex_sharpness(vi);
        let implied = tags.boundary == Boundary::EdgeAndCorner
            && level.is_vertex_boundary(vi)
            && level.vertex_faces(vi).is_some_and(|f| f.len() == 1);
        if s > 0.0 && !implied {
            corners.push(Corner {
                vertex: v as u32,
                sharpness: s,
            });
        }
    }
    Tags {
        creases,
        corners,
        ..tags.clone()
    }
}

/// Refines `m` uniformly `level` times: the refiner (kept to refine more vertex data over the
/// same topology), the refined mesh, and the cage face each refined face lies in.
pub(crate) fn refine(
    m: &SubdivMesh,
    level: u32,
) -> Result<(TopologyRefiner, SubdivMesh, Vec<u32>), SubdivError> {
    let mut refiner = refiner(m)?;
    if level == 0 {
        let faces = (0..m.mesh.face_counts.len() as u32).collect();
        return Ok((refiner, m.clone(), faces));
    }
    refiner.refine_uniform(UniformRefinementOptions {
        refinement_level: level as usize,
        order_vertices_from_faces_first: true,
        full_topology_in_last_level: true,
    });
    let cage: Vec<f32> = m.mesh.points.iter().flat_map(|p| p.to_array()).collect();
    let points = interpolate(&refiner, level, 3, cage, false)?;
    let mut cage_faces: Vec<u32> = (0..m.mesh.face_counts.len() as u32).collect();
    for l in 1..=level as usize {
        let lv = refiner
            .level(l)
            .ok_or_else(|| SubdivError::OpenSubdiv(format!("no refined level {l}")))?;
        cage_faces = (0..lv.face_count())
            .map(|f| {
                let parent = lv.face_parent_face(Index::from(f)).0 as usize;
                cage_faces.get(parent).copied().unwrap_or(0)
            })
            .collect();
    }
    let last = refiner
        .level(level as usize)
        .ok_or_else(|| SubdivError::OpenSubdiv(format!("no refined level {level}")))?;
    let refined = SubdivMesh {
        mesh: level_mesh(&last, &points)?,
        scheme: m.scheme,
        tags: level_tags(&last, &m.tags),
    };
    Ok((refiner, refined, cage_faces))
}

/// Per-vertex data (`width` floats per cage vertex) carried through every level of `refiner`
/// up to `level`: with the scheme's vertex weights, or with `varying` the linear ones (what
/// USD's `varying` interpolation means).
pub(crate) fn interpolate(
    refiner: &TopologyRefiner,
    level: u32,
    width: usize,
    mut data: Vec<f32>,
    varying: bool,
) -> Result<Vec<f32>, SubdivError> {
    if level == 0 || width == 0 {
        return Ok(data);
    }
    let primvars =
        PrimvarRefiner::new(refiner).map_err(|e| SubdivError::OpenSubdiv(e.to_string()))?;
    for l in 1..=level as usize {
        let step = match varying {
            false => primvars.interpolate(l, width, &data),
            true => primvars.interpolate_varying(l, width, &data),
        };
        data = step.ok_or_else(|| {
            SubdivError::OpenSubdiv(format!("refinement stopped before level {l}"))
        })?;
    }
    Ok(data)
}

/// [`refine`] without the refiner.
pub(crate) fn refine_uniform(
    m: &SubdivMesh,
    level: u32,
) -> Result<(SubdivMesh, Vec<u32>), SubdivError> {
    let (_, refined, cage_faces) = refine(m, level)?;
    Ok((refined, cage_faces))
}
