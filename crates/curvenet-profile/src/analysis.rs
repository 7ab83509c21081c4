//! The curvenet's topology, read from index sharing alone (de Goes et al. 2022, §4).
//!
//! A spline endpoint (a *knot*) shared by three or more splines is an **intersection**, one used by a
//! single spline is an **anchor**, and one shared by exactly two splines is an interior knot that
//! simply continues a curve. A **curve** is a maximal chain of splines from an intersection or
//! anchor to an intersection or anchor; the splines left over after every such chain is walked form
//! **isolated closed curves** (rings of interior knots).
//!
//! At each intersection the emanating curves are sorted counter-clockwise around the normal of the
//! surface at that knot in the projection pose. The surface normal, not the fan of tangents itself,
//! fixes the orientation: a fan's own orientation is arbitrary, and two intersections oriented
//! independently can disagree by a half turn, which later reads as a spurious 180° twist of every
//! curve running between them.
//!
//! Conventions the later stages rely on:
//!
//! * A curve is walked in the order of [`Curve::splines`]; each [`SplineUse`] says whether the
//!   spline is traversed against its own parameter. Samples, segments and the left/right sides of
//!   [`crate::frames`] all follow this walking direction.
//! * The left side of a curve is the side of `N × t` (surface normal `N` up, tangent `t`).
//! * Valence counts spline *ends*: a spline whose two ends are the same knot counts twice there.
//!
//! Degenerate input is reported, never guessed at: indices outside the pool, non-finite points,
//! splines whose control points all coincide ([`AnalysisError::ZeroLengthSpline`]) and splines that
//! repeat another spline's control points ([`AnalysisError::DuplicateSpline`]) are errors. Two
//! *different* splines between the same two knots are legal — they bound a lens-shaped region — and
//! are handled like any other chain (a closed curve of two splines when both knots are interior).

use curvenet_geom::CubicBezier;
use curvenet_model::{Basis, Curvenet};
use glam::{DVec3, Vec3};
use std::collections::BTreeMap;

#[cfg(test)]
pub(crate) mod fixtures;
#[cfg(test)]
mod tests;

/// Why a curvenet's topology could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error(
        "spline {spline} names control point {index} in slot {slot}, but the pool has {points} points"
    )]
    IndexOutOfRange {
        spline: usize,
        slot: usize,
        index: u32,
        points: usize,
    },
    #[error("control point {point} (used by spline {spline}) is not finite")]
    NonFinitePoint { spline: usize, point: u32 },
    #[error("spline {spline} has no length: its control points all coincide")]
    ZeroLengthSpline { spline: usize },
    #[error("splines {first} and {second} name the same control points; a curve drawn twice has no sides")]
    DuplicateSpline { first: usize, second: usize },
    #[error("no usable surface normal for intersection knot {knot}")]
    NoNormal { knot: u32 },
    #[error(
        "spline {spline} leaves intersection knot {knot} along the surface normal, so it has no \
         direction around the knot"
    )]
    TangentAlongNormal { knot: u32, spline: usize },
    #[error("walking the splines from knot {knot} met spline {spline} twice; the spline graph is inconsistent")]
    InconsistentWalk { knot: u32, spline: usize },
}

/// What a knot is to the curvenet's topology.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnotKind {
    /// Used by one spline end: a curve stops here with nothing beside it.
    Anchor,
    /// Used by two spline ends: the knot continues a curve.
    Interior,
    /// Used by three or more spline ends: curves meet and frame each other.
    Intersection,
}

/// A spline endpoint and how many spline ends use it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Knot {
    /// Index into the control-point pool.
    pub index: u32,
    pub valence: usize,
    pub kind: KnotKind,
}

/// One spline as a curve walks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplineUse {
    /// Index into [`Curvenet::splines`].
    pub spline: usize,
    /// The curve walks the spline from its last knot to its first (parameter 1 → 0).
    pub reversed: bool,
}

/// What a curve's end is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveEnd {
    Anchor,
    /// Index into [`Topology::intersections`].
    Intersection(usize),
    /// The curve is an isolated closed ring: it ends where it starts, at an interior knot.
    Closed,
}

/// A maximal chain of splines.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Curve {
    /// The splines in walking order; consecutive uses share a knot.
    pub splines: Vec<SplineUse>,
    pub start_knot: u32,
    pub end_knot: u32,
    pub start: CurveEnd,
    pub end: CurveEnd,
}

impl Curve {
    /// An isolated closed ring (no intersection, no anchor).
    pub fn is_closed(&self) -> bool {
        self.start == CurveEnd::Closed
    }

    /// No intersection at either end: closed rings and anchor-to-anchor chains. Nothing in the
    /// curvenet frames the sides of such a curve, so its deformation is only a stretch and a turn
    /// of its tangent (see [`crate::frames`]).
    pub fn is_isolated(&self) -> bool {
        !matches!(self.start, CurveEnd::Intersection(_))
            && !matches!(self.end, CurveEnd::Intersection(_))
    }
}

/// A curve leaving an intersection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Spoke {
    /// Index into [`Topology::curves`].
    pub curve: usize,
    /// The curve *ends* at this intersection, so it leaves it against its walking direction (from
    /// its last sample). A curve looping back to the intersection it starts from gives two spokes.
    pub at_end: bool,
}

/// An intersection and its fan of curves.
#[derive(Clone, Debug, PartialEq)]
pub struct Intersection {
    pub knot: u32,
    /// Unit surface normal at the knot in the projection pose: the axis of the counter-clockwise
    /// order.
    pub normal: DVec3,
    /// The emanating curves, counter-clockwise around `normal`.
    pub spokes: Vec<Spoke>,
    /// Angle of each spoke around `normal` in `[0, 2π)`, measured from the first spoke found at
    /// this knot; non-decreasing, parallel to `spokes`.
    pub angles: Vec<f64>,
}

/// The curvenet's topology: knots, curves and ordered intersections.
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    /// Every spline endpoint, by ascending pool index.
    pub knots: Vec<Knot>,
    pub curves: Vec<Curve>,
    /// By ascending knot index.
    pub intersections: Vec<Intersection>,
}

impl Topology {
    /// The kind of knot `index`, if it is a spline endpoint.
    pub fn knot_kind(&self, index: u32) -> Option<KnotKind> {
        self.knots
            .binary_search_by_key(&index, |k| k.index)
            .ok()
            .map(|at| self.knots[at].kind)
    }
}

/// The two knots of a spline tuple: indices 0 and 3 for Bézier, 1 and 2 for Catmull-Rom (whose
/// span runs between its middle points).
pub fn spline_ends(basis: Basis, spline: [u32; 4]) -> (u32, u32) {
    match basis {
        Basis::Bezier => (spline[0], spline[3]),
        Basis::CatmullRom => (spline[1], spline[2]),
    }
}

/// Spline `spline` over `points` as the Bézier that traces it, in double precision. `None` when the
/// spline or one of its indices is out of range — the checked counterpart of [`Curvenet::segment`].
pub fn spline_bezier(
    curvenet: &Curvenet,
    points: &[Vec3],
    spline: usize,
) -> Option<CubicBezier<DVec3>> {
    let ids = curvenet.splines.get(spline)?;
    let mut p = [DVec3::ZERO; 4];
    for (dst, &i) in p.iter_mut().zip(ids) {
        *dst = points.get(i as usize)?.as_dvec3();
    }
    Some(curvenet.basis.to_bezier(p))
}

/// Unit direction in which the Bézier `b` leaves its first control point. The first handle that
/// does not coincide with the knot gives the limiting tangent, so a retracted handle still yields
/// the curve's true direction.
fn leaving_direction(b: &CubicBezier<DVec3>) -> Option<DVec3> {
    let scale = b.control_polygon_length();
    let b = &b.0;
    [b[1] - b[0], b[2] - b[0], b[3] - b[0]]
        .into_iter()
        .find(|v| v.length() > 1e-9 * scale)
        .map(DVec3::normalize)
}

/// What is wrong with a spline's control points, found by [`checked_spline`]; analysis and
/// sampling each report it in their own error type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SplineFault {
    /// The curvenet has no spline of that index.
    Missing,
    /// Slot `slot` names control point `index`, outside the pool.
    OutOfRange { slot: usize, index: u32 },
    /// Control point `point` is not finite.
    NonFinite { point: u32 },
}

/// Spline `spline` over `points` as its Bézier, its control points checked slot by slot: each
/// in the pool, each finite. The one check of a spline against a pool, for the projection pose
/// ([`analyse`]) and any other ([`crate::sampling`]).
pub(crate) fn checked_spline(
    curvenet: &Curvenet,
    points: &[Vec3],
    spline: usize,
) -> Result<CubicBezier<DVec3>, SplineFault> {
    let ids = curvenet.splines.get(spline).ok_or(SplineFault::Missing)?;
    for (slot, &index) in ids.iter().enumerate() {
        match points.get(index as usize) {
            None => return Err(SplineFault::OutOfRange { slot, index }),
            Some(p) if !p.is_finite() => return Err(SplineFault::NonFinite { point: index }),
            Some(_) => {}
        }
    }
    spline_bezier(curvenet, points, spline).ok_or(SplineFault::Missing)
}

/// Checks every spline against the pool (and against the others: no spline twice, none without
/// length) and returns its Bézier form.
fn checked_beziers(curvenet: &Curvenet) -> Result<Vec<CubicBezier<DVec3>>, AnalysisError> {
    let n = curvenet.points.len();
    let mut canonical: BTreeMap<[u32; 4], usize> = BTreeMap::new();
    let mut out = Vec::with_capacity(curvenet.splines.len());
    for (s, ids) in curvenet.splines.iter().enumerate() {
        let b = checked_spline(curvenet, &curvenet.points, s).map_err(|fault| match fault {
            SplineFault::OutOfRange { slot, index } => AnalysisError::IndexOutOfRange {
                spline: s,
                slot,
                index,
                points: n,
            },
            SplineFault::NonFinite { point } => AnalysisError::NonFinitePoint { spline: s, point },
            SplineFault::Missing => AnalysisError::ZeroLengthSpline { spline: s },
        })?;
        // A spline and its reverse trace the same curve.
        let mut rev = *ids;
        rev.reverse();
        let key = (*ids).min(rev);
        if let Some(&first) = canonical.get(&key) {
            return Err(AnalysisError::DuplicateSpline { first, second: s });
        }
        canonical.insert(key, s);
        if b.control_polygon_length() <= 0.0 {
            return Err(AnalysisError::ZeroLengthSpline { spline: s });
        }
        out.push(b);
    }
    Ok(out)
}

/// Walks from knot `start` through spline end `first = (spline, at_end)` until a knot that is not
/// interior, or until a ring closes. Returns the uses and the knot where the walk stopped.
fn walk(
    ends: &[(u32, u32)],
    incidences: &BTreeMap<u32, Vec<(usize, bool)>>,
    used: &mut [bool],
    start: u32,
    first: (usize, bool),
) -> Result<(Vec<SplineUse>, u32), AnalysisError> {
    let mut uses = Vec::new();
    let (mut s, mut from_end) = first;
    loop {
        // Every spline index here is one of `ends`', which has one entry per spline.
        if used[s] {
            return Err(AnalysisError::InconsistentWalk {
                knot: start,
                spline: s,
            });
        }
        used[s] = true;
        uses.push(SplineUse {
            spline: s,
            reversed: from_end,
        });
        let (a, b) = ends[s];
        let exit = if from_end { a } else { b };
        let arrival = (s, !from_end);
        let next = match incidences.get(&exit) {
            Some(inc) if inc.len() == 2 => inc.iter().copied().find(|&x| x != arrival),
            _ => None,
        };
        match next {
            Some((s2, e2)) if !used[s2] => {
                s = s2;
                from_end = e2;
            }
            // A ring closes at its first knot; anything else is an interior knot whose other
            // spline was already walked, which index sharing cannot produce.
            Some(_) if exit == start => return Ok((uses, exit)),
            Some((s2, _)) => {
                return Err(AnalysisError::InconsistentWalk {
                    knot: exit,
                    spline: s2,
                })
            }
            None => return Ok((uses, exit)),
        }
    }
}

/// Analyses `curvenet` (its pool is the projection pose): knots, curves, and the counter-clockwise
/// order of curves at each intersection.
///
/// `normal_at(knot, position)` gives the surface normal at an intersection knot — typically
/// `|_, p| surface.closest(p).ok().map(|sp| sp.smooth_normal)`, or a lookup in precomputed normals
/// by knot index. It is called once per intersection; it need not be unit length.
pub fn analyse(
    curvenet: &Curvenet,
    mut normal_at: impl FnMut(u32, Vec3) -> Option<Vec3>,
) -> Result<Topology, AnalysisError> {
    let beziers = checked_beziers(curvenet)?;
    let ends: Vec<(u32, u32)> = curvenet
        .splines
        .iter()
        .map(|&s| spline_ends(curvenet.basis, s))
        .collect();
    let table = KnotTable::new(&ends);
    let curves = walk_curves(&ends, &table)?;
    let fans = fans(&curves, &beziers, table.intersections.len())?;
    let mut intersections = Vec::with_capacity(fans.len());
    for (&knot, fan) in table.intersections.iter().zip(fans) {
        let p = curvenet.points[knot as usize];
        let n = normal_at(knot, p)
            .map(|n| n.as_dvec3())
            .filter(|n| n.is_finite() && n.length() > 0.0)
            .ok_or(AnalysisError::NoNormal { knot })?
            .normalize();
        intersections.push(order_fan(knot, n, &fan)?);
    }
    Ok(Topology {
        knots: table.knots,
        curves,
        intersections,
    })
}

fn kind_of(valence: usize) -> KnotKind {
    match valence {
        0 | 1 => KnotKind::Anchor,
        2 => KnotKind::Interior,
        _ => KnotKind::Intersection,
    }
}

/// The spline ends at every knot and what that makes each knot.
struct KnotTable {
    /// Spline ends `(spline, at_end)` at each knot, in spline order (so every later choice is
    /// deterministic).
    incidences: BTreeMap<u32, Vec<(usize, bool)>>,
    /// By ascending pool index.
    knots: Vec<Knot>,
    /// The intersection knots, ascending: an intersection's index is its position here.
    intersections: Vec<u32>,
}

impl KnotTable {
    fn new(ends: &[(u32, u32)]) -> KnotTable {
        let mut incidences: BTreeMap<u32, Vec<(usize, bool)>> = BTreeMap::new();
        for (s, &(a, b)) in ends.iter().enumerate() {
            incidences.entry(a).or_default().push((s, false));
            incidences.entry(b).or_default().push((s, true));
        }
        let knots: Vec<Knot> = incidences
            .iter()
            .map(|(&index, inc)| Knot {
                index,
                valence: inc.len(),
                kind: kind_of(inc.len()),
            })
            .collect();
        let intersections = knots
            .iter()
            .filter(|k| k.kind == KnotKind::Intersection)
            .map(|k| k.index)
            .collect();
        KnotTable {
            incidences,
            knots,
            intersections,
        }
    }

    /// What a curve ending at knot `k` ends on. Asked only of spline ends, which are all keys of
    /// `incidences`.
    fn curve_end(&self, k: u32) -> CurveEnd {
        match kind_of(self.incidences[&k].len()) {
            KnotKind::Anchor => CurveEnd::Anchor,
            KnotKind::Interior => CurveEnd::Closed,
            KnotKind::Intersection => self
                .intersections
                .binary_search(&k)
                .ok()
                .map_or(CurveEnd::Anchor, CurveEnd::Intersection),
        }
    }
}

/// Every curve: first the chains from each anchor or intersection (in knot order, then in the
/// order of the knot's spline ends), then the rings of interior knots left over.
fn walk_curves(ends: &[(u32, u32)], table: &KnotTable) -> Result<Vec<Curve>, AnalysisError> {
    let incidences = &table.incidences;
    let mut used = vec![false; ends.len()];
    let mut curves = Vec::new();
    for k in &table.knots {
        if k.kind == KnotKind::Interior {
            continue;
        }
        for &(s, at_end) in &incidences[&k.index] {
            if used[s] {
                continue;
            }
            let (uses, end_knot) = walk(ends, incidences, &mut used, k.index, (s, at_end))?;
            curves.push(Curve {
                splines: uses,
                start_knot: k.index,
                end_knot,
                start: table.curve_end(k.index),
                end: table.curve_end(end_knot),
            });
        }
    }
    // Leftovers are rings of interior knots; start each at its lowest spline's first knot.
    for s in 0..ends.len() {
        if used[s] {
            continue;
        }
        let start = ends[s].0;
        let (uses, end_knot) = walk(ends, incidences, &mut used, start, (s, false))?;
        curves.push(Curve {
            splines: uses,
            start_knot: start,
            end_knot,
            start: CurveEnd::Closed,
            end: CurveEnd::Closed,
        });
    }
    Ok(curves)
}

/// A curve leaving an intersection: its spoke, the spline it leaves on and the unit direction it
/// leaves in (not yet projected onto the surface's tangent plane).
type Leaving = (Spoke, usize, DVec3);

/// Per intersection (`count` of them), the curves leaving it, in curve order.
fn fans(
    curves: &[Curve],
    beziers: &[CubicBezier<DVec3>],
    count: usize,
) -> Result<Vec<Vec<Leaving>>, AnalysisError> {
    let mut fans: Vec<Vec<Leaving>> = vec![Vec::new(); count];
    for (c, curve) in curves.iter().enumerate() {
        for (at_end, end) in [(false, curve.start), (true, curve.end)] {
            let CurveEnd::Intersection(i) = end else {
                continue;
            };
            // A walk takes at least one spline.
            let u = if at_end {
                curve.splines[curve.splines.len() - 1]
            } else {
                curve.splines[0]
            };
            let b = &beziers[u.spline];
            // Leaving the knot: forward along the spline if the walk and the spline agree at a
            // start, or disagree at an end.
            let forward = u.reversed == at_end;
            let q = if forward {
                *b
            } else {
                let [p0, p1, p2, p3] = b.0;
                CubicBezier([p3, p2, p1, p0])
            };
            let dir = leaving_direction(&q)
                .ok_or(AnalysisError::ZeroLengthSpline { spline: u.spline })?;
            fans[i].push((Spoke { curve: c, at_end }, u.spline, dir));
        }
    }
    Ok(fans)
}

/// The intersection at `knot`: its fan sorted counter-clockwise around the unit normal `n`, the
/// directions projected onto the plane normal to it.
fn order_fan(knot: u32, n: DVec3, fan: &[Leaving]) -> Result<Intersection, AnalysisError> {
    let mut projected = Vec::with_capacity(fan.len());
    for &(spoke, spline, d) in fan {
        let d = d - n * d.dot(n);
        if d.length() < 1e-6 {
            return Err(AnalysisError::TangentAlongNormal { knot, spline });
        }
        projected.push((spoke, d.normalize()));
    }
    // Three spline ends or more meet here, each a spoke.
    let u = projected[0].1;
    let v = n.cross(u);
    let mut sorted: Vec<(f64, Spoke)> = projected
        .iter()
        .map(|&(spoke, d)| {
            let a = d.dot(v).atan2(d.dot(u));
            (
                if a < 0.0 {
                    a + std::f64::consts::TAU
                } else {
                    a
                },
                spoke,
            )
        })
        .collect();
    // Ties (curves leaving in the same direction) fall back to curve order, then start before end.
    sorted.sort_by(|x, y| {
        x.0.total_cmp(&y.0)
            .then(x.1.curve.cmp(&y.1.curve))
            .then(x.1.at_end.cmp(&y.1.at_end))
    });
    Ok(Intersection {
        knot,
        normal: n,
        angles: sorted.iter().map(|s| s.0).collect(),
        spokes: sorted.into_iter().map(|s| s.1).collect(),
    })
}
