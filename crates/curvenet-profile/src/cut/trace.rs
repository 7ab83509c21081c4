//! Walking a segment over the surface as straight pieces, each inside one face or along one
//! edge, with a crossing wherever it passes an edge or a vertex.

use super::geom::{edge_key, MeshGeom};
use super::EDGE_PATH_TURN;
use super::{Crossing, CutError, End, Piece, Point, Points, ProjectedSample, SurfaceLocation};
use glam::{DVec2, DVec3};

/// Where the walk stands: a curve point, its location and position, its chord parameter.
#[derive(Clone, Copy, Debug)]
struct Cursor {
    end: End,
    location: SurfaceLocation,
    position: DVec3,
    t: f64,
}

/// How a point touches a face: at its vertex `k`, on its edge `k` (from vertex k to k + 1), or
/// inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Vertex(usize),
    Edge(usize),
    Inside,
}

/// The next move from a cursor.
#[derive(Clone, Copy, Debug)]
enum Move {
    /// Along an edge of the cursor to its vertex `0`.
    Along(u32),
    /// Into face `0`, which the cursor touches at that slot.
    Inside(usize, Slot),
}

pub(super) struct Tracer<'a> {
    pub mesh_geom: &'a MeshGeom,
    pub samples: &'a [ProjectedSample],
    pub eps: f64,
    pub points: &'a mut Points,
    pub crossings: &'a mut Vec<Crossing>,
    pub pieces: &'a mut [Vec<Piece>],
    /// The segment being traced.
    pub seg: (usize, usize),
}

impl Tracer<'_> {
    /// Traces segment a → b, recording its pieces per face and its crossings.
    pub fn segment(&mut self, a: usize, b: usize) -> Result<(), CutError> {
        self.seg = (a, b);
        let (sa, sb) = (self.samples[a], self.samples[b]);
        if (sb.surface - sa.surface).length() <= self.eps {
            return Err(CutError::Unsupported {
                what: "a segment shorter than the snapping tolerance",
                sample: Some(a),
                face: Some(sa.face),
            });
        }
        let target = Cursor {
            end: End::Sample(b),
            location: sb.location,
            position: sb.surface,
            t: 1.0,
        };
        let mut cur = Cursor {
            end: End::Sample(a),
            location: sa.location,
            position: sa.surface,
            t: 0.0,
        };
        let limit = 4 * (self.mesh_geom.faces.len() + self.mesh_geom.points.len()) + 16;
        for _ in 0..limit {
            if self.direct(&cur, &target, a)? {
                return Ok(());
            }
            cur = match self.via_vertex(&cur, &target) {
                Some(v) => self.along(&cur, v, &sa, &sb)?,
                None => match self.choose(&cur, &target, a, b)? {
                    Move::Along(v) => self.along(&cur, v, &sa, &sb)?,
                    Move::Inside(f, slot) => self.cross(&cur, &target, f, slot, &sa, &sb)?,
                },
            };
        }
        Err(CutError::TraceLost {
            a,
            b,
            face: sa.face,
        })
    }

    fn unsupported(what: &'static str, sample: usize, face: usize) -> CutError {
        CutError::Unsupported {
            what,
            sample: Some(sample),
            face: Some(face),
        }
    }

    /// The faces a location touches, with how.
    fn faces_of(&self, loc: SurfaceLocation) -> Vec<(usize, Slot)> {
        match loc {
            SurfaceLocation::Vertex(v) => self
                .mesh_geom
                .vertex_faces
                .get(v as usize)
                .map_or(Vec::new(), |l| {
                    l.iter().map(|&(f, k)| (f, Slot::Vertex(k))).collect()
                }),
            SurfaceLocation::Edge { edge, .. } => self
                .mesh_geom
                .edge_faces((edge[0], edge[1]))
                .iter()
                .map(|&(f, k)| (f, Slot::Edge(k)))
                .collect(),
            SurfaceLocation::Face { face, .. } => vec![(face, Slot::Inside)],
        }
    }

    /// The input edge holding both locations, if any.
    fn shared_edge(&self, p: SurfaceLocation, q: SurfaceLocation) -> Option<(u32, u32)> {
        use SurfaceLocation::{Edge, Vertex};
        match (p, q) {
            (Edge { edge: e, .. }, Edge { edge: g, .. }) => (e == g).then_some((e[0], e[1])),
            (Edge { edge: e, .. }, Vertex(w)) | (Vertex(w), Edge { edge: e, .. }) => {
                e.contains(&w).then_some((e[0], e[1]))
            }
            (Vertex(u), Vertex(w)) => {
                (u != w && self.mesh_geom.has_edge(u, w)).then(|| edge_key(u, w))
            }
            _ => None,
        }
    }

    /// Records a piece along edge `key` in every face on it.
    fn push_along(
        &mut self,
        key: (u32, u32),
        from: End,
        to: End,
        sample: usize,
    ) -> Result<(), CutError> {
        let faces = self.mesh_geom.edge_faces(key);
        if faces.len() > 2 {
            return Err(Self::unsupported(
                "a curve runs along a non-manifold edge",
                sample,
                faces[0].0,
            ));
        }
        for &(f, _) in faces {
            self.pieces[f].push(Piece {
                from,
                to,
                along: true,
            });
        }
        Ok(())
    }

    /// Ends the walk when the cursor and the target lie on one face (or one edge).
    fn direct(&mut self, cur: &Cursor, target: &Cursor, a: usize) -> Result<bool, CutError> {
        if let Some(key) = self.shared_edge(cur.location, target.location) {
            self.push_along(key, cur.end, target.end, a)?;
            return Ok(true);
        }
        let theirs = self.faces_of(target.location);
        let mut refusal = None;
        for (f, _) in self.faces_of(cur.location) {
            if !theirs.iter().any(|(g, _)| *g == f) {
                continue;
            }
            let geom = &self.mesh_geom.faces[f];
            let frame = match geom.cuttable(f, a) {
                Ok(frame) => frame,
                Err(e) => {
                    refusal.get_or_insert(e);
                    continue;
                }
            };
            // A chord that passes another vertex of the face (a flat corner between two
            // collinear edges) runs along its boundary there: the walk goes through that vertex.
            // A vertex within 2ε of an end is where the chord starts or stops, not one it
            // passes: a sample on an edge a hair farther than ε from its vertex in space can be
            // nearer in the face's plane (bench_profile's 200k cylinder has one), and the walk
            // would otherwise go on past its target.
            let (s, g) = (frame.to2(cur.position), frame.to2(target.position));
            let eps = self.eps;
            let passes = geom.verts.iter().zip(&geom.p2).any(|(&v, &q)| {
                let at = SurfaceLocation::Vertex(v);
                let at_an_end = q.distance(s) <= 2.0 * eps || q.distance(g) <= 2.0 * eps;
                at != cur.location
                    && at != target.location
                    && !at_an_end
                    && segment_point(s, g, q) <= eps
            });
            if passes {
                return Ok(false);
            }
            self.push_inside(f, cur.end, target.end);
            return Ok(true);
        }
        match refusal {
            Some(e) => Err(e),
            None => Ok(false),
        }
    }

    /// The vertex through which two points on edges (or at vertices) sharing no face are joined
    /// along two edges, when that path is nearly straight.
    fn via_vertex(&self, cur: &Cursor, target: &Cursor) -> Option<u32> {
        let ends = |loc: SurfaceLocation| match loc {
            SurfaceLocation::Edge { edge, .. } => Some(edge.to_vec()),
            SurfaceLocation::Vertex(v) => Some(self.mesh_geom.neighbours(v)),
            SurfaceLocation::Face { .. } => None,
        };
        let (mine, theirs) = (ends(cur.location)?, ends(target.location)?);
        let limit = EDGE_PATH_TURN.cos();
        let mut best: Option<(f64, u32)> = None;
        for v in mine.into_iter().filter(|v| theirs.contains(v)) {
            let p = self.mesh_geom.point(v);
            let (d1, d2) = (p - cur.position, target.position - p);
            let (l1, l2) = (d1.length(), d2.length());
            if l1 <= self.eps || l2 <= self.eps {
                continue;
            }
            let cos = d1.dot(d2) / (l1 * l2);
            if cos >= limit && best.is_none_or(|(c, _)| cos > c) {
                best = Some((cos, v));
            }
        }
        best.map(|(_, v)| v)
    }

    /// The move from the cursor towards the target: along an edge if the target lies on its
    /// line (in some face's plane), else into the face whose plane sees the target deepest.
    fn choose(&self, cur: &Cursor, target: &Cursor, a: usize, b: usize) -> Result<Move, CutError> {
        let eps = self.eps;
        let mut along: Option<(f64, u32)> = None;
        let mut inside: Option<(f64, usize, Slot)> = None;
        let mut refusal: Option<CutError> = None;
        for (f, slot) in self.faces_of(cur.location) {
            let geom = &self.mesh_geom.faces[f];
            let Some(frame) = geom.frame else { continue };
            let m = geom.len();
            let s = frame.to2(cur.position);
            let d = frame.to2(target.position) - s;
            let dl = d.length();
            if dl <= eps {
                continue;
            }
            // Candidate edges from the cursor, as (direction, far vertex).
            let mut rays = Vec::new();
            match slot {
                Slot::Vertex(k) => {
                    let here = geom.point2(k);
                    let next = (k + 1) % m;
                    let prev = (k + m - 1) % m;
                    let (e_out, e_in) = (geom.point2(next) - here, geom.point2(prev) - here);
                    rays.push((e_out, geom.verts[next]));
                    rays.push((e_in, geom.verts[prev]));
                    let (lo, li) = (e_out.length(), e_in.length());
                    if lo > 0.0 && li > 0.0 {
                        let c1 = e_out.perp_dot(d) / (lo * dl);
                        let c2 = d.perp_dot(e_in) / (li * dl);
                        if c1 > 0.0 && c2 > 0.0 {
                            let score = c1.min(c2);
                            if inside.is_none_or(|(sc, _, _)| score > sc) {
                                inside = Some((score, f, slot));
                            }
                        }
                    }
                }
                Slot::Edge(k) => {
                    let (p0, p1) = geom.edge2(k);
                    let e = p1 - p0;
                    let (u, v) = geom.edge_verts(k);
                    rays.push((e, v));
                    rays.push((-e, u));
                    let el = e.length();
                    if el > 0.0 {
                        let perp = e.perp_dot(d) / el;
                        if perp > eps {
                            let score = perp / dl;
                            if inside.is_none_or(|(sc, _, _)| score > sc) {
                                inside = Some((score, f, slot));
                            }
                        }
                    }
                }
                Slot::Inside => {
                    inside = Some((f64::INFINITY, f, slot));
                }
            }
            for (e, w) in rays {
                let el = e.length();
                if el == 0.0 || e.dot(d) <= 0.0 {
                    continue;
                }
                let off = (e.perp_dot(d) / el).abs();
                if off <= eps && along.is_none_or(|(o, _)| off < o) {
                    along = Some((off, w));
                }
            }
            if refusal.is_none() {
                refusal = geom.cuttable(f, a).err();
            }
        }
        if let Some((_, w)) = along {
            return Ok(Move::Along(w));
        }
        match inside {
            Some((_, f, slot)) => Ok(Move::Inside(f, slot)),
            None => {
                let face = self.faces_of(cur.location).first().map_or(0, |x| x.0);
                let on_boundary = match cur.location {
                    SurfaceLocation::Edge { edge, .. } => {
                        self.mesh_geom.edge_faces((edge[0], edge[1])).len() == 1
                    }
                    SurfaceLocation::Vertex(v) => self
                        .mesh_geom
                        .neighbours(v)
                        .iter()
                        .any(|&w| self.mesh_geom.edge_faces(edge_key(v, w)).len() == 1),
                    SurfaceLocation::Face { .. } => false,
                };
                if on_boundary {
                    Err(Self::unsupported(
                        "a curve runs off the mesh boundary",
                        a,
                        face,
                    ))
                } else if let Some(e) = refusal {
                    Err(e)
                } else if let Some(v) = self.corner_toward(cur, target) {
                    Ok(Move::Along(v))
                } else {
                    Err(CutError::TraceLost { a, b, face })
                }
            }
        }
    }

    /// Where the chord leaves the cursor's edge into none of the faces on it (in their planes) —
    /// the surface folds sharply at a vertex of the edge and the target lies in a face beyond
    /// that vertex, as on a glTF character's knee — the walk goes through the vertex: the end of
    /// the cursor's edge, nearest the target, that a face holding the target touches.
    fn corner_toward(&self, cur: &Cursor, target: &Cursor) -> Option<u32> {
        let SurfaceLocation::Edge { edge, .. } = cur.location else {
            return None;
        };
        let theirs = self.faces_of(target.location);
        let distance = |v: u32| self.mesh_geom.point(v).distance(target.position);
        edge.iter()
            .copied()
            .filter(|&v| {
                theirs
                    .iter()
                    .any(|&(f, _)| self.mesh_geom.faces[f].verts.contains(&v))
            })
            .min_by(|&u, &w| distance(u).total_cmp(&distance(w)))
    }

    /// The chord parameter of `x`, which must lie strictly beyond the cursor and before b.
    fn parameter(
        &self,
        cur: &Cursor,
        x: DVec3,
        sa: &ProjectedSample,
        sb: &ProjectedSample,
        face: usize,
    ) -> Result<f64, CutError> {
        let chord = sb.surface - sa.surface;
        let t = (x - sa.surface).dot(chord) / chord.length_squared();
        if !(t > cur.t && t < 1.0) {
            let (a, b) = self.seg;
            return Err(CutError::TraceLost { a, b, face });
        }
        Ok(t)
    }

    /// Registers a crossing at `location` and returns the cursor there.
    fn crossing(
        &mut self,
        cur: &Cursor,
        location: SurfaceLocation,
        position: DVec3,
        sa: &ProjectedSample,
        sb: &ProjectedSample,
        face: usize,
    ) -> Result<Cursor, CutError> {
        let t = self.parameter(cur, position, sa, sb, face)?;
        let (a, b) = self.seg;
        let id = self.crossings.len();
        let point = self.points.add(Point { location, position }, a, face)?;
        self.crossings.push(Crossing {
            a,
            b,
            t,
            location,
            position,
        });
        self.points.of_crossing.push(point);
        Ok(Cursor {
            end: End::Crossing(id),
            location,
            position,
            t,
        })
    }

    /// Moves along the edge from the cursor to vertex `v`.
    fn along(
        &mut self,
        cur: &Cursor,
        v: u32,
        sa: &ProjectedSample,
        sb: &ProjectedSample,
    ) -> Result<Cursor, CutError> {
        let a = self.seg.0;
        let from = match cur.location {
            SurfaceLocation::Vertex(u) => Some(edge_key(u, v)),
            SurfaceLocation::Edge { edge, .. } => edge.contains(&v).then_some((edge[0], edge[1])),
            SurfaceLocation::Face { .. } => None,
        };
        let key = from
            .filter(|k| !self.mesh_geom.edge_faces(*k).is_empty())
            .ok_or(CutError::TraceLost {
                a,
                b: self.seg.1,
                face: sa.face,
            })?;
        let face = self.mesh_geom.edge_faces(key)[0].0;
        let next = self.crossing(
            cur,
            SurfaceLocation::Vertex(v),
            self.mesh_geom.point(v),
            sa,
            sb,
            face,
        )?;
        self.push_along(key, cur.end, next.end, a)?;
        Ok(next)
    }

    /// Crosses face `f` from the cursor (touching it at `slot`) towards the target, to where the
    /// chord leaves it in its plane: an edge interior or, within ε, a vertex.
    fn cross(
        &mut self,
        cur: &Cursor,
        target: &Cursor,
        f: usize,
        slot: Slot,
        sa: &ProjectedSample,
        sb: &ProjectedSample,
    ) -> Result<Cursor, CutError> {
        let a = self.seg.0;
        let lost = CutError::TraceLost {
            a,
            b: self.seg.1,
            face: f,
        };
        let geom = &self.mesh_geom.faces[f];
        let frame = geom.cuttable(f, a)?;
        let m = geom.len();
        let s = frame.to2(cur.position);
        let d = frame.to2(target.position) - s;
        let mut exit: Option<(usize, f64, f64)> = None;
        for k in 0..m {
            let skip = match slot {
                Slot::Vertex(j) => k == j || k == (j + m - 1) % m,
                Slot::Edge(j) => k == j,
                Slot::Inside => false,
            };
            if skip {
                continue;
            }
            let (p0, p1) = geom.edge2(k);
            let e = p1 - p0;
            let denom = d.perp_dot(e);
            // Leaving through an edge of a counter-clockwise face: d points to its right.
            if e.perp_dot(d) >= 0.0 || denom == 0.0 {
                continue;
            }
            let w = p0 - s;
            let lambda = w.perp_dot(e) / denom;
            let mu = w.perp_dot(d) / denom;
            if !(-1e-12..=1.0 + 1e-12).contains(&mu) || lambda <= 0.0 {
                continue;
            }
            if exit.is_none_or(|(_, l, _)| lambda < l) {
                exit = Some((k, lambda, mu));
            }
        }
        let (k, _, mu) = exit.ok_or(lost)?;
        let (u, v) = geom.edge_verts(k);
        let (pu, pv) = (self.mesh_geom.point(u), self.mesh_geom.point(v));
        let len = (pv - pu).length();
        let mu = mu.clamp(0.0, 1.0);
        let snapped = if mu * len <= self.eps {
            Some(u)
        } else if (1.0 - mu) * len <= self.eps {
            Some(v)
        } else {
            None
        };
        if let Some(w) = snapped {
            // Leaving through a vertex next to the cursor is running along their edge.
            if self
                .shared_edge(cur.location, SurfaceLocation::Vertex(w))
                .is_some()
            {
                return self.along(cur, w, sa, sb);
            }
            let next = self.crossing(
                cur,
                SurfaceLocation::Vertex(w),
                self.mesh_geom.point(w),
                sa,
                sb,
                f,
            )?;
            self.push_inside(f, cur.end, next.end);
            return Ok(next);
        }
        let key = edge_key(u, v);
        let faces = self.mesh_geom.edge_faces(key);
        match faces {
            [_] => {}
            [p, q] => {
                let (g, kg) = if p.0 == f { *q } else { *p };
                let flipped = self.mesh_geom.faces[g].edge_verts(kg) != (v, u);
                if g == f || flipped {
                    return Err(Self::unsupported(
                        "a curve crosses an edge between inconsistently oriented faces",
                        a,
                        f,
                    ));
                }
            }
            _ => {
                return Err(Self::unsupported(
                    "a curve reaches a non-manifold edge",
                    a,
                    f,
                ))
            }
        }
        let x = pu.lerp(pv, mu);
        let location = SurfaceLocation::Edge {
            edge: [key.0, key.1],
            s: if u < v { mu } else { 1.0 - mu },
        };
        let next = self.crossing(cur, location, x, sa, sb, f)?;
        self.push_inside(f, cur.end, next.end);
        Ok(next)
    }

    /// Records a piece inside face `f`.
    fn push_inside(&mut self, f: usize, from: End, to: End) {
        self.pieces[f].push(Piece {
            from,
            to,
            along: false,
        });
    }
}

/// The distance from `q` to the segment from `a` to `b`.
fn segment_point(a: DVec2, b: DVec2, q: DVec2) -> f64 {
    let e = b - a;
    let l2 = e.length_squared();
    let t = if l2 > 0.0 {
        ((q - a).dot(e) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q - (a + e * t)).length()
}
