//! From rebuilt faces to the solver's corners: each corner's source, its offset from its
//! constraints' chord, and its location on the input mesh.
//!
//! A corner at a curve point takes the value of the curve halfedge that bounds its cut face's
//! wedge there on the clockwise side (the halfedge leaving the node; failing that, the one
//! arriving). A face that touches the curve only at that node — a face around a mesh vertex the
//! curve passes, or beside an edge point the curve reaches from the other face — has neither in
//! its own cycle; it lies in the same sector around the node as its neighbours, so its value is
//! found by walking clockwise around the node from face to face across shared edges to the first
//! curve halfedge (or counter-clockwise, where the clockwise walk meets the mesh boundary).

use super::geom::MeshGeom;
use super::{CutError, Points, ProjectedSample, SurfaceLocation};
use crate::solve::{Corner, CutMesh};
use glam::DVec3;
use std::collections::HashMap;

/// A node of the cut mesh: an input vertex (on the curvenet or not) or a curve point elsewhere.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Key {
    Vertex(u32),
    Point(usize),
}

/// A constrained value: (1 − t)·φ_a + t·φ_b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Value {
    pub a: u32,
    pub b: u32,
    pub t: f64,
}

/// A corner of a rebuilt face before its source is settled: its node, the nodes before and
/// after it around the face, and the values of the curve halfedges leaving and arriving.
#[derive(Clone, Copy, Debug)]
pub(super) struct Proto {
    pub key: Key,
    pub prev: Key,
    pub next: Key,
    pub leave: Option<Value>,
    pub arrive: Option<Value>,
    pub rest: DVec3,
}

/// A face of the cut mesh, in input-face order.
pub(super) enum Rebuilt {
    /// Input face `0`, which no curve touches: its own vertex corners.
    Untouched(usize),
    /// A cut face of input face `0`.
    Cut(usize, Vec<Proto>),
}

/// Settles every corner and assembles the cut mesh, the face origins and the corner locations.
/// Only cut faces take part in the walks around curve points: every face holding one is cut.
pub(super) fn resolve(
    faces: Vec<Rebuilt>,
    mesh_geom: &MeshGeom,
    points: &Points,
    samples: &[ProjectedSample],
    n_samples: usize,
) -> Result<(CutMesh, Vec<usize>, Vec<SurfaceLocation>), CutError> {
    let mut protos = Vec::new();
    let mut origin_of = Vec::new();
    let mut face_origin = Vec::with_capacity(faces.len());
    // Per cut-mesh face: its number of corners if it was cut, else `None`.
    let mut sizes = Vec::with_capacity(faces.len());
    let mut total = 0usize;
    for entry in faces {
        match entry {
            Rebuilt::Untouched(f) => {
                face_origin.push(f);
                sizes.push(None);
                total += mesh_geom.faces[f].len();
            }
            Rebuilt::Cut(f, list) => {
                face_origin.push(f);
                sizes.push(Some(list.len()));
                total += list.len();
                origin_of.extend(std::iter::repeat_n(f, list.len()));
                protos.extend(list);
            }
        }
    }
    let mut by_in: HashMap<(Key, Key), usize> = HashMap::with_capacity(protos.len());
    let mut by_out: HashMap<(Key, Key), usize> = HashMap::with_capacity(protos.len());
    for (i, p) in protos.iter().enumerate() {
        by_in.insert((p.prev, p.key), i);
        by_out.insert((p.key, p.next), i);
    }
    let on_curve = |key: Key| match key {
        Key::Vertex(v) => points.by_vertex.contains_key(&v),
        Key::Point(_) => true,
    };
    let n = protos.len();
    // Clockwise: the neighbour across the edge this corner leaves by (none on a boundary).
    let clockwise = |i: usize| -> Option<Value> {
        let mut c = i;
        for _ in 0..n {
            let p = &protos[c];
            let j = *by_in.get(&(p.next, p.key))?;
            if j == i {
                return None;
            }
            let q = &protos[j];
            if q.leave.is_some() {
                return q.leave;
            }
            c = j;
        }
        None
    };
    let counter_clockwise = |i: usize| -> Option<Value> {
        let mut c = i;
        for _ in 0..n {
            let p = &protos[c];
            let j = *by_out.get(&(p.key, p.prev))?;
            if j == i {
                return None;
            }
            let q = &protos[j];
            if q.arrive.is_some() {
                return q.arrive;
            }
            c = j;
        }
        None
    };
    // Constraint c is a side of sample c / 2.
    let rest_target = |c: u32| samples[c as usize / 2].surface;

    let mut cut = CutMesh::new(mesh_geom.points.clone(), 2 * n_samples);
    cut.corners.reserve(total);
    cut.face_starts.reserve(face_origin.len());
    let mut locations = Vec::with_capacity(total);
    let mut i = 0usize;
    for (&size, &f) in sizes.iter().zip(&face_origin) {
        let Some(size) = size else {
            let geom = &mesh_geom.faces[f];
            cut.push_face(
                geom.verts
                    .iter()
                    .zip(&geom.p3)
                    .map(|(&v, &p)| Corner::vertex(v, p)),
            );
            locations.extend(geom.verts.iter().map(|&v| SurfaceLocation::Vertex(v)));
            continue;
        };
        let mut corners = Vec::with_capacity(size);
        for _ in 0..size {
            // The sizes add up to the protos, in order.
            let p = &protos[i];
            let origin = origin_of[i];
            let value = if on_curve(p.key) {
                let v = p
                    .leave
                    .or(p.arrive)
                    .or_else(|| clockwise(i))
                    .or_else(|| counter_clockwise(i))
                    .ok_or(CutError::Arrangement {
                        face: origin,
                        what: "a corner on the curvenet with no curve beside it",
                    })?;
                Some(v)
            } else {
                None
            };
            let corner = match (value, p.key) {
                (None, Key::Vertex(v)) => Corner::vertex(v, p.rest),
                (None, Key::Point(_)) => {
                    return Err(CutError::Arrangement {
                        face: origin,
                        what: "a curve point without a value",
                    })
                }
                (Some(Value { a, b, t }), key) => {
                    let chord = rest_target(a).lerp(rest_target(b), t);
                    let c = Corner::crossing(a, b, t, p.rest).with_offset(p.rest - chord);
                    match key {
                        Key::Vertex(v) => c.on_vertex(v),
                        Key::Point(_) => c,
                    }
                }
            };
            locations.push(match p.key {
                Key::Vertex(v) => SurfaceLocation::Vertex(v),
                Key::Point(id) => points.get(id).location,
            });
            corners.push(corner);
            i += 1;
        }
        cut.push_face(corners);
    }
    Ok((cut, face_origin, locations))
}
