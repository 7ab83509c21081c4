//! Input faces prepared for cutting (their planes, convexity, planarity) and the mesh's edge and
//! vertex adjacency.

use super::{CutError, PLANARITY_RATIO};
use curvenet_geom::mesh::PolyMesh;
use glam::{DVec2, DVec3};

/// A face's plane: origin, orthonormal axes `u`, `v` with `u × v = normal` (its winding's normal).
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    pub origin: DVec3,
    pub u: DVec3,
    pub v: DVec3,
}

impl Frame {
    pub fn to2(&self, p: DVec3) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.u), d.dot(self.v))
    }
}

/// An input face prepared for tracing.
#[derive(Clone, Debug)]
pub(super) struct FaceGeom {
    pub verts: Vec<u32>,
    pub p3: Vec<DVec3>,
    pub p2: Vec<DVec2>,
    pub frame: Option<Frame>,
    pub convex: bool,
    pub planar: bool,
}

impl FaceGeom {
    pub fn new(verts: &[u32], points: &[DVec3]) -> FaceGeom {
        let p3: Vec<DVec3> = verts
            .iter()
            .map(|&v| points.get(v as usize).copied().unwrap_or(DVec3::ZERO))
            .collect();
        let n = p3.len().max(1) as f64;
        let origin = p3.iter().copied().sum::<DVec3>() / n;
        let mut normal = DVec3::ZERO;
        let mut longest = (0.0, DVec3::ZERO);
        for (k, a) in p3.iter().enumerate() {
            let b = p3[(k + 1) % p3.len()];
            normal += (*a - origin).cross(b - origin);
            let e = b - *a;
            if e.length_squared() > longest.0 {
                longest = (e.length_squared(), e);
            }
        }
        let frame = normal.try_normalize().and_then(|nn| {
            let u = (longest.1 - nn * longest.1.dot(nn)).try_normalize()?;
            Some(Frame {
                origin,
                u,
                v: nn.cross(u),
            })
        });
        let (p2, convex, planar) = match frame {
            Some(fr) => {
                let p2: Vec<DVec2> = p3.iter().map(|p| fr.to2(*p)).collect();
                let diameter = longest.0.sqrt();
                let normal = fr.u.cross(fr.v);
                let planar = p3
                    .iter()
                    .all(|p| (*p - origin).dot(normal).abs() <= PLANARITY_RATIO * diameter);
                let m = p2.len();
                let convex = (0..m).all(|k| {
                    let (a, b, c) = (p2[k], p2[(k + 1) % m], p2[(k + 2) % m]);
                    (b - a).perp_dot(c - b) >= -1e-9 * diameter * diameter
                });
                (p2, convex, planar)
            }
            None => (Vec::new(), false, false),
        };
        FaceGeom {
            verts: verts.to_vec(),
            p3,
            p2,
            frame,
            convex,
            planar,
        }
    }

    pub fn len(&self) -> usize {
        self.verts.len()
    }

    /// The frame, if a curve may run inside the face.
    pub fn cuttable(&self, face: usize, sample: usize) -> Result<Frame, CutError> {
        let unsupported = |what| CutError::Unsupported {
            what,
            sample: Some(sample),
            face: Some(face),
        };
        let frame = self
            .frame
            .ok_or(unsupported("a curve enters a face without area"))?;
        if !self.convex {
            return Err(unsupported("a curve enters a non-convex face"));
        }
        if !self.planar {
            return Err(unsupported("a curve enters a non-planar face"));
        }
        Ok(frame)
    }

    // Slots `k` below are the face's own (k < len); the plane coordinates exist only where the
    // face has a frame, which every caller has checked.

    /// Edge k (vertex k to k + 1) in the face's plane.
    pub fn edge2(&self, k: usize) -> (DVec2, DVec2) {
        (self.p2[k], self.p2[(k + 1) % self.p2.len()])
    }

    /// Edge k in space.
    pub fn edge3(&self, k: usize) -> (DVec3, DVec3) {
        (self.p3[k], self.p3[(k + 1) % self.p3.len()])
    }

    pub fn edge_verts(&self, k: usize) -> (u32, u32) {
        (self.verts[k], self.verts[(k + 1) % self.verts.len()])
    }

    pub fn point2(&self, k: usize) -> DVec2 {
        self.p2[k]
    }
}

/// An undirected edge, lower vertex index first.
pub(super) fn edge_key(u: u32, v: u32) -> (u32, u32) {
    (u.min(v), u.max(v))
}

/// The input mesh with what tracing asks of it.
pub(super) struct MeshGeom {
    pub points: Vec<DVec3>,
    pub faces: Vec<FaceGeom>,
    /// Undirected edges (lower vertex first), sorted, one entry per face using the edge; a sorted
    /// table rather than a hash map of lists: building it is one sort instead of a hash and an
    /// allocation per edge, which dominated the cut on large meshes.
    edge_keys: Vec<(u32, u32)>,
    /// Parallel to `edge_keys`: (face, slot of the edge in that face).
    edge_uses: Vec<(usize, usize)>,
    /// Per vertex: (face, slot of the vertex in that face).
    pub vertex_faces: Vec<Vec<(usize, usize)>>,
}

impl MeshGeom {
    pub fn new(mesh: &PolyMesh, points: Vec<DVec3>) -> Result<MeshGeom, CutError> {
        let mut faces = Vec::with_capacity(mesh.num_faces());
        let mut start = 0usize;
        for &c in &mesh.face_counts {
            let verts =
                mesh.face_indices
                    .get(start..start + c as usize)
                    .ok_or(CutError::Arrangement {
                        face: faces.len(),
                        what: "face indices out of range",
                    })?;
            faces.push(FaceGeom::new(verts, &points));
            start += c as usize;
        }
        let mut edges: Vec<((u32, u32), (usize, usize))> =
            Vec::with_capacity(mesh.face_indices.len());
        let mut vertex_faces = vec![Vec::new(); points.len()];
        for (f, g) in faces.iter().enumerate() {
            for k in 0..g.len() {
                let (u, v) = g.edge_verts(k);
                edges.push((edge_key(u, v), (f, k)));
                if let Some(list) = vertex_faces.get_mut(u as usize) {
                    list.push((f, k));
                }
            }
        }
        // Sorted by key, then (face, slot) so an edge's faces stay in input order: bucketed by the
        // lower vertex first, which leaves only short sorts (one vertex's edges each).
        let mut start = vec![0usize; points.len() + 1];
        for ((u, _), _) in &edges {
            if let Some(slot) = start.get_mut(*u as usize + 1) {
                *slot += 1;
            }
        }
        for v in 0..points.len() {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut sorted = edges.clone();
        for e in &edges {
            if let Some(at) = fill.get_mut(e.0 .0 as usize) {
                if let Some(slot) = sorted.get_mut(*at) {
                    *slot = *e;
                }
                *at += 1;
            }
        }
        for w in start.windows(2) {
            if let Some(bucket) = sorted.get_mut(w[0]..w[1]) {
                bucket.sort_unstable();
            }
        }
        let (edge_keys, edge_uses) = sorted.into_iter().unzip();
        Ok(MeshGeom {
            points,
            faces,
            edge_keys,
            edge_uses,
            vertex_faces,
        })
    }

    pub fn point(&self, v: u32) -> DVec3 {
        self.points.get(v as usize).copied().unwrap_or(DVec3::ZERO)
    }

    pub fn face(&self, f: usize) -> Option<&FaceGeom> {
        self.faces.get(f)
    }

    /// The faces on an edge (one on a boundary, two inside, more where it is non-manifold).
    pub fn edge_faces(&self, key: (u32, u32)) -> &[(usize, usize)] {
        let lo = self.edge_keys.partition_point(|k| *k < key);
        let hi = lo + self.edge_keys[lo..].partition_point(|k| *k == key);
        &self.edge_uses[lo..hi]
    }

    pub fn has_edge(&self, u: u32, v: u32) -> bool {
        !self.edge_faces(edge_key(u, v)).is_empty()
    }

    /// The vertices sharing an edge with `v`.
    pub fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut out = Vec::new();
        for &(f, k) in self.vertex_faces.get(v as usize).map_or(&[][..], |l| l) {
            let g = &self.faces[f];
            let m = g.len();
            for w in [g.verts[(k + 1) % m], g.verts[(k + m - 1) % m]] {
                if !out.contains(&w) {
                    out.push(w);
                }
            }
        }
        out
    }
}

/// The closest point of triangle `t` to `q` in double precision, when it falls inside the
/// triangle (the f32 query found the triangle; this removes its rounding): the point and its
/// barycentric coordinates.
pub(super) fn refine(q: DVec3, t: [DVec3; 3]) -> Option<(DVec3, [f64; 3])> {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let n2 = n.length_squared();
    if !(n2 > 0.0 && n2.is_finite()) {
        return None;
    }
    let p = q - n * ((q - t[0]).dot(n) / n2);
    let b = barycentric(p, t)?;
    b.iter().all(|w| *w >= -1e-9).then_some((p, b))
}

/// Barycentric coordinates of `p` (projected) in triangle `t`.
pub(super) fn barycentric(p: DVec3, t: [DVec3; 3]) -> Option<[f64; 3]> {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let n2 = n.length_squared();
    if !(n2 > 0.0 && n2.is_finite()) {
        return None;
    }
    let w1 = (p - t[0]).cross(t[2] - t[0]).dot(n) / n2;
    let w2 = (t[1] - t[0]).cross(p - t[0]).dot(n) / n2;
    Some([1.0 - w1 - w2, w1, w2])
}
