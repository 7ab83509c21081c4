//! The bridge to Pixar's OpenSubdiv (through `opensubdiv-petite`): topology refiners built from a
//! [`SubdivMesh`], and uniform refinement.
//!
//! Only the parts DESIGN §7 lists as working are used: `TopologyRefiner` with uniform
//! refinement, `PrimvarRefiner` and the Bfr surface factory (in [`crate::limit`]);
//! `PatchTable::evaluate_*` and `PatchMap::find_patch` are stubs in this release.

use crate::{
    Boundary, Corner, CreaseEdge, Scheme, SubdivError, SubdivMesh, Tags, TriangleRule,
    MAX_REFINED_FACES, MAX_VALENCE,
};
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

/// The cage's edges, as sorted, deduplicated `min << 32 | max` vertex pairs.
pub(crate) struct Edges(Vec<u64>);

impl Edges {
    fn key(a: u32, b: u32) -> u64 {
        (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
    }

    fn of(mesh: &PolyMesh) -> Edges {
        let mut keys = Vec::with_capacity(mesh.face_indices.len());
        for vs in mesh.faces() {
            for (k, &a) in vs.iter().enumerate() {
                keys.push(Edges::key(a, vs[(k + 1) % vs.len()]));
            }
        }
        keys.sort_unstable();
        keys.dedup();
        Edges(keys)
    }

    fn contains(&self, a: u32, b: u32) -> bool {
        self.0.binary_search(&Edges::key(a, b)).is_ok()
    }
}

/// Checks everything OpenSubdiv would otherwise abort on, read out of bounds for, or reject
/// with only a line on stdout; returns the cage's edges for [`refiner`].
pub(crate) fn check(m: &SubdivMesh) -> Result<Edges, SubdivError> {
    // NaN or infinite points refine to NaN everywhere they reach; refused up front.
    curvenet_geom::mesh::check_finite(&m.mesh.points)?;
    let n = m.mesh.points.len();
    // The topology descriptor hands OpenSubdiv bare pointers: it reads sum(counts) indices,
    // and indexes its vertex tables by each of them, unchecked.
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
    // OpenSubdiv refuses a face beyond its 16-bit local indices, printing "Error: ..." on
    // stdout (where `--json` output goes) and returning no refiner.
    if let Some(face) = m
        .mesh
        .face_counts
        .iter()
        .position(|&c| c as usize > MAX_VALENCE)
    {
        return Err(SubdivError::FaceTooLarge {
            face,
            count: m.mesh.face_counts[face] as usize,
        });
    }
    if m.scheme == Scheme::Loop {
        // OpenSubdiv refuses these too, again on stdout.
        if let Some(face) = m.mesh.face_counts.iter().position(|&c| c != 3) {
            return Err(SubdivError::LoopNeedsTriangles {
                face,
                count: m.mesh.face_counts[face] as usize,
            });
        }
    }
    // `TopologyDescriptor::creases`/`corners` panic on an index out of range, and OpenSubdiv
    // itself would index its vertex table with it.
    let bad_crease = m
        .tags
        .creases
        .iter()
        .find(|c| c.vertices.iter().any(|&v| v as usize >= n));
    let bad_corner = m.tags.corners.iter().find(|c| c.vertex as usize >= n);
    if bad_crease.is_some() || bad_corner.is_some() {
        return Err(SubdivError::TagOutOfRange { points: n });
    }
    // A NaN sharpness is neither smooth nor sharp to OpenSubdiv: its crease rules blend with
    // it and every refined point it reaches turns NaN.
    if let Some(index) = m.tags.creases.iter().position(|c| c.sharpness.is_nan()) {
        return Err(SubdivError::SharpnessNaN {
            what: "crease edge",
            index,
        });
    }
    if let Some(index) = m.tags.corners.iter().position(|c| c.sharpness.is_nan()) {
        return Err(SubdivError::SharpnessNaN {
            what: "corner",
            index,
        });
    }
    // OpenSubdiv reports "no vertices" / "meshes without faces not yet supported" on stdout.
    if m.mesh.face_counts.is_empty() {
        return Err(SubdivError::Empty);
    }
    // A vertex touching more than MAX_VALENCE faces or edges is refused on stdout as well. Each
    // occurrence in a face is one vertex-face incidence to OpenSubdiv (non-manifold and
    // degenerate faces included), and each distinct edge one vertex-edge incidence.
    let edges = Edges::of(&m.mesh);
    let mut valence = vec![0usize; n];
    for &v in &m.mesh.face_indices {
        valence[v as usize] += 1;
    }
    let mut edge_valence = vec![0usize; n];
    for &e in &edges.0 {
        let (a, b) = ((e >> 32) as usize, (e & 0xffff_ffff) as usize);
        edge_valence[a] += 1;
        if b != a {
            edge_valence[b] += 1;
        }
    }
    if let Some((vertex, valence)) = valence
        .iter()
        .zip(&edge_valence)
        .map(|(&f, &e)| f.max(e))
        .enumerate()
        .find(|&(_, v)| v > MAX_VALENCE)
    {
        return Err(SubdivError::ValenceTooHigh { vertex, valence });
    }
    Ok(edges)
}

/// A refiner for `m` (checked with [`check`] first).
pub(crate) fn refiner(m: &SubdivMesh) -> Result<TopologyRefiner, SubdivError> {
    let edges = check(m)?;
    let n = m.mesh.points.len();
    let mut descriptor = TopologyDescriptor::new(n, &m.mesh.face_counts, &m.mesh.face_indices)
        .map_err(|e| SubdivError::OpenSubdiv(e.to_string()))?;
    // OpenSubdiv ignores a crease whose two vertices are not an edge of the cage (a degenerate
    // one included), printing "Warning: Edge N specified to be sharp does not exist" on stdout
    // for each; they are left out here instead, which gives the same surface.
    let creases: Vec<&CreaseEdge> = m
        .tags
        .creases
        .iter()
        .filter(|c| c.vertices[0] != c.vertices[1] && edges.contains(c.vertices[0], c.vertices[1]))
        .collect();
    // The descriptor borrows these for as long as it lives.
    let crease_pairs: Vec<u32> = creases.iter().flat_map(|c| c.vertices).collect();
    let crease_weights: Vec<f32> = creases.iter().map(|c| c.sharpness).collect();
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
    // Non-manifold topology (an edge of three or more faces, faces meeting at a vertex only,
    // repeated or degenerate faces, opposite windings, a Möbius band) is OpenSubdiv's to
    // handle: it tags such edges and vertices non-manifold and makes them sharp (tested in
    // tests_guard.rs). What is left for a null refiner is failure the checks above do not
    // foresee.
    TopologyRefiner::new(descriptor, options)
        .map_err(|e| SubdivError::OpenSubdiv(format!("{e} (OpenSubdiv rejected the topology)")))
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
    // OpenSubdiv keeps the refinement level in 4 bits (`UniformOptions::refinementLevel`: 16
    // would silently be 0, and the level lookups then fail).
    if level > crate::MAX_LEVEL {
        return Err(SubdivError::LevelTooDeep(level));
    }
    // The refiner's allocations cannot fail gracefully (`std::bad_alloc` through the C shim
    // terminates the process) and its counts are C `int`s: refuse what would not fit.
    let faces = crate::refined_face_count(&m.mesh, m.scheme, level);
    if faces > MAX_REFINED_FACES {
        return Err(SubdivError::TooManyFaces { level, faces });
    }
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
    // RefineUniform reports its own failures only on stdout; a refiner without the levels
    // asked for is caught by the level lookups below (`level` returns `None` past the last).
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

/// The widest tuple OpenSubdiv's C shim refines: `PrimvarRefiner_Interpolate` and its siblings
/// (opensubdiv-petite-sys, `c-api/far/primvar_refiner.cpp`) instantiate tuples of 1 to 4 floats
/// and call `std::terminate` on any other length, which aborts the process.
const MAX_TUPLE: usize = 4;

/// Per-vertex data (`width` floats per cage vertex) carried through every level of `refiner`
/// up to `level`: with the scheme's vertex weights, or with `varying` the linear ones (what
/// USD's `varying` interpolation means). Data wider than [`MAX_TUPLE`] is refined a few
/// channels at a time: the weights act on each channel alone, so the result is the same.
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
    // Levels from 1: `PrimvarRefiner::Interpolate` asserts `0 < level <= refinements` (the
    // assert is live in the shim's build, so level 0 would abort), and the wrapper returns
    // `None` past the refiner's last level.
    for l in 1..=level as usize {
        // The shim reads `width` floats for every vertex of the level below: a shorter buffer
        // would be read past its end.
        let below = refiner
            .level(l - 1)
            .map(|lv| lv.vertex_count())
            .ok_or_else(|| SubdivError::OpenSubdiv(format!("no refined level {}", l - 1)))?;
        if width.checked_mul(below) != Some(data.len()) {
            return Err(SubdivError::DataLength {
                expected: width.saturating_mul(below),
                actual: data.len(),
            });
        }
        data = interpolate_level(&primvars, l, width, &data, varying).ok_or_else(|| {
            SubdivError::OpenSubdiv(format!("refinement stopped before level {l}"))
        })?;
    }
    Ok(data)
}

/// One level of [`interpolate`], in groups of at most [`MAX_TUPLE`] channels.
fn interpolate_level(
    primvars: &PrimvarRefiner,
    l: usize,
    width: usize,
    data: &[f32],
    varying: bool,
) -> Option<Vec<f32>> {
    let run = |tuple: usize, source: &[f32]| match varying {
        false => primvars.interpolate(l, tuple, source),
        true => primvars.interpolate_varying(l, tuple, source),
    };
    if width <= MAX_TUPLE {
        return run(width, data);
    }
    let vertices = data.len() / width;
    let mut out: Vec<f32> = Vec::new();
    let mut first = 0;
    while first < width {
        let tuple = (width - first).min(MAX_TUPLE);
        let group: Vec<f32> = (0..vertices)
            .flat_map(|v| {
                data[v * width + first..v * width + first + tuple]
                    .iter()
                    .copied()
            })
            .collect();
        let refined = run(tuple, &group)?;
        let n = refined.len() / tuple;
        if out.is_empty() {
            out = vec![0.0; n * width];
        }
        for v in 0..n {
            out[v * width + first..v * width + first + tuple]
                .copy_from_slice(&refined[v * tuple..(v + 1) * tuple]);
        }
        first += tuple;
    }
    Some(out)
}

/// [`refine`] without the refiner.
pub(crate) fn refine_uniform(
    m: &SubdivMesh,
    level: u32,
) -> Result<(SubdivMesh, Vec<u32>), SubdivError> {
    let (_, refined, cage_faces) = refine(m, level)?;
    Ok((refined, cage_faces))
}
