//! Editing the network: deleting splines (algorithm 10), merging knots (algorithm 12), separating
//! a knot (algorithm 13) and sliding a knot along the surface (§4.2.4, "make live").

use crate::error::{AuthorError, End};
use crate::influences::blend;
use crate::net::{bez_handle, bez_knot, knot_slot, tangent_direction, BoundCurvenet, Remap};
use curvenet_geom::{Surface, SurfacePoint};
use glam::Vec3;

/// The result of a merge.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The knot the merged knots became (its index after compaction).
    pub knot: u32,
    /// Where every point went: the merged knots but one are removed.
    pub remap: Remap,
}

impl BoundCurvenet {
    /// Deletes splines. Their handles go with them, and so do their knots unless another spline
    /// still uses them; the remaining points are renumbered in order, bindings and widths with
    /// them. Splines after a deleted one move down.
    pub fn delete_splines(&mut self, splines: &[usize]) -> Result<Remap, AuthorError> {
        self.edit(|net| {
            let mut keep = vec![true; net.num_splines()];
            for &s in splines {
                net.check_spline(s)?;
                keep[s] = false;
            }
            Ok(net.remove_splines_and_compact(&keep))
        })
    }

    /// Merges knots into one: their mean position, moved onto the surface. Every spline that
    /// ended at one of them now ends at the merged knot, its handle carried along by the same
    /// displacement as its knot (so the curve keeps its end tangent). The merged knot keeps the
    /// lowest index and takes the mean of the knots' bindings (unbound knots add nothing) and the
    /// largest width; the others are removed and the points renumbered. Refused if two of the
    /// knots are the ends of one spline, which would collapse it.
    pub fn merge_knots(&mut self, surface: &Surface, knots: &[u32]) -> Result<Merged, AuthorError> {
        self.edit(|net| {
            let mut ks = knots.to_vec();
            ks.sort_unstable();
            ks.dedup();
            let mut incident = Vec::with_capacity(ks.len());
            for &k in &ks {
                incident.push(net.splines_at(k)?);
            }
            if ks.len() < 2 {
                return Err(AuthorError::TooFewKnots(ks.len()));
            }
            for list in &incident {
                for &(s, _) in list {
                    let (a, b) = (net.knot_of(s, End::Start)?, net.knot_of(s, End::End)?);
                    if ks.binary_search(&a).is_ok() && ks.binary_search(&b).is_ok() {
                        return Err(AuthorError::CollapsesSpline {
                            spline: s,
                            start: a,
                            end: b,
                        });
                    }
                }
            }
            let mean = ks
                .iter()
                .map(|&k| net.curvenet.points[k as usize])
                .sum::<Vec3>()
                / ks.len() as f32;
            let target = surface.closest(mean)?.position;
            let survivor = ks[0];
            let parts: Vec<_> = ks
                .iter()
                .map(|&k| (net.influences.of_point(k), 1.0))
                .collect();
            let inf = blend(&parts);
            let width = ks
                .iter()
                .map(|&k| net.widths[k as usize])
                .fold(0.0f32, f32::max);
            let basis = net.basis();
            let mut edited = Vec::new();
            for (i, &k) in ks.iter().enumerate() {
                let delta = target - net.curvenet.points[k as usize];
                for &(s, end) in &incident[i] {
                    let mut b = net.bezier(s);
                    b[bez_knot(end)] = target;
                    b[bez_handle(end)] += delta;
                    net.curvenet.splines[s][knot_slot(basis, end)] = survivor;
                    edited.push((s, end, b));
                }
            }
            net.widths[survivor as usize] = width;
            net.influences.per_point[survivor as usize] = inf.clone();
            for &(s, end, b) in &edited {
                net.write_bezier(s, b);
                let h = net.handle_of(s, end)? as usize;
                net.influences.per_point[h] = inf.clone();
                net.widths[h] = width;
            }
            let keep = vec![true; net.num_splines()];
            let remap = net.remove_splines_and_compact(&keep);
            let knot = remap
                .points
                .get(survivor as usize)
                .copied()
                .flatten()
                .unwrap_or(survivor);
            Ok(Merged { knot, remap })
        })
    }

    /// Gives each spline meeting at `knot` its own copy of it, at the same place with the same
    /// binding and width, so the splines can be moved apart. The first spline keeps `knot`;
    /// returns the knot of every spline that met there, in spline order.
    pub fn separate_knot(&mut self, knot: u32) -> Result<Vec<u32>, AuthorError> {
        self.edit(|net| {
            let incident = net.splines_at(knot)?;
            let basis = net.basis();
            let mut out = Vec::with_capacity(incident.len());
            for (i, &(s, end)) in incident.iter().enumerate() {
                if i == 0 {
                    out.push(knot);
                    continue;
                }
                let copy = net.push_point(
                    net.curvenet.points[knot as usize],
                    net.influences.per_point[knot as usize].clone(),
                    net.widths[knot as usize],
                )?;
                net.curvenet.splines[s][knot_slot(basis, end)] = copy;
                out.push(copy);
            }
            Ok(out)
        })
    }

    /// Moves `knot` by `offset` and back onto the surface (its closest point). Each of its
    /// handles moves by the knot's displacement and is then turned into the new tangent plane
    /// (keeping its length), so the curves still leave the knot tangent to the surface. Returns
    /// where on the surface the knot landed.
    pub fn slide_knot(
        &mut self,
        surface: &Surface,
        knot: u32,
        offset: Vec3,
    ) -> Result<SurfacePoint, AuthorError> {
        self.edit(|net| {
            if !offset.is_finite() {
                return Err(AuthorError::NonFinite {
                    what: "slide offset",
                });
            }
            let incident = net.splines_at(knot)?;
            let old = net.curvenet.points[knot as usize];
            let at = surface.closest(old + offset)?;
            let new = at.position;
            let mut edited = Vec::with_capacity(incident.len());
            for &(s, end) in &incident {
                let mut b = net.bezier(s);
                // Carried by the knot's displacement, the handle keeps its offset from the knot.
                let arm = b[bez_handle(end)] - old;
                let turned = match tangent_direction(arm, at.smooth_normal) {
                    Some(dir) => dir * arm.length(),
                    None => arm,
                };
                b[bez_knot(end)] = new;
                b[bez_handle(end)] = new + turned;
                edited.push((s, b));
            }
            for (s, b) in edited {
                net.write_bezier(s, b);
            }
            Ok(at)
        })
    }
}
