//! A curvenet as the paper encodes it: a pool of control points in the projection pose plus four
//! indices per cubic spline. Shared indices — not proximity — connect splines.

use crate::Param;
use curvenet_geom::{CubicBezier, Vector};
use glam::Vec3;
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Basis {
    Bezier,
    CatmullRom,
}

impl Basis {
    /// The Bézier traced by a spline's four control points in this basis (in either precision).
    pub fn to_bezier<V: Vector>(self, p: [V; 4]) -> CubicBezier<V> {
        match self {
            Basis::Bezier => CubicBezier(p),
            Basis::CatmullRom => CubicBezier::from_catmull_rom(p),
        }
    }

    /// The four control points in this basis that trace `b` exactly.
    pub fn from_bezier<V: Vector>(self, b: CubicBezier<V>) -> [V; 4] {
        match self {
            Basis::Bezier => b.0,
            Basis::CatmullRom => b.to_catmull_rom(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum DeformerMethod {
    Profile,
    Wire,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum RestPose {
    /// Deform from the pose the curvenet was drawn in.
    Projection,
    /// Layer on the mesh as skinning and the preceding curvenets left it.
    Preceding,
}

/// The profile deformer's parameters (`curvenet:profile:*`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct ProfileParams {
    /// How far the deformation reaches from the curves, in the mesh's units; 0 derives it from
    /// the curvenet, infinity is no limit (`curvenet_profile::deformer::Reach`).
    pub dropoff_distance: f32,
}

/// The wire deformer's parameters, with Maya's names and defaults.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct WireParams {
    pub dropoff_distance: f32,
    pub spline_dropoff_distances: Vec<f32>,
    pub scale: f32,
    pub spline_scales: Vec<f32>,
    pub rotation: f32,
    pub tension: f32,
    pub crossing_effect: f32,
    pub local_influence: f32,
}

/// A pool or index list that does not make a curvenet. Messages leave the array unnamed (`has 7
/// entries…`, `[5] = 40 is out of range…`): the caller names [`CurvenetError::param`] in its own
/// terms.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CurvenetError {
    #[error("has {0} entries; it needs 4 per spline")]
    NotMultipleOfFour(usize),
    #[error("[{at}] = {index} is out of range for {points} points")]
    IndexOutOfRange {
        at: usize,
        index: i64,
        points: usize,
    },
    #[error("[{0}] is not finite")]
    NonFinitePoint(usize),
}

impl CurvenetError {
    /// The array at fault.
    pub fn param(&self) -> Param {
        match self {
            CurvenetError::NotMultipleOfFour(_) | CurvenetError::IndexOutOfRange { .. } => {
                Param::SplineIndices
            }
            CurvenetError::NonFinitePoint(_) => Param::Points,
        }
    }
}

/// The curvenet's geometry and settings (schema fallbacks already applied).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Curvenet {
    #[serde(skip)]
    pub points: Vec<Vec3>,
    #[serde(skip)]
    pub splines: Vec<[u32; 4]>,
    pub basis: Basis,
    pub samples_per_spline: i32,
    pub deformer: DeformerMethod,
    pub rest_pose: RestPose,
    pub order: i32,
    pub envelope: f32,
    /// How far a knot may be from the surface, relative to the mesh's bounding-box diagonal;
    /// 0 leaves it to the tool's default.
    pub surface_tolerance: f32,
    pub profile: ProfileParams,
    pub wire: WireParams,
}

impl Curvenet {
    /// An empty curvenet whose settings are the schema's fallbacks (a test in curvenet-usd holds
    /// the two together).
    pub fn new(basis: Basis) -> Curvenet {
        Curvenet {
            points: Vec::new(),
            splines: Vec::new(),
            basis,
            samples_per_spline: 5,
            deformer: DeformerMethod::Profile,
            rest_pose: RestPose::Projection,
            order: 0,
            envelope: 1.0,
            surface_tolerance: 0.0,
            profile: ProfileParams {
                dropoff_distance: 0.0,
            },
            wire: WireParams {
                dropoff_distance: 1.0,
                spline_dropoff_distances: Vec::new(),
                scale: 1.0,
                spline_scales: Vec::new(),
                rotation: 1.0,
                tension: 1.0,
                crossing_effect: 0.0,
                local_influence: 0.0,
            },
        }
    }

    /// Splits the flat index list into splines, checking every index against the pool.
    pub fn splines_from_indices(
        indices: &[i32],
        num_points: usize,
    ) -> Result<Vec<[u32; 4]>, CurvenetError> {
        if !indices.len().is_multiple_of(4) {
            return Err(CurvenetError::NotMultipleOfFour(indices.len()));
        }
        if let Some(at) = indices
            .iter()
            .position(|&i| i < 0 || i as usize >= num_points)
        {
            return Err(CurvenetError::IndexOutOfRange {
                at,
                index: indices[at].into(),
                points: num_points,
            });
        }
        Ok(indices
            .chunks_exact(4)
            .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32, c[3] as u32])
            .collect())
    }

    /// Spline `s` as a Bézier segment over `points` (the pool in any pose).
    pub fn segment(&self, points: &[Vec3], s: usize) -> CubicBezier {
        self.basis
            .to_bezier(self.splines[s].map(|i| points[i as usize]))
    }

    /// The control points that move with knot `k`: the knot and, for Bézier, the tangent handles
    /// of every spline ending there.
    pub fn knot_group(&self, k: u32) -> Vec<u32> {
        let mut group = vec![k];
        if self.basis == Basis::Bezier {
            for s in &self.splines {
                if s[0] == k {
                    group.push(s[1]);
                }
                if s[3] == k {
                    group.push(s[2]);
                }
            }
        }
        group.sort_unstable();
        group.dedup();
        group
    }

    /// Knots: the control points that are spline endpoints (for Bézier, indices 0 and 3).
    pub fn knots(&self) -> Vec<u32> {
        let mut k: Vec<u32> = match self.basis {
            Basis::Bezier => self.splines.iter().flat_map(|s| [s[0], s[3]]).collect(),
            Basis::CatmullRom => self.splines.iter().flat_map(|s| [s[1], s[2]]).collect(),
        };
        k.sort_unstable();
        k.dedup();
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_split_into_splines_and_are_checked() {
        assert_eq!(
            Curvenet::splines_from_indices(&[0, 1, 2, 3, 3, 4, 5, 6], 7).unwrap(),
            vec![[0, 1, 2, 3], [3, 4, 5, 6]]
        );
        assert_eq!(
            Curvenet::splines_from_indices(&[0, 1, 2], 7),
            Err(CurvenetError::NotMultipleOfFour(3))
        );
        assert_eq!(
            Curvenet::splines_from_indices(&[0, 1, 2, 9], 7),
            Err(CurvenetError::IndexOutOfRange {
                at: 3,
                index: 9,
                points: 7
            })
        );
    }
}
