//! Closest points on the limit surface, through OpenSubdiv's Bfr surfaces.
//!
//! How a query is answered:
//!
//! 1. **Patches.** Every face of the *patch mesh* gets a Bfr surface: its exact limit patch.
//!    The patch mesh is the cage when every face is a quad (Catmull-Clark, bilinear) or a
//!    triangle (Loop), so each patch has the plain [0, 1]² (or triangle) parameterisation;
//!    otherwise it is the cage refined once by OpenSubdiv (all quads, with OpenSubdiv's own
//!    refined crease sharpness), whose limit surface is the same.
//! 2. **Tessellation.** Each patch is evaluated on an `n × n` grid of (u, v) (default 4) and
//!    triangulated; a [`Surface`] over those triangles finds the nearest tessellation point, and
//!    its barycentric (u, v) is the starting guess. Tessellation vertices lie *on* the limit
//!    surface, so the guess is already within the triangles' sag of it.
//! 3. **Polish.** Gauss-Newton on `|S(u, v) − p|²` inside the patch, with step halving so the
//!    distance never grows, clamped to the patch's domain; derivatives are second-order finite
//!    differences of Bfr positions (the wrapper exposes positions only). If the answer sits on
//!    the patch's border, the patches sharing a vertex with it are tried too, from their own
//!    nearest tessellation vertex, and the nearest answer wins.
//!
//! Accuracy (tested): on regular patches positions are exact up to `f32` rounding — the
//! closed-form bicubic B-spline patch to 1e-5, with normals to 1e-6 — and a polished point is
//! 1e-5 from the foot of the query along the closed-form normal. Against a level-6 refinement
//! distances agree to 2e-3 of a size-2 cube (the refinement's own offset from the limit).
//! Irregular patches are Bfr's approximation (see the approximation levels in
//! [`LimitSurface::new`]); at an extraordinary vertex itself the normal is good to about 1°.

use crate::{osd, LimitOptions, LimitPoint, Scheme, SubdivError, SubdivMesh};
use curvenet_geom::glam::{DVec2, DVec3, Vec3};
use curvenet_geom::{ExactPoint, ExactSurface, PolyMesh, Surface, SurfacePoint};
use opensubdiv_petite::bfr::{Surface as BfrSurface, SurfaceFactory};
use opensubdiv_petite::Index;
use std::sync::Arc;

/// Finite-difference step in (u, v). Bfr evaluates in `f32`, so a derivative's rounding error is
/// about 1e-7 × the coordinates' size / h, and its truncation error h²/6 of the third
/// derivative; 1e-2 keeps both near 1e-5 relative for a patch of unit size (a smaller step,
/// 2e-3, measured 10× worse). A derivative error ε moves the polished point along the surface by
/// about ε × its distance from the query.
const H: f64 = 1e-2;

/// The limit patches of a mesh, and what maps the tessellation back onto them.
pub(crate) struct Patches {
    points: Vec<[f32; 3]>,
    /// One per patch face; `None` for a face without a limit surface (`interpolateBoundary =
    /// none` on the boundary).
    surfaces: Vec<Option<BfrSurface>>,
    /// Patches are triangles (Loop) rather than quads.
    triangles: bool,
    /// The cage face of each patch face.
    cage_faces: Vec<u32>,
    /// Patch faces around each patch-mesh vertex, and each patch face's vertices.
    vertex_faces: Vec<Vec<u32>>,
    face_vertices: Vec<Vec<u32>>,
    /// Tessellation triangle → patch face and the (u, v) of its corners.
    tri_face: Vec<u32>,
    tri_uv: Vec<[[f32; 2]; 3]>,
    /// Tessellation vertices of patch face `f`: `tess_starts[f]..tess_starts[f + 1]`, with their
    /// positions and (u, v).
    tess_starts: Vec<usize>,
    tess_points: Vec<Vec3>,
    tess_uv: Vec<[f32; 2]>,
    cage_local_edge: Vec<f32>,
    cage_area: Vec<f32>,
    cage_mean_edge: f32,
}

impl std::fmt::Debug for Patches {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Patches")
            .field("patches", &self.surfaces.len())
            .field("triangles", &self.triangles)
            .field("tessellation_triangles", &self.tri_face.len())
            .finish()
    }
}

/// The limit surface of a subdivision mesh, for closest-point queries.
#[derive(Clone, Debug)]
pub struct LimitSurface {
    patches: Arc<Patches>,
    surface: Surface,
}

fn inside(triangles: bool, uv: DVec2) -> bool {
    let ok = uv.x >= 0.0 && uv.y >= 0.0;
    if triangles {
        ok && uv.x + uv.y <= 1.0
    } else {
        ok && uv.x <= 1.0 && uv.y <= 1.0
    }
}

fn clamp_domain(triangles: bool, uv: DVec2) -> DVec2 {
    let mut c = uv.clamp(DVec2::ZERO, DVec2::ONE);
    if triangles && c.x + c.y > 1.0 {
        let d = (c.x + c.y - 1.0) / 2.0;
        c = (c - DVec2::splat(d)).clamp(DVec2::ZERO, DVec2::ONE);
        let s = c.x + c.y;
        if s > 1.0 {
            c /= s;
        }
    }
    c
}

fn on_border(triangles: bool, uv: DVec2) -> bool {
    // Generous: Gauss-Newton creeping along a border can stall just short of it.
    let e = 1e-3;
    uv.x <= e
        || uv.y <= e
        || if triangles {
            uv.x + uv.y >= 1.0 - e
        } else {
            uv.x >= 1.0 - e || uv.y >= 1.0 - e
        }
}

impl Patches {
    fn eval(&self, face: usize, uv: DVec2) -> Option<DVec3> {
        // Bfr finds the sub-patch of an irregular patch by halving (u, v) down its quadtree and
        // assumes the point is in the patch's domain: outside it, it extrapolates whichever
        // sub-patch the halving lands in (and, for an n-gon's sub-faces, would index past its
        // tables; see `LimitSurface::new`). Every caller keeps (u, v) in the domain (clamped,
        // or checked by `inside`); this refuses what is not, NaN included, with a little slack
        // for the rounding of `clamp_domain`.
        let e = 1e-6;
        let ok = uv.x >= -e
            && uv.y >= -e
            && if self.triangles {
                uv.x + uv.y <= 1.0 + e
            } else {
                uv.x <= 1.0 + e && uv.y <= 1.0 + e
            };
        if !ok {
            return None;
        }
        // `get`: a face out of range has no surface. `points` is the patch mesh's own, so every
        // control-point index the surface reads from it is in range.
        let s = self.surfaces.get(face)?.as_ref()?;
        let p = s
            .evaluate_position(uv.x as f32, uv.y as f32, &self.points)
            .ok()?;
        let p = DVec3::new(p[0].into(), p[1].into(), p[2].into());
        p.is_finite().then_some(p)
    }

    /// One partial derivative by a second-order stencil that stays inside the domain.
    fn partial(&self, face: usize, uv: DVec2, dir: DVec2, at: DVec3) -> Option<DVec3> {
        let t = self.triangles;
        let (a, b) = (uv - dir * H, uv + dir * H);
        if inside(t, a) && inside(t, b) {
            return Some((self.eval(face, b)? - self.eval(face, a)?) / (2.0 * H));
        }
        let (f1, f2) = (uv + dir * H, uv + dir * (2.0 * H));
        if inside(t, f2) {
            return Some(
                (-3.0 * at + 4.0 * self.eval(face, f1)? - self.eval(face, f2)?) / (2.0 * H),
            );
        }
        let (b1, b2) = (uv - dir * H, uv - dir * (2.0 * H));
        if inside(t, b2) {
            return Some(
                (3.0 * at - 4.0 * self.eval(face, b1)? + self.eval(face, b2)?) / (2.0 * H),
            );
        }
        None
    }

    /// Position and first derivatives at `uv`. At a triangle's (0, 1) corner no u stencil fits;
    /// the derivatives are then taken a few steps towards the centre (an O(h) shift).
    fn eval_d(&self, face: usize, uv: DVec2) -> Option<(DVec3, DVec3, DVec3)> {
        let s = self.eval(face, uv)?;
        let du = self.partial(face, uv, DVec2::X, s);
        let dv = self.partial(face, uv, DVec2::Y, s);
        match (du, dv) {
            (Some(du), Some(dv)) => Some((s, du, dv)),
            _ => {
                let centre = if self.triangles {
                    DVec2::splat(1.0 / 3.0)
                } else {
                    DVec2::splat(0.5)
                };
                let q = uv + (centre - uv).normalize_or_zero() * (4.0 * H);
                let sq = self.eval(face, q)?;
                Some((
                    s,
                    self.partial(face, q, DVec2::X, sq)?,
                    self.partial(face, q, DVec2::Y, sq)?,
                ))
            }
        }
    }

    /// Gauss-Newton from `uv` towards the point of patch `face` nearest to `p`.
    fn solve(&self, face: usize, uv: DVec2, p: DVec3) -> Option<(DVec2, DVec3, DVec3)> {
        let t = self.triangles;
        let mut uv = clamp_domain(t, uv);
        let (mut s, mut su, mut sv) = self.eval_d(face, uv)?;
        for _ in 0..20 {
            let r = p - s;
            let (a, b, c) = (su.dot(su), su.dot(sv), sv.dot(sv));
            let (g1, g2) = (su.dot(r), sv.dot(r));
            let det = a * c - b * b;
            // Also stops on NaN.
            if det.partial_cmp(&(1e-30 * a * c)) != Some(std::cmp::Ordering::Greater) {
                break;
            }
            let full = DVec2::new(c * g1 - b * g2, a * g2 - b * g1) / det;
            // On a border with the step pointing out, Newton in the border's direction alone
            // (an active set), so the answer slides along the border instead of stalling.
            let e = 1e-9;
            let out_u = (uv.x <= e && full.x < 0.0) || (!t && uv.x >= 1.0 - e && full.x > 0.0);
            let out_v = (uv.y <= e && full.y < 0.0) || (!t && uv.y >= 1.0 - e && full.y > 0.0);
            let out_w = t && uv.x + uv.y >= 1.0 - e && full.x + full.y > 0.0;
            let mut step = match (out_u, out_v, out_w) {
                (false, false, false) => full,
                (true, false, false) => DVec2::new(0.0, g2 / c),
                (false, true, false) => DVec2::new(g1 / a, 0.0),
                (false, false, true) => {
                    let w = DVec2::new(1.0, -1.0);
                    let jw = su - sv;
                    w * (jw.dot(r) / jw.length_squared().max(1e-30))
                }
                _ => break,
            };
            // Never jump further than half a patch: the guess is close, a long step is a
            // linearisation gone wrong.
            if step.length() > 0.5 {
                step *= 0.5 / step.length();
            }
            let d0 = r.length_squared();
            let mut moved = false;
            for _ in 0..6 {
                let next = clamp_domain(t, uv + step);
                if (next - uv).length() < 1e-7 {
                    break;
                }
                let sn = self.eval(face, next)?;
                if (p - sn).length_squared() <= d0 {
                    uv = next;
                    moved = true;
                    break;
                }
                step *= 0.5;
            }
            if !moved {
                break;
            }
            (s, su, sv) = self.eval_d(face, uv)?;
        }
        let n = su.cross(sv).try_normalize()?;
        Some((uv, s, n))
    }

    /// The nearest limit point to `p`, from tessellation triangle `tri` at `barycentric`.
    fn closest_from(&self, p: Vec3, tri: usize, barycentric: [f32; 3]) -> Option<LimitPoint> {
        let face = *self.tri_face.get(tri)? as usize;
        let uv0: DVec2 = (0..3)
            .map(|k| DVec2::from(self.tri_uv[tri][k].map(f64::from)) * f64::from(barycentric[k]))
            .sum();
        let pd = p.as_dvec3();
        let mut best = self
            .solve(face, uv0, pd)
            .map(|(uv, s, n)| (face, uv, s, n))?;
        if on_border(self.triangles, best.1) {
            // The nearest point may be on a neighbouring patch.
            let mut around: Vec<u32> = self.face_vertices[face]
                .iter()
                .flat_map(|&v| self.vertex_faces[v as usize].iter().copied())
                .filter(|&g| g as usize != face)
                .collect();
            around.sort_unstable();
            around.dedup();
            for g in around {
                let g = g as usize;
                let range = self.tess_starts[g]..self.tess_starts[g + 1];
                let Some(k) = range.clone().min_by(|&a, &b| {
                    self.tess_points[a]
                        .distance_squared(p)
                        .total_cmp(&self.tess_points[b].distance_squared(p))
                }) else {
                    continue;
                };
                let start = DVec2::from(self.tess_uv[k].map(f64::from));
                if let Some((uv, s, n)) = self.solve(g, start, pd) {
                    if s.distance_squared(pd) < best.2.distance_squared(pd) {
                        best = (g, uv, s, n);
                    }
                }
            }
        }
        let (face, uv, s, n) = best;
        let position = s.as_vec3();
        Some(LimitPoint {
            position,
            normal: n.as_vec3(),
            distance: p.distance(position),
            cage_face: self.cage_faces[face] as usize,
            patch_face: face,
            uv: uv.as_vec2().to_array(),
        })
    }
}

impl ExactSurface for Patches {
    fn project(&self, query: Vec3, near: &SurfacePoint) -> Option<ExactPoint> {
        let at = self.closest_from(query, near.face, near.barycentric)?;
        Some(ExactPoint {
            position: at.position,
            normal: at.normal,
        })
    }

    fn local_edge_length(&self, face: usize) -> Option<f32> {
        let patch = *self.tri_face.get(face)? as usize;
        self.cage_local_edge
            .get(self.cage_faces[patch] as usize)
            .copied()
    }

    fn face_area(&self, face: usize) -> Option<f32> {
        let patch = *self.tri_face.get(face)? as usize;
        self.cage_area.get(self.cage_faces[patch] as usize).copied()
    }

    fn mean_edge_length(&self) -> f32 {
        self.cage_mean_edge
    }
}

/// The patch mesh (see the module docs) and the cage face of each of its faces.
fn patch_mesh(m: &SubdivMesh) -> Result<(SubdivMesh, Vec<u32>), SubdivError> {
    let arity = if m.scheme == Scheme::Loop { 3 } else { 4 };
    if m.mesh.face_counts.iter().all(|&c| c == arity) {
        osd::check(m)?;
        Ok((m.clone(), (0..m.mesh.face_counts.len() as u32).collect()))
    } else {
        osd::refine_uniform(m, 1)
    }
}

impl LimitSurface {
    /// Prepares the limit surface of `m` for queries. `m.scheme` must subdivide
    /// (catmullClark, loop or bilinear); for `none` the cage is the surface, and this is an
    /// error ([`SubdivError::NotSubdivided`]).
    pub fn new(m: &SubdivMesh, options: &LimitOptions) -> Result<LimitSurface, SubdivError> {
        if m.scheme == Scheme::None {
            return Err(SubdivError::NotSubdivided);
        }
        let cage = Surface::new(&m.mesh)?;
        let nc = m.mesh.face_counts.len();
        let cage_local_edge = (0..nc)
            .map(|f| cage.local_edge_length(f).unwrap_or(cage.mean_edge_length()))
            .collect();
        let cage_area = (0..nc).map(|f| cage.face_area(f).unwrap_or(0.0)).collect();
        let cage_mean_edge = cage.mean_edge_length();
        drop(cage);

        let (base, cage_faces) = patch_mesh(m)?;
        // Every patch is a quad (a triangle for Loop), so no Bfr surface is parameterised by
        // sub-faces: for an n-gon's, Bfr picks the sub-face from (u, v) and an out-of-range
        // one indexes past its tables. `patch_mesh` makes it so; this keeps it so.
        let arity = if m.scheme == Scheme::Loop { 3 } else { 4 };
        if let Some(f) = base.mesh.face_counts.iter().position(|&c| c != arity) {
            return Err(SubdivError::OpenSubdiv(format!(
                "patch face {f} has {} vertices, not {arity}",
                base.mesh.face_counts[f]
            )));
        }
        let refiner = osd::refiner(&base)?;
        // Bfr refines irregular patches (extraordinary vertices; sharp features) this many
        // times before approximating what is left. OpenSubdiv's default of 2 for sharp
        // features put the limit 2.4e-3 (of a size-2 cube) off near a semi-sharp crease,
        // measured against the same limit computed from the level-1 refinement; 6 and 6 agree
        // to 1.5e-4 at worst (next to extraordinary vertices). Deeper (8) puts the patch
        // corners at extraordinary vertices out of reach of the finite-difference step.
        let factory = SurfaceFactory::new(&refiner, 6, 6)
            .map_err(|e| SubdivError::OpenSubdiv(e.to_string()))?;
        let nf = base.mesh.face_counts.len();
        // Bfr surfaces carry their own control-point indices and patch data, so they outlive
        // the factory and refiner, which are not `Send`.
        // Faces 0..nf of the refiner's base level: `InitVertexSurface` does not check the index.
        let surfaces: Vec<Option<BfrSurface>> = (0..nf)
            .map(|f| {
                factory
                    .init_vertex_surface(Index::from(f))
                    .ok()
                    .filter(|s| s.is_valid())
            })
            .collect();
        drop(factory);
        drop(refiner);

        let mut vertex_faces = vec![Vec::new(); base.mesh.points.len()];
        let mut face_vertices = Vec::with_capacity(nf);
        for (f, vs) in base.mesh.faces().enumerate() {
            for &v in vs {
                vertex_faces[v as usize].push(f as u32);
            }
            face_vertices.push(vs.to_vec());
        }
        let triangles = m.scheme == Scheme::Loop;
        let mut patches = Patches {
            points: base.mesh.points.iter().map(|p| p.to_array()).collect(),
            surfaces,
            triangles,
            cage_faces,
            vertex_faces,
            face_vertices,
            tri_face: Vec::new(),
            tri_uv: Vec::new(),
            tess_starts: vec![0],
            tess_points: Vec::new(),
            tess_uv: Vec::new(),
            cage_local_edge,
            cage_area,
            cage_mean_edge,
        };
        let tess = tessellate(&mut patches, options.tessellation.max(1));
        if tess.face_counts.is_empty() {
            return Err(SubdivError::NoLimitSurface);
        }
        let patches = Arc::new(patches);
        let surface = Surface::with_exact(&tess, patches.clone())?;
        Ok(LimitSurface { patches, surface })
    }

    /// The limit surface's closest point to `p`.
    pub fn closest(&self, p: Vec3) -> Result<LimitPoint, SubdivError> {
        let near = self.surface.closest_on_tessellation(p)?;
        self.patches
            .closest_from(p, near.face, near.barycentric)
            .ok_or(SubdivError::Evaluation { face: near.face })
    }

    /// The limit position and unit normal at (u, v) of patch face `face`.
    pub fn evaluate(&self, face: usize, u: f32, v: f32) -> Result<(Vec3, Vec3), SubdivError> {
        let uv = DVec2::new(u.into(), v.into());
        let err = SubdivError::Evaluation { face };
        // (u, v) outside the patch (NaN included) is an error, not a point Bfr extrapolates
        // to; a face out of range has no surface (`Patches::eval`).
        if !inside(self.patches.triangles, uv) {
            return Err(err);
        }
        let (s, su, sv) = self.patches.eval_d(face, uv).ok_or(err.clone())?;
        let n = su.cross(sv).try_normalize().ok_or(err)?;
        Ok((s.as_vec3(), n.as_vec3()))
    }

    /// The patch mesh's faces: the cage's, or its level-1 refinement's (module docs).
    pub fn num_patches(&self) -> usize {
        self.patches.surfaces.len()
    }

    /// The surface the authoring operations take: the tessellation, with every closest point
    /// polished onto the limit surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    pub fn into_surface(self) -> Surface {
        self.surface
    }
}

/// Evaluates every patch on its (u, v) grid; returns the triangles as a mesh.
fn tessellate(p: &mut Patches, n: u32) -> PolyMesh {
    let mut mesh = PolyMesh::default();
    let grid: Vec<[u32; 2]> = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| [i, j]))
        .filter(|&[i, j]| !p.triangles || i + j <= n)
        .collect();
    let index_of = |i: u32, j: u32| grid.iter().position(|&g| g == [i, j]).unwrap_or(0);
    // Triangles wind like the patch: u along the face's first edge, v towards its last vertex,
    // so they face the way the cage's polygon does.
    let mut cells: Vec<[usize; 3]> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, d) = (index_of(i, j), index_of(i + 1, j), index_of(i, j + 1));
            if !p.triangles {
                let c = index_of(i + 1, j + 1);
                cells.push([a, b, c]);
                cells.push([a, c, d]);
            } else if i + j < n {
                cells.push([a, b, d]);
                if i + j + 1 < n {
                    cells.push([b, index_of(i + 1, j + 1), d]);
                }
            }
        }
    }
    let nf = p.surfaces.len();
    for f in 0..nf {
        let base = mesh.points.len() as u32;
        let mut ok = p.surfaces[f].is_some();
        let mut pts = Vec::with_capacity(grid.len());
        let mut uvs = Vec::with_capacity(grid.len());
        if ok {
            for &[i, j] in &grid {
                let uv = [i as f32 / n as f32, j as f32 / n as f32];
                match p.eval(f, DVec2::new(uv[0].into(), uv[1].into())) {
                    Some(q) => {
                        pts.push(q.as_vec3());
                        uvs.push(uv);
                    }
                    None => {
                        ok = false;
                        break;
                    }
                }
            }
        }
        if ok {
            for cell in &cells {
                mesh.face_counts.push(3);
                mesh.face_indices.extend(cell.map(|k| base + k as u32));
                p.tri_face.push(f as u32);
                p.tri_uv.push(cell.map(|k| uvs[k]));
            }
            mesh.points.extend_from_slice(&pts);
            p.tess_points.extend_from_slice(&pts);
            p.tess_uv.extend_from_slice(&uvs);
        }
        p.tess_starts.push(p.tess_points.len());
    }
    mesh
}
