//! Mirroring splines across a plane (the thesis' further-work list), with joint bindings mapped to
//! the other side by name.

use crate::draw::spline_indices;
use crate::error::{AuthorError, End};
use crate::influences::{mirror_joint_name, Influence};
use crate::net::{bez_handle, bez_knot, BoundCurvenet};
use crate::sizing::Options;
use curvenet_geom::Surface;
use glam::Vec3;
use std::collections::HashMap;

/// A plane: the points `x` with `normal · x = offset`, `normal` of unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    normal: Vec3,
    offset: f32,
}

impl Plane {
    /// The plane through `point` perpendicular to `normal` (any length but zero).
    pub fn new(normal: Vec3, point: Vec3) -> Result<Plane, AuthorError> {
        let n = normal
            .try_normalize()
            .ok_or(AuthorError::BadPlane(normal.to_array()))?;
        if !point.is_finite() {
            return Err(AuthorError::NonFinite {
                what: "mirror plane point",
            });
        }
        Ok(Plane {
            normal: n,
            offset: n.dot(point),
        })
    }

    /// The plane x = 0.
    pub fn x_zero() -> Plane {
        Plane {
            normal: Vec3::X,
            offset: 0.0,
        }
    }

    /// A character's left/right symmetry plane: perpendicular to x through the centre of the
    /// surface's bounding box (x = 0 for a character modelled about the origin).
    pub fn character(surface: &Surface) -> Plane {
        let b = surface.bounds();
        let c = if b.is_empty() {
            0.0
        } else {
            0.5 * (b.min.x + b.max.x)
        };
        Plane {
            normal: Vec3::X,
            offset: c,
        }
    }

    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    pub fn reflect(&self, p: Vec3) -> Vec3 {
        p - self.normal * (2.0 * self.signed_distance(p))
    }
}

/// The result of [`BoundCurvenet::mirror_splines`].
#[derive(Clone, Debug, PartialEq)]
pub struct Mirrored {
    /// For every source spline, its mirror image: a new spline, or an existing one already there.
    pub pairs: Vec<(usize, usize)>,
    /// The splines added.
    pub added: Vec<usize>,
}

impl BoundCurvenet {
    /// Adds the mirror image of `splines` (all with `None`) across `plane`.
    ///
    /// A knot within its handle radius of the plane is its own mirror image and is shared by the
    /// spline and its mirror. Another knot's image is its reflection moved onto the surface — or,
    /// when an existing knot lies within the handle radius of that place, the existing knot (so a
    /// half-mirrored rig connects to what is already there). Knots mirrored in one call stay
    /// connected as their originals were. Handles are reflected and carried by their knot's
    /// snap. A mirror image that is already in the curvenet (same knots, handles within the
    /// radius) is not added again, so mirroring twice adds nothing the second time. PointInfluences map
    /// to the other side's joints by [`mirror_joint_name`]; an error if that joint is missing.
    pub fn mirror_splines(
        &mut self,
        surface: &Surface,
        plane: &Plane,
        splines: Option<&[usize]>,
        options: &Options,
    ) -> Result<Mirrored, AuthorError> {
        self.edit(|net| {
            let sources: Vec<usize> = match splines {
                Some(s) => s.to_vec(),
                None => (0..net.num_splines()).collect(),
            };
            for &s in &sources {
                net.check_spline(s)?;
            }
            let basis = net.basis();
            let mut images: HashMap<u32, u32> = HashMap::new();
            let mut pairs = Vec::with_capacity(sources.len());
            let mut added = Vec::new();
            for &s in &sources {
                let bez = net.bezier(s);
                let mut refl = bez.map(|p| plane.reflect(p));
                let mut ends = [0u32; 2];
                let mut radius = 0.0f32;
                for (e, end) in [End::Start, End::End].into_iter().enumerate() {
                    let k = net.knot_of(s, end)?;
                    let pos = net.curvenet.points[k as usize];
                    let r = options.sizing.radius(surface, &surface.closest(pos)?);
                    radius = radius.max(r);
                    let image = if plane.signed_distance(pos).abs() <= r {
                        k
                    } else if let Some(&m) = images.get(&k) {
                        m
                    } else {
                        let target = surface.closest(refl[bez_knot(end)])?.position;
                        let existing = net
                            .knots()
                            .into_iter()
                            .filter(|&q| q != k)
                            .map(|q| (q, net.curvenet.points[q as usize].distance(target)))
                            .filter(|&(_, d)| d <= r)
                            .min_by(|a, b| a.1.total_cmp(&b.1));
                        let m = match existing {
                            Some((q, _)) => q,
                            None => {
                                let inf = net.mirror_influences(k)?;
                                let w = net.widths[k as usize];
                                net.push_point(target, inf, w)?
                            }
                        };
                        images.insert(k, m);
                        m
                    };
                    let at = net.curvenet.points[image as usize];
                    let d = at - refl[bez_knot(end)];
                    refl[bez_knot(end)] = at;
                    refl[bez_handle(end)] += d;
                    ends[e] = image;
                }
                if ends[0] == ends[1] {
                    return Err(AuthorError::CollapsesSpline {
                        spline: s,
                        start: ends[0],
                        end: ends[1],
                    });
                }
                if let Some(t) = net.find_spline_like(ends, &refl, radius) {
                    pairs.push((s, t));
                    continue;
                }
                let handle = |net: &mut BoundCurvenet, k: u32, p: Vec3| {
                    let inf = net.influences.per_point[k as usize].clone();
                    let w = net.widths[k as usize];
                    net.push_point(p, inf, w)
                };
                let h0 = handle(net, ends[0], refl[1])?;
                let h3 = handle(net, ends[1], refl[2])?;
                let t = net.push_spline(spline_indices(basis, ends[0], h0, ends[1], h3), Some(s));
                net.write_bezier(t, refl);
                pairs.push((s, t));
                added.push(t);
            }
            Ok(Mirrored { pairs, added })
        })
    }

    /// Reflects the whole curvenet across `plane` in place: every knot goes to its reflection moved
    /// onto the surface, handles are reflected and carried by their knot's snap, and every binding
    /// moves to the other side's joints. On a surface symmetric about the plane, reflecting twice
    /// gives the curvenet back.
    pub fn reflect(&mut self, surface: &Surface, plane: &Plane) -> Result<(), AuthorError> {
        self.edit(|net| {
            let beziers: Vec<[Vec3; 4]> = (0..net.num_splines()).map(|s| net.bezier(s)).collect();
            let mut targets: HashMap<u32, Vec3> = HashMap::new();
            for k in net.knots() {
                let p = plane.reflect(net.curvenet.points[k as usize]);
                targets.insert(k, surface.closest(p)?.position);
            }
            for (s, bez) in beziers.into_iter().enumerate() {
                let mut refl = bez.map(|p| plane.reflect(p));
                for end in [End::Start, End::End] {
                    let k = net.knot_of(s, end)?;
                    let at = targets.get(&k).copied().unwrap_or(refl[bez_knot(end)]);
                    let d = at - refl[bez_knot(end)];
                    refl[bez_knot(end)] = at;
                    refl[bez_handle(end)] += d;
                }
                net.write_bezier(s, refl);
            }
            let mirrored: Vec<Vec<Influence>> = (0..net.num_points() as u32)
                .map(|p| net.mirror_influences(p))
                .collect::<Result<_, _>>()?;
            net.influences.per_point = mirrored;
            Ok(())
        })
    }

    /// Point `p`'s influences with every joint replaced by its mirror-named joint.
    fn mirror_influences(&self, p: u32) -> Result<Vec<Influence>, AuthorError> {
        self.influences
            .of_point(p)
            .iter()
            .map(|&(j, w)| {
                let name = self
                    .influences
                    .joints
                    .get(j as usize)
                    .cloned()
                    .unwrap_or_default();
                let other = mirror_joint_name(&name);
                match self.influences.joint_index(&other) {
                    Some(m) => Ok((m, w)),
                    None => Err(AuthorError::UnmirroredJoint {
                        joint: name,
                        mirrored: other,
                    }),
                }
            })
            .collect()
    }

    /// An existing spline between knots `ends` (either way round) whose Bézier points are within
    /// `tolerance` of `bez`.
    fn find_spline_like(&self, ends: [u32; 2], bez: &[Vec3; 4], tolerance: f32) -> Option<usize> {
        (0..self.num_splines()).find(|&t| {
            let (a, b) = match (self.knot_of(t, End::Start), self.knot_of(t, End::End)) {
                (Ok(a), Ok(b)) => (a, b),
                _ => return false,
            };
            let mut other = self.bezier(t);
            if a == ends[1] && b == ends[0] {
                other.reverse();
            } else if !(a == ends[0] && b == ends[1]) {
                return false;
            }
            other
                .iter()
                .zip(bez)
                .all(|(p, q)| p.distance(*q) <= tolerance)
        })
    }
}
