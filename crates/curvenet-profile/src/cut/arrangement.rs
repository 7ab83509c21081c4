//! The arrangement of one input face: its boundary split at the curve points on its edges plus
//! the curve pieces inside it, rebuilt into cut faces by sorting halfedges around every node.
//! A piece along one of the face's edges is no new halfedge: the boundary stretch it covers is
//! marked as curve, on the side the face lies on.

use super::corners::{Key, Proto, Value};
use super::geom::{edge_key, FaceGeom, Frame};
use super::{Crossing, CutError, End, Piece, Points, SurfaceLocation};
use crate::union_find::UnionFind;
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::f64::consts::TAU;

/// What [`build`] needs about one face.
pub(super) struct FaceInput<'a> {
    pub face: usize,
    pub geom: &'a FaceGeom,
    pub pieces: &'a [Piece],
    pub points: &'a Points,
    pub crossings: &'a [Crossing],
    pub eps: f64,
}

/// The cut faces of one input face, and the samples of removed islands.
pub(super) struct FaceOutput {
    pub faces: Vec<Vec<Proto>>,
    pub island_samples: Vec<usize>,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    key: Key,
    p3: DVec3,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Boundary,
    /// A curve halfedge: the ends at its origin and destination, the side of the curve its face
    /// lies on (0 left, 1 right), and its twin (none for a stretch of the face's boundary).
    Curve {
        origin: End,
        dest: End,
        side: u32,
        twin: Option<usize>,
    },
}

#[derive(Clone, Copy, Debug)]
struct Half {
    from: usize,
    to: usize,
    kind: Kind,
}

struct Graph<'a> {
    input: &'a FaceInput<'a>,
    nodes: Vec<Node>,
    index: HashMap<Key, usize>,
}

impl Graph<'_> {
    fn err(&self, what: &'static str) -> CutError {
        CutError::Arrangement {
            face: self.input.face,
            what,
        }
    }

    fn unsupported(&self, what: &'static str, sample: Option<usize>) -> CutError {
        CutError::Unsupported {
            what,
            sample,
            face: Some(self.input.face),
        }
    }

    fn node(&self, i: usize) -> Node {
        self.nodes[i]
    }

    fn add(&mut self, key: Key, p3: DVec3) -> usize {
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = self.nodes.len();
        self.nodes.push(Node { key, p3 });
        self.index.insert(key, i);
        i
    }

    /// The node key of a curve point.
    fn key_of(&self, id: usize) -> (Key, DVec3) {
        let p = self.input.points.get(id);
        match p.location {
            SurfaceLocation::Vertex(v) => (Key::Vertex(v), p.position),
            _ => (Key::Point(id), p.position),
        }
    }

    /// The node of a piece's end (points on the boundary are already there).
    fn end_node(&mut self, end: End) -> usize {
        let (key, p3) = self.key_of(self.input.points.of_end(end));
        self.add(key, p3)
    }

    fn end_sample(end: End) -> Option<usize> {
        match end {
            End::Sample(k) => Some(k),
            End::Crossing(_) => None,
        }
    }

    /// The value at an end of a curve halfedge, on `side`.
    fn value(&self, end: End, side: u32) -> Value {
        match end {
            End::Sample(k) => {
                let c = 2 * k as u32 + side;
                Value { a: c, b: c, t: 0.0 }
            }
            End::Crossing(c) => {
                let x = &self.input.crossings[c];
                Value {
                    a: 2 * x.a as u32 + side,
                    b: 2 * x.b as u32 + side,
                    t: x.t,
                }
            }
        }
    }
}

/// Distance between segments ab and cd in the plane.
fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    let orient = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return 0.0;
    }
    let point = |p: DVec2, s: DVec2, e: DVec2| {
        let v = e - s;
        let l2 = v.length_squared();
        let t = if l2 > 0.0 {
            ((p - s).dot(v) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (s + v * t)).length()
    };
    point(a, c, d)
        .min(point(b, c, d))
        .min(point(c, a, b))
        .min(point(d, a, b))
}

/// An inner curve piece: its from and to nodes, and the piece.
type Seg = (usize, usize, Piece);

/// Rebuilds one touched face into cut faces.
pub(super) fn build(input: &FaceInput<'_>) -> Result<FaceOutput, CutError> {
    let mut g = Graph {
        input,
        nodes: Vec::new(),
        index: HashMap::new(),
    };
    let ring = g.boundary_ring()?;
    let boundary_nodes = g.nodes.len();
    let (mut halves, ring_half) = ring_halves(&ring);
    let segs = g.mark_along(&mut halves, &ring_half)?;
    if segs.is_empty() {
        // Nothing inside: the face is its own ring, no plane needed.
        return Ok(FaceOutput {
            // The ring's halfedges come first, in order.
            faces: vec![corners(&g, &halves, &(0..ring.len()).collect::<Vec<_>>())],
            island_samples: Vec::new(),
        });
    }

    // The rest happens in the face's plane.
    let sample = segs
        .iter()
        .find_map(|(_, _, p)| Graph::end_sample(p.from).or(Graph::end_sample(p.to)))
        .unwrap_or(0);
    let frame = input.geom.cuttable(input.face, sample)?;
    let p2: Vec<DVec2> = g.nodes.iter().map(|n| frame.to2(n.p3)).collect();
    g.check_lengths(&segs, &p2)?;
    let (kept, mut island_samples) = without_islands(segs, boundary_nodes, g.nodes.len());
    g.check_meetings(&kept, &p2)?;
    push_inner(&mut halves, kept);
    let outgoing = g.outgoing(&halves, &p2)?;
    let next = g.next_clockwise(&halves, &outgoing, &p2)?;
    let (faces, total_area) = g.cycles(&halves, &next, &p2)?;

    // The cut faces must tile the face.
    let eps = input.eps;
    let input_area = area_of(input.geom, &frame);
    if (total_area - input_area).abs() > 1e-9 * input_area.abs().max(eps * eps) {
        return Err(g.err("the rebuilt faces do not tile the input face"));
    }
    island_samples.sort_unstable();
    island_samples.dedup();
    Ok(FaceOutput {
        faces,
        island_samples,
    })
}

/// The boundary ring's halfedges, in ring order, and each one's index by its (from, to) nodes.
fn ring_halves(ring: &[usize]) -> (Vec<Half>, HashMap<(usize, usize), usize>) {
    let mut halves: Vec<Half> = Vec::new();
    let mut ring_half: HashMap<(usize, usize), usize> = HashMap::new();
    for (i, &from) in ring.iter().enumerate() {
        let to = ring[(i + 1) % ring.len()];
        ring_half.insert((from, to), halves.len());
        halves.push(Half {
            from,
            to,
            kind: Kind::Boundary,
        });
    }
    (halves, ring_half)
}

/// Splits off the islands, the inner pieces connected to no boundary node (the first
/// `boundary_nodes` of `nodes`): the pieces kept, and the samples of those removed.
fn without_islands(segs: Vec<Seg>, boundary_nodes: usize, nodes: usize) -> (Vec<Seg>, Vec<usize>) {
    let mut parts = UnionFind::new(nodes);
    for &(a, b, _) in &segs {
        parts.union(a, b);
    }
    let mut anchored = vec![false; nodes];
    for i in 0..boundary_nodes {
        anchored[parts.find(i)] = true;
    }
    let mut island_samples = Vec::new();
    let mut kept = Vec::with_capacity(segs.len());
    for (a, b, piece) in segs {
        if anchored[parts.find(a)] {
            kept.push((a, b, piece));
        } else {
            island_samples.extend(Graph::end_sample(piece.from));
            island_samples.extend(Graph::end_sample(piece.to));
        }
    }
    (kept, island_samples)
}

/// Each inner piece as two twin curve halfedges, left side first.
fn push_inner(halves: &mut Vec<Half>, kept: Vec<Seg>) {
    for (from, to, piece) in kept {
        let i = halves.len();
        halves.push(Half {
            from,
            to,
            kind: Kind::Curve {
                origin: piece.from,
                dest: piece.to,
                side: 0,
                twin: Some(i + 1),
            },
        });
        halves.push(Half {
            from: to,
            to: from,
            kind: Kind::Curve {
                origin: piece.to,
                dest: piece.from,
                side: 1,
                twin: Some(i),
            },
        });
    }
}

impl Graph<'_> {
    /// The boundary ring's nodes, counter-clockwise, split at the curve points on its edges.
    fn boundary_ring(&mut self) -> Result<Vec<usize>, CutError> {
        let (geom, points) = (self.input.geom, self.input.points);
        let mut ring = Vec::new();
        for k in 0..geom.len() {
            let (u, v) = geom.edge_verts(k);
            ring.push(self.add(Key::Vertex(u), geom.p3[k]));
            let key = edge_key(u, v);
            let Some(ids) = points.by_edge.get(&key) else {
                continue;
            };
            let mut along = Vec::with_capacity(ids.len());
            for &id in ids {
                let p = points.get(id);
                let SurfaceLocation::Edge { s, .. } = p.location else {
                    return Err(self.err("an edge point not on an edge"));
                };
                let mu = if key.0 == u { s } else { 1.0 - s };
                along.push((mu, id, p.position));
            }
            along.sort_by(|p, q| p.0.total_cmp(&q.0));
            for pair in along.windows(2) {
                if let [(_, _, x), (_, _, y)] = pair {
                    if (*x - *y).length() <= self.input.eps {
                        return Err(
                            self.unsupported("two curve points on one mesh edge coincide", None)
                        );
                    }
                }
            }
            for (_, id, p) in along {
                ring.push(self.add(Key::Point(id), p));
            }
        }
        Ok(ring)
    }

    /// Marks the boundary stretches the pieces along it cover as curve; returns the other, inner
    /// pieces.
    fn mark_along(
        &mut self,
        halves: &mut [Half],
        ring_half: &HashMap<(usize, usize), usize>,
    ) -> Result<Vec<Seg>, CutError> {
        let mut segs = Vec::new();
        for piece in self.input.pieces {
            let from = self.end_node(piece.from);
            let to = self.end_node(piece.to);
            let sample = Graph::end_sample(piece.from).or(Graph::end_sample(piece.to));
            if from == to {
                return Err(
                    self.unsupported("a curve piece shorter than the snapping tolerance", sample)
                );
            }
            if !piece.along {
                segs.push((from, to, *piece));
                continue;
            }
            // The face lies left of a stretch run in the curve's direction, right of one run
            // against it.
            let (h, kind) = if let Some(&h) = ring_half.get(&(from, to)) {
                let kind = Kind::Curve {
                    origin: piece.from,
                    dest: piece.to,
                    side: 0,
                    twin: None,
                };
                (h, kind)
            } else if let Some(&h) = ring_half.get(&(to, from)) {
                let kind = Kind::Curve {
                    origin: piece.to,
                    dest: piece.from,
                    side: 1,
                    twin: None,
                };
                (h, kind)
            } else {
                return Err(self.unsupported(
                    "two curves cross or touch away from a shared knot (on a mesh edge)",
                    sample,
                ));
            };
            let half = &mut halves[h];
            if matches!(half.kind, Kind::Curve { .. }) {
                return Err(self.unsupported("two curve pieces overlap (on a mesh edge)", sample));
            }
            half.kind = kind;
        }
        Ok(segs)
    }

    /// Refuses an inner piece shorter than ε in the plane.
    fn check_lengths(&self, segs: &[Seg], p2: &[DVec2]) -> Result<(), CutError> {
        for &(from, to, piece) in segs {
            if (p2[from] - p2[to]).length() <= self.input.eps {
                return Err(self.unsupported(
                    "a curve piece shorter than the snapping tolerance",
                    Graph::end_sample(piece.from).or(Graph::end_sample(piece.to)),
                ));
            }
        }
        Ok(())
    }

    /// Inner pieces may only meet at shared nodes.
    fn check_meetings(&self, kept: &[Seg], p2: &[DVec2]) -> Result<(), CutError> {
        let eps = self.input.eps;
        for (i, &(a, b, p)) in kept.iter().enumerate() {
            for &(c, d, _) in kept.iter().skip(i + 1) {
                let shared = [a, b].iter().filter(|x| **x == c || **x == d).count();
                let sample = Graph::end_sample(p.from).or(Graph::end_sample(p.to));
                if shared == 0 && segment_distance(p2[a], p2[b], p2[c], p2[d]) <= eps {
                    return Err(self
                        .unsupported("two curves cross or touch away from a shared knot", sample));
                }
                if shared == 2 {
                    return Err(self.unsupported("two curve pieces overlap", sample));
                }
            }
        }
        Ok(())
    }

    /// The halfedges leaving each node with their angles, by angle; two leaving in one direction
    /// overlap.
    fn outgoing(&self, halves: &[Half], p2: &[DVec2]) -> Result<Vec<Vec<(usize, f64)>>, CutError> {
        let mut outgoing: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.nodes.len()];
        for (h, half) in halves.iter().enumerate() {
            let d = p2[half.to] - p2[half.from];
            outgoing[half.from].push((h, d.y.atan2(d.x)));
        }
        for list in &mut outgoing {
            list.sort_by(|p, q| p.1.total_cmp(&q.1));
            let m = list.len();
            for j in 0..m {
                let (p, q) = (list[j], list[(j + 1) % m]);
                if m > 1 && (q.1 - p.1).rem_euclid(TAU) <= 1e-9 {
                    return Err(self
                        .unsupported("a curve piece overlaps a face edge or another piece", None));
                }
            }
        }
        Ok(outgoing)
    }

    /// Each halfedge's successor in its cut face: the first halfedge clockwise from the way back
    /// (never the twin, which would only undo the step).
    fn next_clockwise(
        &self,
        halves: &[Half],
        outgoing: &[Vec<(usize, f64)>],
        p2: &[DVec2],
    ) -> Result<Vec<usize>, CutError> {
        let mut next = vec![usize::MAX; halves.len()];
        for (h, half) in halves.iter().enumerate() {
            let back = p2[half.from] - p2[half.to];
            let reference = back.y.atan2(back.x);
            let twin = match half.kind {
                Kind::Curve { twin, .. } => twin,
                Kind::Boundary => None,
            };
            let mut best: Option<(usize, f64)> = None;
            for &(o, angle) in &outgoing[half.to] {
                let mut cw = (reference - angle).rem_euclid(TAU);
                if Some(o) == twin || cw <= 0.0 {
                    cw = TAU;
                }
                if best.is_none_or(|(_, c)| cw < c) {
                    best = Some((o, cw));
                }
            }
            let (o, _) = best.ok_or(self.err("a node without outgoing halfedges"))?;
            next[h] = o;
        }
        Ok(next)
    }

    /// The cycles of `next` as cut faces, and their total area in the plane.
    fn cycles(
        &self,
        halves: &[Half],
        next: &[usize],
        p2: &[DVec2],
    ) -> Result<(Vec<Vec<Proto>>, f64), CutError> {
        let eps = self.input.eps;
        let mut seen = vec![false; halves.len()];
        let mut faces = Vec::new();
        let mut total_area = 0.0;
        for start in 0..halves.len() {
            if seen[start] {
                continue;
            }
            let mut cycle = Vec::new();
            let mut h = start;
            loop {
                if seen[h] {
                    return Err(self.err("halfedges do not close into cycles"));
                }
                seen[h] = true;
                cycle.push(h);
                h = next[h];
                if h == start {
                    break;
                }
            }
            if cycle.len() < 3 {
                return Err(self.err("a rebuilt face has fewer than three corners"));
            }
            let mut area = 0.0;
            for &h in &cycle {
                let half = &halves[h];
                area += 0.5 * p2[half.from].perp_dot(p2[half.to]);
            }
            if area <= eps * eps {
                return Err(self.err("a rebuilt face has no positive area"));
            }
            total_area += area;
            faces.push(corners(self, halves, &cycle));
        }
        Ok((faces, total_area))
    }
}

fn area_of(geom: &FaceGeom, frame: &Frame) -> f64 {
    let m = geom.len();
    (0..m)
        .map(|k| {
            let (a, b) = geom.edge3(k);
            0.5 * frame.to2(a).perp_dot(frame.to2(b))
        })
        .sum()
}

/// The corners of one cycle of halfedges.
fn corners(g: &Graph<'_>, halves: &[Half], cycle: &[usize]) -> Vec<Proto> {
    let mut out = Vec::with_capacity(cycle.len());
    let m = cycle.len();
    for (i, &h) in cycle.iter().enumerate() {
        let half = &halves[h];
        let prev = &halves[cycle[(i + m - 1) % m]];
        let node = g.node(half.from);
        let leave = match half.kind {
            Kind::Curve { origin, side, .. } => Some(g.value(origin, side)),
            Kind::Boundary => None,
        };
        let arrive = match prev.kind {
            Kind::Curve { dest, side, .. } => Some(g.value(dest, side)),
            Kind::Boundary => None,
        };
        out.push(Proto {
            key: node.key,
            prev: g.node(prev.from).key,
            next: g.node(half.to).key,
            leave,
            arrive,
            rest: node.p3,
        });
    }
    out
}
