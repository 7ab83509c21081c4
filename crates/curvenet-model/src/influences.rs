//! Joint influences as UsdSkel lays them out: `elementSize` (joint index, weight) pairs per point,
//! or one set shared by every point when the primvars have constant interpolation (UsdSkel's rigid
//! case). Weights are kept as authored: UsdSkel does not renormalise them when skinning.

/// How far from 1 the weights of a bound point may sum before `check` reports them and before an
/// edited binding counts as not normalised. UsdSkel does not renormalise, so a sum off by more
/// shows as a point pulled toward (or away from) the skeleton's origin; 1e-3 admits weights typed
/// to three decimals and float round-off, and nothing a renderer would show.
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-3;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InfluenceError {
    #[error("jointIndices has {indices} entries but jointWeights has {weights}")]
    LengthMismatch { indices: usize, weights: usize },
    #[error("elementSize must be at least 1, got {0}")]
    BadElementSize(i64),
    #[error("{influences} influences at elementSize {element_size} do not cover {points} points")]
    WrongCount {
        influences: usize,
        element_size: usize,
        points: usize,
    },
    #[error("jointIndices[{at}] = {index} is out of range for {joints} joints")]
    JointOutOfRange {
        at: usize,
        index: i64,
        joints: usize,
    },
    #[error("jointWeights[{at}] = {weight} is not finite")]
    NonFiniteWeight { at: usize, weight: f32 },
}

/// Validated joint influences, with indices already remapped to skeleton order.
#[derive(Clone, Debug, PartialEq)]
pub struct Influences {
    indices: Vec<u32>,
    weights: Vec<f32>,
    per_point: usize,
    rigid: bool,
}

impl Influences {
    /// Checks raw primvar arrays against the point count and the joint count, and maps each index
    /// through `joint_map` (the prim's `skel:joints` order onto the skeleton's), if given.
    pub fn new(
        indices: &[i32],
        weights: &[f32],
        element_size: i64,
        rigid: bool,
        num_points: usize,
        joint_map: Option<&[usize]>,
        num_joints: usize,
    ) -> Result<Influences, InfluenceError> {
        if indices.len() != weights.len() {
            return Err(InfluenceError::LengthMismatch {
                indices: indices.len(),
                weights: weights.len(),
            });
        }
        if element_size < 1 {
            return Err(InfluenceError::BadElementSize(element_size));
        }
        let per_point = element_size as usize;
        let expected = if rigid {
            per_point
        } else {
            per_point * num_points
        };
        if indices.len() != expected {
            return Err(InfluenceError::WrongCount {
                influences: indices.len(),
                element_size: per_point,
                points: if rigid { 1 } else { num_points },
            });
        }
        let local_joints = joint_map.map_or(num_joints, <[usize]>::len);
        let mut mapped = Vec::with_capacity(indices.len());
        for (at, &i) in indices.iter().enumerate() {
            if i < 0 || i as usize >= local_joints {
                return Err(InfluenceError::JointOutOfRange {
                    at,
                    index: i.into(),
                    joints: local_joints,
                });
            }
            let j = joint_map.map_or(i as usize, |m| m[i as usize]);
            mapped.push(j as u32);
        }
        if let Some(at) = weights.iter().position(|w| !w.is_finite()) {
            return Err(InfluenceError::NonFiniteWeight {
                at,
                weight: weights[at],
            });
        }
        Ok(Influences {
            indices: mapped,
            weights: weights.to_vec(),
            per_point,
            rigid,
        })
    }

    /// Influences this project's own code packed (authoring, refinement): `per_point` pairs per
    /// point, so there is nothing to validate. The indices are into the joint list they were
    /// packed against (an edited curvenet's `skel:joints`, or the skeleton's order).
    pub fn from_packed(indices: Vec<u32>, weights: Vec<f32>, per_point: usize) -> Influences {
        debug_assert!(per_point >= 1 && indices.len() == weights.len());
        debug_assert!(indices.len().is_multiple_of(per_point.max(1)));
        Influences {
            indices,
            weights,
            per_point,
            rigid: false,
        }
    }

    /// Whether every point shares one set of influences (constant interpolation).
    /// The influences of `points[k]` for each `k`: a face-varying primvar's, from its
    /// face-vertices' points. Rigid influences stay as they are.
    pub fn gathered(&self, points: &[u32]) -> Influences {
        if self.rigid {
            return self.clone();
        }
        let mut indices = Vec::with_capacity(points.len() * self.per_point);
        let mut weights = Vec::with_capacity(points.len() * self.per_point);
        for &p in points {
            let (i, w) = self.of_point(p as usize);
            indices.extend_from_slice(i);
            weights.extend_from_slice(w);
        }
        Influences {
            indices,
            weights,
            per_point: self.per_point,
            rigid: false,
        }
    }

    pub fn is_rigid(&self) -> bool {
        self.rigid
    }

    pub fn per_point(&self) -> usize {
        self.per_point
    }

    /// The flat index and weight arrays (`per_point` entries per point, or one set when rigid).
    pub fn arrays(&self) -> (&[u32], &[f32]) {
        (&self.indices, &self.weights)
    }

    /// The joint indices and weights that act on point `p`.
    pub fn of_point(&self, p: usize) -> (&[u32], &[f32]) {
        let start = if self.rigid { 0 } else { p * self.per_point };
        let end = start + self.per_point;
        (&self.indices[start..end], &self.weights[start..end])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_influences_are_named() {
        let e = Influences::new(&[0, 1], &[1.0], 1, false, 2, None, 2).unwrap_err();
        assert_eq!(
            e,
            InfluenceError::LengthMismatch {
                indices: 2,
                weights: 1
            }
        );
        let e = Influences::new(&[0, 1, 0], &[1.0; 3], 1, false, 2, None, 2).unwrap_err();
        assert!(matches!(e, InfluenceError::WrongCount { .. }));
        let e = Influences::new(&[0, 5], &[1.0; 2], 1, false, 2, None, 2).unwrap_err();
        assert_eq!(
            e,
            InfluenceError::JointOutOfRange {
                at: 1,
                index: 5,
                joints: 2
            }
        );
        let e = Influences::new(&[0, 0], &[1.0, f32::NAN], 1, false, 2, None, 2).unwrap_err();
        assert!(matches!(e, InfluenceError::NonFiniteWeight { at: 1, .. }));
        // Gathered per face-vertex: each takes its point's influences.
        let two =
            Influences::new(&[0, 1, 1, 0], &[0.25, 0.75, 0.5, 0.5], 2, false, 2, None, 2).unwrap();
        let g = two.gathered(&[1, 0, 1]);
        assert_eq!(g.of_point(0), two.of_point(1));
        assert_eq!(g.of_point(1), two.of_point(0));
        assert_eq!(g.of_point(2), two.of_point(1));
        // Indices go through the prim's own joint order.
        let i = Influences::new(&[0, 1], &[1.0; 2], 1, false, 2, Some(&[3, 1]), 4).unwrap();
        assert_eq!(i.of_point(0).0, &[3]);
    }
}
