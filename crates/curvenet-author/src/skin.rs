//! Binding knots by the skin under them: a knot layered on a skinned mesh takes the mesh's joint
//! influences interpolated at its surface point, so UsdSkel moves it with the surface it sits on.
//!
//! Skinning is linear in the weights, so a knot weighted as the barycentric blend of its
//! triangle's vertex weights lands where that triangle's skinned vertices would put it, up to
//! how much the joint transforms differ across one triangle: on the skinned surface within a
//! small part of an element's size. Keeping only the mesh's own number of influences per point
//! (its `elementSize`, the strongest ones, renormalised) is what a renderer's skinning of the
//! mesh can hold too.

use crate::error::AuthorError;
use crate::influences::{normalise, Influence};
use crate::net::BoundCurvenet;
use curvenet_geom::Surface;
use curvenet_model::Influences;
use glam::Vec3;

/// A skinned mesh, for reading the influences at places on it.
pub struct SkinSampler<'a> {
    /// The mesh's polygons (not a limit surface: the influences live on its vertices), in the
    /// space the knots are given in.
    surface: &'a Surface,
    /// Per vertex of the mesh, in the skeleton's joint order: the joints the curvenet's
    /// [`crate::PointInfluences::joints`] index.
    influences: &'a Influences,
    /// The most influences a knot keeps (the mesh's `elementSize`).
    limit: usize,
}

impl<'a> SkinSampler<'a> {
    /// A sampler over `surface` (the mesh's own polygons, vertex for vertex) and the mesh's
    /// `influences` (as read: remapped to the skeleton's order).
    pub fn new(surface: &'a Surface, influences: &'a Influences) -> SkinSampler<'a> {
        SkinSampler {
            surface,
            influences,
            limit: influences.per_point().max(1),
        }
    }

    /// The influences at the surface point nearest `p`: the vertices' weights blended
    /// barycentrically, joints summed, the strongest [`SkinSampler::new`]'s limit kept and
    /// renormalised.
    pub fn at(&self, p: Vec3) -> Result<Vec<Influence>, AuthorError> {
        let hit = self.surface.closest(p)?;
        let tri = self.surface.triangles()[hit.triangle];
        let mut sum: Vec<Influence> = Vec::new();
        for (&v, &b) in tri.iter().zip(&hit.barycentric) {
            let (joints, weights) = self.influences.of_point(v as usize);
            for (&j, &w) in joints.iter().zip(weights) {
                let w = w * b.max(0.0);
                match sum.iter_mut().find(|(k, _)| *k == j) {
                    Some(e) => e.1 += w,
                    None => sum.push((j, w)),
                }
            }
        }
        // Strongest first; equal weights by joint, so the result does not depend on the order
        // the triangle lists its vertices in.
        sum.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        sum.truncate(self.limit);
        let inf = normalise(&sum);
        if inf.is_empty() {
            return Err(AuthorError::NoSkinWeights {
                triangle: hit.triangle,
            });
        }
        Ok(inf)
    }
}

impl BoundCurvenet {
    /// Binds each of `knots` by the skin under it ([`SkinSampler::at`] its position), replacing
    /// its binding; the handles of every spline at the knot get the same influences, so they
    /// turn with it. Nothing changes when one knot fails.
    pub fn bind_knots_from_skin(
        &mut self,
        knots: &[u32],
        skin: &SkinSampler,
    ) -> Result<(), AuthorError> {
        self.edit(|net| {
            for &k in knots {
                net.splines_at(k)?;
                let inf = skin.at(net.points()[k as usize])?;
                net.set_knot_influences(k, &inf)?;
            }
            Ok(())
        })
    }
}
