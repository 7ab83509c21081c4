//! Drawing splines from two surface points (thesis §3.2 and §4.2.3, algorithms 9 and 11).

use crate::error::{AuthorError, End};
use crate::net::{handle_slot, knot_slot, tangent_direction, BoundCurvenet};
use crate::sizing::Options;
use curvenet_geom::{Surface, SurfacePoint};
use curvenet_model::Basis;
use glam::Vec3;

/// One resolved stroke end.
struct Anchor {
    /// An existing knot this end snapped onto.
    knot: Option<u32>,
    at: SurfacePoint,
    radius: f32,
}

impl BoundCurvenet {
    /// Each knot with the distance within which a drawn end merges into it under `options`:
    /// the handle radius at the knot's closest surface point (an end measures it where it lands,
    /// which near the knot is the same), or 0 when `options` do not merge. What an editor draws
    /// around the knots a stroke can start from or end on.
    pub fn merge_radii(
        &self,
        surface: &Surface,
        options: &Options,
    ) -> Result<Vec<(u32, f32)>, AuthorError> {
        self.knots()
            .into_iter()
            .map(|k| {
                let at = surface.closest(self.curvenet.points[k as usize])?;
                let r = match options.merge {
                    true => options.sizing.radius(surface, &at),
                    false => 0.0,
                };
                Ok((k, r))
            })
            .collect()
    }

    /// Draws one spline per stroke `(from, to)`, in order; returns the new splines' indices.
    ///
    /// Each end is snapped to its closest surface point (an error if that is farther than
    /// `options.snap`). With `options.merge`, an end within the handle radius of an existing knot
    /// — including knots drawn earlier in the same call — reuses that knot. The tangent handles
    /// follow the thesis' construction: the chord is projected onto each end's tangent plane (the
    /// plane through the knot perpendicular to the smooth surface normal) and the handle placed a
    /// third of the chord's length along that direction, so the curve leaves each end tangent to
    /// the surface. For Catmull-Rom the outer control points are the chord reflected in each end's
    /// tangent plane — a chord's length behind the start, ahead of the end — snapped onto the
    /// surface, so every control point lies on the surface.
    pub fn draw(
        &mut self,
        surface: &Surface,
        strokes: &[(Vec3, Vec3)],
        options: &Options,
    ) -> Result<Vec<usize>, AuthorError> {
        self.edit(|net| {
            strokes
                .iter()
                .enumerate()
                .map(|(i, &(a, b))| net.draw_one(surface, i, a, b, options))
                .collect()
        })
    }

    /// Draws one spline from `from` to `to` (see [`BoundCurvenet::draw`]).
    pub fn draw_spline(
        &mut self,
        surface: &Surface,
        from: Vec3,
        to: Vec3,
        options: &Options,
    ) -> Result<usize, AuthorError> {
        self.edit(|net| net.draw_one(surface, 0, from, to, options))
    }

    fn anchor(
        &self,
        surface: &Surface,
        stroke: usize,
        end: End,
        p: Vec3,
        options: &Options,
    ) -> Result<Anchor, AuthorError> {
        if !p.is_finite() {
            return Err(AuthorError::NonFinite {
                what: "stroke point",
            });
        }
        let at = surface.closest(p)?;
        let tolerance = options.snap.distance(surface, &at);
        if at.distance.is_nan() || tolerance.is_nan() || at.distance > tolerance {
            return Err(AuthorError::OffSurface {
                stroke,
                end,
                distance: at.distance,
                tolerance,
            });
        }
        let radius = options.sizing.radius(surface, &at);
        if options.merge {
            // Algorithm 9: the closest existing knot within the threshold takes the point's place.
            let nearest = self
                .knots()
                .into_iter()
                .map(|k| (k, self.curvenet.points[k as usize].distance(at.position)))
                .filter(|&(_, d)| d <= radius)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((k, _)) = nearest {
                let at = surface.closest(self.curvenet.points[k as usize])?;
                return Ok(Anchor {
                    knot: Some(k),
                    at,
                    radius,
                });
            }
        }
        Ok(Anchor {
            knot: None,
            at,
            radius,
        })
    }

    fn draw_one(
        &mut self,
        surface: &Surface,
        stroke: usize,
        from: Vec3,
        to: Vec3,
        options: &Options,
    ) -> Result<usize, AuthorError> {
        let a = self.anchor(surface, stroke, End::Start, from, options)?;
        let b = self.anchor(surface, stroke, End::End, to, options)?;
        let pos = |x: &Anchor| match x.knot {
            Some(k) => self.curvenet.points[k as usize],
            None => x.at.position,
        };
        let (p0, p3) = (pos(&a), pos(&b));
        let chord = p3 - p0;
        let scale = surface
            .local_edge_length_at(&a.at)
            .max(surface.local_edge_length_at(&b.at));
        if (a.knot.is_some() && a.knot == b.knot) || chord.length() <= 1e-6 * scale {
            return Err(AuthorError::DegenerateStroke { stroke });
        }
        // Thesis §3.2: the other end projected onto this end's tangent plane gives the direction.
        let n0 = a.at.smooth_normal;
        let n3 = b.at.smooth_normal;
        let mut t0 = tangent_direction(chord, n0);
        let mut t3 = tangent_direction(chord, n3);
        if t0.is_none() {
            t0 = t3.and_then(|t| tangent_direction(t, n0));
        }
        if t3.is_none() {
            t3 = t0.and_then(|t| tangent_direction(t, n3));
        }
        let t0 = t0.ok_or(AuthorError::NoTangent {
            stroke,
            end: End::Start,
        })?;
        let t3 = t3.ok_or(AuthorError::NoTangent {
            stroke,
            end: End::End,
        })?;
        let len = chord.length();
        let basis = self.basis();
        let (h0, h3) = match basis {
            Basis::Bezier => (p0 + t0 * (len / 3.0), p3 - t3 * (len / 3.0)),
            Basis::CatmullRom => (
                surface.closest(p0 - t0 * len)?.position,
                surface.closest(p3 + t3 * len)?.position,
            ),
        };
        let knot = |net: &mut BoundCurvenet, x: &Anchor, p: Vec3| match x.knot {
            Some(k) => Ok(k),
            None => net.push_point(p, Vec::new(), 2.0 * x.radius),
        };
        let k0 = knot(self, &a, p0)?;
        let k3 = knot(self, &b, p3)?;
        let handle = |net: &mut BoundCurvenet, k: u32, p: Vec3| {
            let inf = net.influences.per_point[k as usize].clone();
            let w = net.widths[k as usize];
            net.push_point(p, inf, w)
        };
        let i0 = handle(self, k0, h0)?;
        let i3 = handle(self, k3, h3)?;
        Ok(self.push_spline(spline_indices(basis, k0, i0, k3, i3), None))
    }
}

/// A spline's four indices from its knots and handles.
pub(crate) fn spline_indices(basis: Basis, k0: u32, h0: u32, k3: u32, h3: u32) -> [u32; 4] {
    let mut s = [0u32; 4];
    s[knot_slot(basis, End::Start)] = k0;
    s[handle_slot(basis, End::Start)] = h0;
    s[knot_slot(basis, End::End)] = k3;
    s[handle_slot(basis, End::End)] = h3;
    s
}
