//! The joint influences of a curvenet's control points (its skin binding), in an editable form.
//!
//! The read side ([`curvenet_model::Influences`]) is UsdSkel's packed, validated layout. Authoring
//! needs something that grows and shrinks with the point pool, so here every control point has its
//! own short list of `(joint index, weight)` pairs into a list of joint names (UsdSkel's
//! `skel:joints`). A point with an empty list is unbound. Weights of a bound point are positive and
//! add up to 1; one joint at weight 1 is the thesis' parent constraint, several are a blended
//! constraint. [`PointInfluences::to_packed`] packs them back into UsdSkel's layout
//! ([`curvenet_model::Influences`], what `jointIndices` / `jointWeights` hold).

use crate::error::{AuthorError, InvariantError};
use curvenet_model::Influences;

/// One joint's share of a point: `(joint index into PointInfluences::joints, weight)`.
pub type Influence = (u32, f32);

/// Per-point joint influences over a list of joint names.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointInfluences {
    /// The joints influences refer to, as UsdSkel joint paths (e.g. `Hips/Spine/L_Arm`).
    pub joints: Vec<String>,
    /// One list per control point; empty for an unbound point.
    pub per_point: Vec<Vec<Influence>>,
}

impl PointInfluences {
    /// Every one of `num_points` points unbound.
    pub fn unbound(joints: Vec<String>, num_points: usize) -> PointInfluences {
        PointInfluences {
            joints,
            per_point: vec![Vec::new(); num_points],
        }
    }

    /// Reads UsdSkel primvars (`element_size` pairs per point, or one set for every point when
    /// `rigid`, i.e. constant interpolation). Zero weights are dropped, repeated joints summed and
    /// each point's weights normalised to add up to 1.
    pub fn from_primvars(
        joints: Vec<String>,
        indices: &[i32],
        weights: &[f32],
        element_size: usize,
        rigid: bool,
        num_points: usize,
    ) -> Result<PointInfluences, AuthorError> {
        if indices.len() != weights.len() {
            return Err(InvariantError::LengthMismatch {
                what: "jointWeights",
                len: weights.len(),
                points: indices.len(),
            }
            .into());
        }
        let element_size = element_size.max(1);
        let sets = if rigid { 1 } else { num_points };
        if Some(indices.len()) != element_size.checked_mul(sets) {
            return Err(InvariantError::LengthMismatch {
                what: "jointIndices",
                len: indices.len(),
                points: sets,
            }
            .into());
        }
        let mut per_set = Vec::with_capacity(sets);
        for set in 0..sets {
            let mut inf: Vec<Influence> = Vec::new();
            for k in set * element_size..(set + 1) * element_size {
                let (j, w) = (indices[k], weights[k]);
                if j < 0 || j as usize >= joints.len() {
                    return Err(InvariantError::JointOutOfRange {
                        point: set,
                        joint: j.max(0) as u32,
                        joints: joints.len(),
                    }
                    .into());
                }
                if !w.is_finite() || w < 0.0 {
                    return Err(AuthorError::BadWeight {
                        joint: joints[j as usize].clone(),
                        weight: w,
                    });
                }
                inf.push((j as u32, w));
            }
            per_set.push(normalise(&inf));
        }
        let per_point = if rigid {
            vec![per_set.pop().unwrap_or_default(); num_points]
        } else {
            per_set
        };
        Ok(PointInfluences { joints, per_point })
    }

    /// The index of joint `name`.
    pub fn joint_index(&self, name: &str) -> Option<u32> {
        self.joints.iter().position(|j| j == name).map(|i| i as u32)
    }

    /// The influences of `point` (empty when unbound or out of range).
    pub fn of_point(&self, point: u32) -> &[Influence] {
        self.per_point
            .get(point as usize)
            .map_or(&[][..], Vec::as_slice)
    }

    /// Packs the lists in UsdSkel's layout (vertex interpolation, indices into
    /// [`PointInfluences::joints`]): `elementSize` is the largest number of influences any point
    /// has (at least 1); shorter lists are padded with joint 0 at weight 0, and an unbound point
    /// is all zero weights.
    pub fn to_packed(&self) -> Influences {
        let element_size = self
            .per_point
            .iter()
            .map(Vec::len)
            .max()
            .unwrap_or(0)
            .max(1);
        let mut indices = Vec::with_capacity(element_size * self.per_point.len());
        let mut weights = Vec::with_capacity(indices.capacity());
        for inf in &self.per_point {
            for k in 0..element_size {
                let (j, w) = inf.get(k).copied().unwrap_or((0, 0.0));
                indices.push(j);
                weights.push(w);
            }
        }
        Influences::from_packed(indices, weights, element_size)
    }

    /// Checks joint indices, weights and the point count.
    pub fn check(&self, num_points: usize) -> Result<(), InvariantError> {
        if self.per_point.len() != num_points {
            return Err(InvariantError::LengthMismatch {
                what: "bindings",
                len: self.per_point.len(),
                points: num_points,
            });
        }
        for (i, name) in self.joints.iter().enumerate() {
            if self.joints[..i].contains(name) {
                return Err(InvariantError::DuplicateJointName(name.clone()));
            }
        }
        for (point, inf) in self.per_point.iter().enumerate() {
            let mut sum = 0.0f32;
            for (k, &(joint, weight)) in inf.iter().enumerate() {
                if joint as usize >= self.joints.len() {
                    return Err(InvariantError::JointOutOfRange {
                        point,
                        joint,
                        joints: self.joints.len(),
                    });
                }
                if !weight.is_finite() || weight <= 0.0 {
                    return Err(InvariantError::BadWeight {
                        point,
                        joint,
                        weight,
                    });
                }
                if inf[..k].iter().any(|&(j, _)| j == joint) {
                    return Err(InvariantError::DuplicateJoint { point, joint });
                }
                sum += weight;
            }
            if !inf.is_empty() && (sum - 1.0).abs() > curvenet_model::WEIGHT_SUM_TOLERANCE {
                return Err(InvariantError::NotNormalised { point, sum });
            }
        }
        Ok(())
    }
}

/// Sums repeated joints, drops zero weights and scales the rest to add up to 1 (empty if nothing
/// is left). Weights are assumed finite and not negative.
pub(crate) fn normalise(inf: &[Influence]) -> Vec<Influence> {
    let mut out: Vec<Influence> = Vec::with_capacity(inf.len());
    for &(j, w) in inf {
        if w <= 0.0 || !w.is_finite() {
            continue;
        }
        match out.iter_mut().find(|(k, _)| *k == j) {
            Some(e) => e.1 += w,
            None => out.push((j, w)),
        }
    }
    let sum: f32 = out.iter().map(|e| e.1).sum();
    if !(sum > 0.0 && sum.is_finite()) {
        return Vec::new();
    }
    for e in &mut out {
        e.1 /= sum;
    }
    out
}

/// The weighted mix of several points' influences: each list scaled by its weight, summed and
/// normalised. Unbound lists contribute nothing.
pub(crate) fn blend(parts: &[(&[Influence], f32)]) -> Vec<Influence> {
    let all: Vec<Influence> = parts
        .iter()
        .flat_map(|(inf, s)| inf.iter().map(move |&(j, w)| (j, w * s)))
        .collect();
    normalise(&all)
}

/// The name of the joint on the other side of the character, by the usual naming conventions:
/// `L_` / `R_` (and `l_` / `r_`) prefixes, `_L` / `_R`, `_l` / `_r`, `.L` / `.R` suffixes, and
/// the words `Left` / `Right` (also `left`, `LEFT`) anywhere. The rules apply to every component of
/// a UsdSkel joint path (`/`) and namespaced name (`:`), and applying them twice gives the name
/// back. A name no rule matches (a centre joint such as `Hips/Spine`) mirrors to itself.
pub fn mirror_joint_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    let mut token = String::new();
    for c in name.chars() {
        if matches!(c, '/' | ':' | '|') {
            out.push_str(&mirror_token(&token));
            out.push(c);
            token.clear();
        } else {
            token.push(c);
        }
    }
    out.push_str(&mirror_token(&token));
    out
}

fn mirror_token(t: &str) -> String {
    const PREFIXES: [(&str, &str); 4] = [("L_", "R_"), ("R_", "L_"), ("l_", "r_"), ("r_", "l_")];
    const SUFFIXES: [(&str, &str); 8] = [
        ("_L", "_R"),
        ("_R", "_L"),
        ("_l", "_r"),
        ("_r", "_l"),
        (".L", ".R"),
        (".R", ".L"),
        (".l", ".r"),
        (".r", ".l"),
    ];
    let mut head = "";
    let mut rest = t;
    for (from, to) in PREFIXES {
        if let Some(r) = rest.strip_prefix(from) {
            head = to;
            rest = r;
            break;
        }
    }
    let mut tail = "";
    for (from, to) in SUFFIXES {
        if let Some(r) = rest.strip_suffix(from) {
            tail = to;
            rest = r;
            break;
        }
    }
    let mut out = String::with_capacity(t.len() + 2);
    out.push_str(head);
    out.push_str(&swap_words(rest));
    out.push_str(tail);
    out
}

/// Swaps the words Left and Right (in title, lower and upper case) where they stand as words:
/// title case at a camel-case boundary (not followed by a lower-case letter); lower case not
/// preceded by a letter nor followed by a lower-case letter; upper case not touching another
/// upper-case letter. So `LeftArm`, `upper_left_arm`, `LEFT_ARM` swap and `Bright` does not.
fn swap_words(s: &str) -> String {
    const WORDS: [(&str, &str); 6] = [
        ("Left", "Right"),
        ("Right", "Left"),
        ("left", "right"),
        ("right", "left"),
        ("LEFT", "RIGHT"),
        ("RIGHT", "LEFT"),
    ];
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len() + 2);
    let mut i = 0;
    'scan: while i < chars.len() {
        for (from, to) in WORDS {
            let w: Vec<char> = from.chars().collect();
            if chars.len() - i < w.len() || chars[i..i + w.len()] != w[..] {
                continue;
            }
            let prev = if i == 0 { None } else { Some(chars[i - 1]) };
            let next = chars.get(i + w.len()).copied();
            let ok = if from.chars().all(|c| c.is_ascii_uppercase()) {
                !prev.is_some_and(|c| c.is_ascii_uppercase())
                    && !next.is_some_and(|c| c.is_ascii_uppercase())
            } else if from.chars().all(|c| c.is_ascii_lowercase()) {
                !prev.is_some_and(|c| c.is_alphabetic()) && !next.is_some_and(|c| c.is_lowercase())
            } else {
                !next.is_some_and(|c| c.is_lowercase())
            };
            if ok {
                out.push_str(to);
                i += w.len();
                continue 'scan;
            }
        }
        out.push(chars[i]);
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_names_mirror_by_convention_and_back() {
        let pairs = [
            ("L_arm", "R_arm"),
            ("l_leg", "r_leg"),
            ("arm_l", "arm_r"),
            ("Arm_L", "Arm_R"),
            ("hand.L", "hand.R"),
            ("LeftArm", "RightArm"),
            ("upperLeftArm", "upperRightArm"),
            ("mixamorig:LeftHand", "mixamorig:RightHand"),
            (
                "Hips/Spine/L_Shoulder/L_Elbow",
                "Hips/Spine/R_Shoulder/R_Elbow",
            ),
            ("upper_left_arm", "upper_right_arm"),
            ("leftLeg", "rightLeg"),
            ("LEFT_ARM", "RIGHT_ARM"),
            ("LeftRight", "RightLeft"),
        ];
        for (a, b) in pairs {
            assert_eq!(mirror_joint_name(a), b, "{a}");
            assert_eq!(mirror_joint_name(b), a, "{b}");
        }
        for centre in [
            "Hips/Spine",
            "Bright",
            "Copyright",
            "Lower",
            "Rib",
            "BRIGHT",
            "Lefty",
            "Leg_Lo",
            "",
        ] {
            assert_eq!(mirror_joint_name(centre), centre);
        }
    }

    #[test]
    fn primvars_round_trip_with_normalisation() {
        let joints = vec!["a".to_string(), "b".to_string()];
        let b = PointInfluences::from_primvars(
            joints.clone(),
            &[0, 1, 1, 0, 0, 0],
            &[1.0, 3.0, 2.0, 0.0, 0.0, 0.0],
            2,
            false,
            3,
        )
        .unwrap();
        assert_eq!(b.per_point[0], vec![(0, 0.25), (1, 0.75)]);
        assert_eq!(b.per_point[1], vec![(1, 1.0)]);
        assert!(b.per_point[2].is_empty());
        b.check(3).unwrap();
        let p = b.to_packed();
        assert_eq!(p.per_point(), 2);
        assert_eq!(
            p.arrays(),
            (
                &[0, 1, 1, 0, 0, 0][..],
                &[0.25, 0.75, 1.0, 0.0, 0.0, 0.0][..]
            )
        );
        // Constant interpolation: one set for every point.
        let r = PointInfluences::from_primvars(joints.clone(), &[1], &[2.0], 1, true, 2).unwrap();
        assert_eq!(r.per_point, vec![vec![(1, 1.0)]; 2]);
        // Malformed arrays are errors.
        assert!(
            PointInfluences::from_primvars(joints.clone(), &[0, 2], &[1.0, 1.0], 1, false, 2)
                .is_err()
        );
        assert!(PointInfluences::from_primvars(joints.clone(), &[0], &[1.0], 1, false, 2).is_err());
        assert!(matches!(
            PointInfluences::from_primvars(joints, &[0, 1], &[1.0, f32::NAN], 1, false, 2),
            Err(AuthorError::BadWeight { .. })
        ));
    }
}
