//! [`BoundCurvenet`]: a curvenet, its joint bindings and its control-point display sizes, kept
//! consistent by every operation.

use crate::error::{AuthorError, End, InvariantError};
use crate::influences::{Influence, PointInfluences};
use crate::sizing::HandleSizing;
use curvenet_geom::{CubicBezier, Surface};
use curvenet_model::{Basis, Curvenet};
use glam::Vec3;

/// A curvenet with the joint binding and display width of every control point.
///
/// The fields are private so that the invariants [`BoundCurvenet::validate`] checks hold between
/// operations; [`BoundCurvenet::from_parts`] validates what it is given and
/// [`BoundCurvenet::into_parts`] hands the pieces back for writing.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundCurvenet {
    pub(crate) curvenet: Curvenet,
    pub(crate) influences: PointInfluences,
    pub(crate) widths: Vec<f32>,
}

/// Where the points and splines of a curvenet went after an operation that removes some: entry
/// `i` is the new index of old point (spline) `i`, or `None` if it was removed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Remap {
    pub points: Vec<Option<u32>>,
    pub splines: Vec<Option<usize>>,
}

/// What a control point is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Role {
    /// A spline endpoint, shared by these splines at these ends.
    Knot(Vec<(usize, End)>),
    /// The tangent handle of one spline at one end.
    Handle { spline: usize, end: End },
    /// Used by no spline (never the case in a valid curvenet).
    Unused,
}

/// An empty curvenet with the schema's fallback settings.
pub fn empty_curvenet(basis: Basis) -> Curvenet {
    Curvenet::new(basis)
}

/// The spline index slot of a spline's knot at `end`: Bézier 0 / 3, Catmull-Rom 1 / 2.
pub fn knot_slot(basis: Basis, end: End) -> usize {
    match (basis, end) {
        (Basis::Bezier, End::Start) => 0,
        (Basis::Bezier, End::End) => 3,
        (Basis::CatmullRom, End::Start) => 1,
        (Basis::CatmullRom, End::End) => 2,
    }
}

/// The spline index slot of the tangent handle belonging to the knot at `end`: Bézier 1 / 2; for
/// Catmull-Rom the outer control point before / after the span, 0 / 3, which sets that knot's
/// tangent.
pub fn handle_slot(basis: Basis, end: End) -> usize {
    match (basis, end) {
        (Basis::Bezier, End::Start) => 1,
        (Basis::Bezier, End::End) => 2,
        (Basis::CatmullRom, End::Start) => 0,
        (Basis::CatmullRom, End::End) => 3,
    }
}

/// Which end (and knot or handle) a spline slot is.
pub(crate) fn slot_end(basis: Basis, slot: usize) -> (End, bool) {
    let is_knot = slot == knot_slot(basis, End::Start) || slot == knot_slot(basis, End::End);
    let end = if slot == knot_slot(basis, End::Start) || slot == handle_slot(basis, End::Start) {
        End::Start
    } else {
        End::End
    };
    (end, is_knot)
}

/// Bézier slot of a spline end's knot (0 / 3) and handle (1 / 2).
pub(crate) fn bez_knot(end: End) -> usize {
    match end {
        End::Start => 0,
        End::End => 3,
    }
}

pub(crate) fn bez_handle(end: End) -> usize {
    match end {
        End::Start => 1,
        End::End => 2,
    }
}

impl BoundCurvenet {
    /// An empty curvenet in `basis` whose points may bind to `joints` (UsdSkel joint paths).
    pub fn new(basis: Basis, joints: Vec<String>) -> Result<BoundCurvenet, AuthorError> {
        let net = BoundCurvenet {
            curvenet: empty_curvenet(basis),
            influences: PointInfluences::unbound(joints, 0),
            widths: Vec::new(),
        };
        net.validate()?;
        Ok(net)
    }

    /// Takes an existing curvenet (e.g. read from a rig layer) with its bindings and one display
    /// width per point, and checks every invariant of [`BoundCurvenet::validate`].
    pub fn from_parts(
        curvenet: Curvenet,
        influences: PointInfluences,
        widths: Vec<f32>,
    ) -> Result<BoundCurvenet, AuthorError> {
        let net = BoundCurvenet {
            curvenet,
            influences,
            widths,
        };
        net.validate()?;
        Ok(net)
    }

    pub fn into_parts(self) -> (Curvenet, PointInfluences, Vec<f32>) {
        (self.curvenet, self.influences, self.widths)
    }

    pub fn curvenet(&self) -> &Curvenet {
        &self.curvenet
    }

    pub fn influences(&self) -> &PointInfluences {
        &self.influences
    }

    /// Display size (USD `widths`, a diameter) of every control point.
    pub fn widths(&self) -> &[f32] {
        &self.widths
    }

    pub fn basis(&self) -> Basis {
        self.curvenet.basis
    }

    pub fn points(&self) -> &[Vec3] {
        &self.curvenet.points
    }

    pub fn splines(&self) -> &[[u32; 4]] {
        &self.curvenet.splines
    }

    pub fn num_points(&self) -> usize {
        self.curvenet.points.len()
    }

    pub fn num_splines(&self) -> usize {
        self.curvenet.splines.len()
    }

    /// The knots, sorted.
    pub fn knots(&self) -> Vec<u32> {
        self.curvenet.knots()
    }

    /// Spline `s` as a Bézier segment.
    pub fn segment(&self, spline: usize) -> Result<CubicBezier, AuthorError> {
        self.check_spline(spline)?;
        Ok(CubicBezier(self.bezier(spline)))
    }

    /// The knot of spline `s` at `end`.
    pub fn knot_of(&self, spline: usize, end: End) -> Result<u32, AuthorError> {
        self.check_spline(spline)?;
        Ok(self.curvenet.splines[spline][knot_slot(self.basis(), end)])
    }

    /// The tangent handle of spline `s` at `end`.
    pub fn handle_of(&self, spline: usize, end: End) -> Result<u32, AuthorError> {
        self.check_spline(spline)?;
        Ok(self.curvenet.splines[spline][handle_slot(self.basis(), end)])
    }

    /// Whether `point` is a knot, a handle or unused.
    pub fn role(&self, point: u32) -> Result<Role, AuthorError> {
        self.check_point(point)?;
        let basis = self.basis();
        let mut knot = Vec::new();
        for (s, sp) in self.curvenet.splines.iter().enumerate() {
            for (slot, &p) in sp.iter().enumerate() {
                if p != point {
                    continue;
                }
                let (end, is_knot) = slot_end(basis, slot);
                if !is_knot {
                    return Ok(Role::Handle { spline: s, end });
                }
                knot.push((s, end));
            }
        }
        Ok(if knot.is_empty() {
            Role::Unused
        } else {
            Role::Knot(knot)
        })
    }

    /// The splines (and their ends) meeting at knot `point`; an error if it is a handle.
    pub fn splines_at(&self, point: u32) -> Result<Vec<(usize, End)>, AuthorError> {
        match self.role(point)? {
            Role::Knot(v) => Ok(v),
            Role::Handle { spline, end } => Err(AuthorError::NotAKnot { point, spline, end }),
            Role::Unused => Err(InvariantError::UnusedPoint(point).into()),
        }
    }

    /// Checks the invariants every operation keeps:
    /// * spline indices are in range and every point is used by some spline;
    /// * a spline's two knots differ and it uses no point twice;
    /// * a tangent handle (Bézier slots 1, 2; Catmull-Rom outer slots 0, 3) belongs to exactly one
    ///   spline and is never a knot;
    /// * one binding list and one width per point; joints in range, weights positive, normalised,
    ///   no joint twice, joint names distinct;
    /// * points are finite, widths finite and not negative.
    ///
    /// That a handle is bound like its knot is a convention every operation keeps for the knots
    /// it touches, not an invariant, so that a rig authored otherwise can still be loaded and
    /// edited; [`BoundCurvenet::tangents_follow`] checks it.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let n = self.curvenet.points.len();
        if let Some(i) = self.curvenet.points.iter().position(|p| !p.is_finite()) {
            return Err(InvariantError::NonFinitePoint(i));
        }
        if self.widths.len() != n {
            return Err(InvariantError::LengthMismatch {
                what: "widths",
                len: self.widths.len(),
                points: n,
            });
        }
        if let Some(point) = self
            .widths
            .iter()
            .position(|w| !(w.is_finite() && *w >= 0.0))
        {
            return Err(InvariantError::BadWidth {
                point,
                width: self.widths[point],
            });
        }
        self.influences.check(n)?;
        let basis = self.basis();
        // For every point: the spline using it as a handle, and whether any spline uses it at all.
        let mut handle_owner: Vec<Option<usize>> = vec![None; n];
        let mut knot_user: Vec<Option<usize>> = vec![None; n];
        for (s, sp) in self.curvenet.splines.iter().enumerate() {
            for (slot, &p) in sp.iter().enumerate() {
                if p as usize >= n {
                    return Err(InvariantError::IndexOutOfRange {
                        spline: s,
                        slot,
                        point: p,
                        points: n,
                    });
                }
                if sp[..slot].contains(&p) {
                    let (k0, k1) = (
                        sp[knot_slot(basis, End::Start)],
                        sp[knot_slot(basis, End::End)],
                    );
                    if k0 == k1 {
                        return Err(InvariantError::CollapsedSpline { spline: s, knot: p });
                    }
                    return Err(InvariantError::RepeatedPoint {
                        spline: s,
                        point: p,
                    });
                }
            }
            for (slot, &p) in sp.iter().enumerate() {
                let (_, is_knot) = slot_end(basis, slot);
                let p = p as usize;
                if is_knot {
                    if let Some(other) = handle_owner[p] {
                        return Err(InvariantError::SharedHandle {
                            point: p as u32,
                            spline: other,
                            other: s,
                        });
                    }
                    knot_user[p] = Some(s);
                } else {
                    if let Some(other) = handle_owner[p].or(knot_user[p]) {
                        return Err(InvariantError::SharedHandle {
                            point: p as u32,
                            spline: s,
                            other,
                        });
                    }
                    handle_owner[p] = Some(s);
                }
            }
        }
        if let Some(p) = (0..n).find(|&p| handle_owner[p].is_none() && knot_user[p].is_none()) {
            return Err(InvariantError::UnusedPoint(p as u32));
        }
        Ok(())
    }

    /// Checks that every tangent handle has exactly its knot's influences ("tangents follow").
    pub fn tangents_follow(&self) -> Result<(), InvariantError> {
        let basis = self.basis();
        let inf = |p: u32| self.influences.per_point.get(p as usize);
        for (s, sp) in self.curvenet.splines.iter().enumerate() {
            for end in [End::Start, End::End] {
                let knot = sp[knot_slot(basis, end)];
                let handle = sp[handle_slot(basis, end)];
                if inf(knot) != inf(handle) {
                    return Err(InvariantError::HandleNotFollowingKnot {
                        handle,
                        knot,
                        spline: s,
                    });
                }
            }
        }
        Ok(())
    }

    /// Recomputes every control point's display width with `sizing`: a knot gets the size at its
    /// closest surface point, a handle its knot's.
    pub fn resize_handles(
        &mut self,
        surface: &Surface,
        sizing: &HandleSizing,
    ) -> Result<(), AuthorError> {
        self.edit(|net| {
            let basis = net.basis();
            for s in 0..net.num_splines() {
                for end in [End::Start, End::End] {
                    let sp = net.curvenet.splines[s];
                    let k = sp[knot_slot(basis, end)] as usize;
                    let at = surface.closest(net.curvenet.points[k])?;
                    let w = 2.0 * sizing.radius(surface, &at);
                    net.widths[k] = w;
                    net.widths[sp[handle_slot(basis, end)] as usize] = w;
                }
            }
            Ok(())
        })
    }

    // ---- crate-internal helpers ----

    /// Runs `f` on a copy and keeps the copy only if `f` succeeds and the result is valid, so a
    /// failed operation modifies nothing.
    pub(crate) fn edit<R>(
        &mut self,
        f: impl FnOnce(&mut BoundCurvenet) -> Result<R, AuthorError>,
    ) -> Result<R, AuthorError> {
        let mut copy = self.clone();
        let r = f(&mut copy)?;
        copy.validate()?;
        *self = copy;
        Ok(r)
    }

    pub(crate) fn check_spline(&self, spline: usize) -> Result<(), AuthorError> {
        if spline >= self.num_splines() {
            return Err(AuthorError::SplineOutOfRange {
                spline,
                splines: self.num_splines(),
            });
        }
        Ok(())
    }

    pub(crate) fn check_point(&self, point: u32) -> Result<(), AuthorError> {
        if point as usize >= self.num_points() {
            return Err(AuthorError::PointOutOfRange {
                point,
                points: self.num_points(),
            });
        }
        Ok(())
    }

    /// Bézier control points of spline `s` (assumed in range).
    pub(crate) fn bezier(&self, s: usize) -> [Vec3; 4] {
        let p = self.curvenet.splines[s].map(|i| self.curvenet.points[i as usize]);
        self.basis().to_bezier(p).0
    }

    /// Writes Bézier `b` into spline `s`'s four control points (encoded in the curvenet's basis).
    pub(crate) fn write_bezier(&mut self, s: usize, b: [Vec3; 4]) {
        let p = self.basis().from_bezier(CubicBezier(b));
        let idx = self.curvenet.splines[s];
        for k in 0..4 {
            self.curvenet.points[idx[k] as usize] = p[k];
        }
    }

    /// Appends a control point.
    pub(crate) fn push_point(
        &mut self,
        position: Vec3,
        influences: Vec<Influence>,
        width: f32,
    ) -> Result<u32, AuthorError> {
        let i =
            u32::try_from(self.curvenet.points.len()).map_err(|_| AuthorError::TooManyPoints)?;
        if i == u32::MAX {
            return Err(AuthorError::TooManyPoints);
        }
        self.curvenet.points.push(position);
        self.influences.per_point.push(influences);
        self.widths.push(width);
        Ok(i)
    }

    /// Appends a spline, extending per-spline wire parameters (when authored per spline) with
    /// the value of spline `like` or the curvenet-wide value.
    pub(crate) fn push_spline(&mut self, indices: [u32; 4], like: Option<usize>) -> usize {
        let n = self.curvenet.splines.len();
        let wire = &mut self.curvenet.wire;
        if wire.spline_dropoff_distances.len() == n {
            let v = like
                .and_then(|s| wire.spline_dropoff_distances.get(s).copied())
                .unwrap_or(wire.dropoff_distance);
            wire.spline_dropoff_distances.push(v);
        }
        if wire.spline_scales.len() == n {
            let v = like
                .and_then(|s| wire.spline_scales.get(s).copied())
                .unwrap_or(wire.scale);
            wire.spline_scales.push(v);
        }
        self.curvenet.splines.push(indices);
        n
    }

    /// Removes the splines for which `keep` is false (and their per-spline wire parameters), then
    /// every point no spline uses; returns where everything went.
    pub(crate) fn remove_splines_and_compact(&mut self, keep: &[bool]) -> Remap {
        let n = self.curvenet.splines.len();
        let mut splines = Vec::with_capacity(n);
        let mut next = 0usize;
        for &k in keep.iter().take(n) {
            splines.push(k.then(|| {
                next += 1;
                next - 1
            }));
        }
        let wire = &mut self.curvenet.wire;
        for list in [&mut wire.spline_dropoff_distances, &mut wire.spline_scales] {
            if list.len() == n {
                let mut i = 0;
                list.retain(|_| {
                    i += 1;
                    keep.get(i - 1).copied().unwrap_or(true)
                });
            }
        }
        let mut i = 0;
        self.curvenet.splines.retain(|_| {
            i += 1;
            keep.get(i - 1).copied().unwrap_or(true)
        });
        let points = self.compact_points();
        Remap { points, splines }
    }

    /// Removes every point no spline uses, renumbering the rest in order.
    pub(crate) fn compact_points(&mut self) -> Vec<Option<u32>> {
        let n = self.curvenet.points.len();
        let mut used = vec![false; n];
        for sp in &self.curvenet.splines {
            for &p in sp {
                if let Some(u) = used.get_mut(p as usize) {
                    *u = true;
                }
            }
        }
        let mut remap = vec![None; n];
        let mut next = 0u32;
        for p in 0..n {
            if used[p] {
                remap[p] = Some(next);
                next += 1;
            }
        }
        let mut k = 0;
        self.curvenet.points.retain(|_| {
            k += 1;
            used[k - 1]
        });
        let mut k = 0;
        self.influences.per_point.retain(|_| {
            k += 1;
            used.get(k - 1).copied().unwrap_or(false)
        });
        let mut k = 0;
        self.widths.retain(|_| {
            k += 1;
            used.get(k - 1).copied().unwrap_or(false)
        });
        for sp in &mut self.curvenet.splines {
            for p in sp.iter_mut() {
                if let Some(Some(q)) = remap.get(*p as usize) {
                    *p = *q;
                }
            }
        }
        remap
    }
}

/// `v` projected into the plane with unit normal `n`, normalised; `None` where `v` is (nearly)
/// along `n`.
pub(crate) fn tangent_direction(v: Vec3, n: Vec3) -> Option<Vec3> {
    let t = v - n * v.dot(n);
    let len = t.length();
    if len.is_finite() && len > 1e-6 * v.length() && len > 0.0 {
        Some(t / len)
    } else {
        None
    }
}
