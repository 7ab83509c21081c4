//! Skeleton topology and posing with UsdSkel's conventions.
//!
//! Joints are named by paths (`hip/knee/ankle`); a joint's parent is the joint named by its parent
//! path, and a joint whose parent path is not in the list is a root. Parents must come before
//! children, as UsdSkel requires, so world transforms can be accumulated in one forward pass.

use curvenet_geom::xform::trs;
use glam::{DMat4, DQuat, DVec3};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkelError {
    #[error("joint {index} ({name}) is listed before its parent")]
    MisorderedParent { index: usize, name: String },
    #[error("joint {name} is listed twice")]
    DuplicateJoint { name: String },
    #[error("{attr} has {actual} entries for {joints} joints")]
    WrongLength {
        attr: &'static str,
        actual: usize,
        joints: usize,
    },
    #[error("animation joint {name} is not a joint of the skeleton")]
    UnknownAnimJoint { name: String },
    #[error("joint {name} is not animated and the skeleton has no restTransforms to fill it")]
    NoRestForJoint { name: String },
    #[error("animation {attr}[{index}] is not finite")]
    NonFinite { attr: &'static str, index: usize },
}

/// A skeleton's topology and its two reference poses.
#[derive(Clone, Debug)]
pub struct Skeleton {
    pub joints: Vec<String>,
    pub parents: Vec<Option<usize>>,
    /// World-space (skeleton-space) joint transforms at bind time, one per joint.
    pub bind_world: Vec<DMat4>,
    /// Joint-local rest transforms; empty when the skeleton authors none.
    pub rest_local: Vec<DMat4>,
    inverse_bind: Vec<DMat4>,
}

impl Skeleton {
    pub fn new(
        joints: Vec<String>,
        bind_world: Vec<DMat4>,
        rest_local: Vec<DMat4>,
    ) -> Result<Skeleton, SkelError> {
        let n = joints.len();
        if bind_world.len() != n {
            return Err(SkelError::WrongLength {
                attr: "bindTransforms",
                actual: bind_world.len(),
                joints: n,
            });
        }
        if !rest_local.is_empty() && rest_local.len() != n {
            return Err(SkelError::WrongLength {
                attr: "restTransforms",
                actual: rest_local.len(),
                joints: n,
            });
        }
        let mut index = std::collections::HashMap::with_capacity(n);
        for (i, name) in joints.iter().enumerate() {
            if index.insert(name.as_str(), i).is_some() {
                return Err(SkelError::DuplicateJoint { name: name.clone() });
            }
        }
        let mut parents = Vec::with_capacity(n);
        for (i, name) in joints.iter().enumerate() {
            let parent = name
                .rsplit_once('/')
                .and_then(|(p, _)| index.get(p).copied());
            if parent.is_some_and(|p| p >= i) {
                return Err(SkelError::MisorderedParent {
                    index: i,
                    name: name.clone(),
                });
            }
            parents.push(parent);
        }
        let inverse_bind = bind_world.iter().map(DMat4::inverse).collect();
        Ok(Skeleton {
            joints,
            parents,
            bind_world,
            rest_local,
            inverse_bind,
        })
    }

    pub fn len(&self) -> usize {
        self.joints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j == name)
    }

    /// Skeleton-space transforms from joint-local ones (`UsdSkelConcatJointTransforms`).
    pub fn world_from_local(&self, local: &[DMat4]) -> Vec<DMat4> {
        let mut world: Vec<DMat4> = Vec::with_capacity(local.len());
        for (i, l) in local.iter().enumerate() {
            let w = match self.parents[i] {
                Some(p) => world[p] * *l,
                None => *l,
            };
            world.push(w);
        }
        world
    }

    /// Skinning transforms — bind pose to posed, in skeleton space — from joint-local transforms.
    /// In USD's row-vector terms this is `inverse(bind) · world`.
    pub fn skinning_from_local(&self, local: &[DMat4]) -> Vec<DMat4> {
        self.world_from_local(local)
            .iter()
            .zip(&self.inverse_bind)
            .map(|(w, ib)| *w * *ib)
            .collect()
    }
}

/// One frame of a SkelAnimation's joint components, in the animation's own joint order.
#[derive(Clone, Debug, Default)]
pub struct JointPose {
    pub translations: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    pub scales: Vec<DVec3>,
}

/// Maps an animation's joint order onto a skeleton's (`UsdSkelAnimMapper`), filling joints the
/// animation does not drive from the skeleton's rest transforms.
#[derive(Clone, Debug)]
pub struct AnimMap {
    /// For each skeleton joint, the animation joint that drives it.
    source: Vec<Option<usize>>,
    anim_len: usize,
}

impl AnimMap {
    pub fn new(skel: &Skeleton, anim_joints: &[String]) -> Result<AnimMap, SkelError> {
        let mut source = vec![None; skel.len()];
        for (a, name) in anim_joints.iter().enumerate() {
            let s = skel
                .joint_index(name)
                .ok_or_else(|| SkelError::UnknownAnimJoint { name: name.clone() })?;
            source[s] = Some(a);
        }
        if skel.rest_local.is_empty() {
            if let Some(s) = source.iter().position(Option::is_none) {
                return Err(SkelError::NoRestForJoint {
                    name: skel.joints[s].clone(),
                });
            }
        }
        Ok(AnimMap {
            source,
            anim_len: anim_joints.len(),
        })
    }

    /// Whether the animation drives no joint (UsdSkel then poses the skeleton at rest).
    pub fn is_empty(&self) -> bool {
        self.anim_len == 0
    }

    /// Joint-local transforms in skeleton order for one frame of the animation.
    pub fn local_transforms(
        &self,
        skel: &Skeleton,
        pose: &JointPose,
    ) -> Result<Vec<DMat4>, SkelError> {
        for (attr, len) in [
            ("translations", pose.translations.len()),
            ("rotations", pose.rotations.len()),
            ("scales", pose.scales.len()),
        ] {
            if len != self.anim_len {
                return Err(SkelError::WrongLength {
                    attr,
                    actual: len,
                    joints: self.anim_len,
                });
            }
        }
        check_pose_finite(pose)?;
        Ok(self
            .source
            .iter()
            .enumerate()
            .map(|(s, src)| match src {
                Some(a) => trs(pose.translations[*a], pose.rotations[*a], pose.scales[*a]),
                None => skel.rest_local[s],
            })
            .collect())
    }
}

fn check_pose_finite(pose: &JointPose) -> Result<(), SkelError> {
    let bad = |attr, index| Err(SkelError::NonFinite { attr, index });
    if let Some(i) = pose.translations.iter().position(|v| !v.is_finite()) {
        return bad("translations", i);
    }
    if let Some(i) = pose.rotations.iter().position(|q| !q.is_finite()) {
        return bad("rotations", i);
    }
    if let Some(i) = pose.scales.iter().position(|v| !v.is_finite()) {
        return bad("scales", i);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Skeleton {
        let joints = vec!["a".to_string(), "a/b".to_string(), "a/b/c".to_string()];
        let bind = (0..3)
            .map(|i| DMat4::from_translation(DVec3::new(0.0, i as f64, 0.0)))
            .collect();
        let rest = (0..3)
            .map(|i| DMat4::from_translation(DVec3::new(0.0, if i == 0 { 0.0 } else { 1.0 }, 0.0)))
            .collect();
        Skeleton::new(joints, bind, rest).unwrap()
    }

    #[test]
    fn rest_pose_gives_identity_skinning() {
        let s = chain();
        assert_eq!(s.parents, vec![None, Some(0), Some(1)]);
        for k in s.skinning_from_local(&s.rest_local) {
            assert!(k.abs_diff_eq(DMat4::IDENTITY, 1e-12));
        }
    }

    #[test]
    fn partial_animation_is_filled_from_rest() {
        let s = chain();
        let map = AnimMap::new(&s, &["a/b".to_string()]).unwrap();
        let pose = JointPose {
            translations: vec![DVec3::new(0.0, 1.0, 0.0)],
            rotations: vec![DQuat::from_rotation_x(1.0)],
            scales: vec![DVec3::ONE],
        };
        let local = map.local_transforms(&s, &pose).unwrap();
        assert_eq!(local[0], s.rest_local[0]);
        assert_eq!(local[2], s.rest_local[2]);
        assert!(local[1].abs_diff_eq(
            trs(pose.translations[0], pose.rotations[0], DVec3::ONE),
            1e-12
        ));
    }

    #[test]
    fn bad_skeletons_and_animations_are_rejected() {
        let bind = vec![DMat4::IDENTITY; 2];
        let e = Skeleton::new(vec!["a/b".into(), "a".into()], bind.clone(), vec![]).unwrap_err();
        assert!(matches!(e, SkelError::MisorderedParent { index: 0, .. }));
        let s = Skeleton::new(vec!["a".into(), "a/b".into()], bind, vec![]).unwrap();
        assert!(matches!(
            AnimMap::new(&s, &["z".into()]),
            Err(SkelError::UnknownAnimJoint { .. })
        ));
        assert!(matches!(
            AnimMap::new(&s, &["a".into()]),
            Err(SkelError::NoRestForJoint { .. })
        ));
        let map = AnimMap::new(&s, &["a".into(), "a/b".into()]).unwrap();
        let pose = JointPose {
            translations: vec![DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)],
            rotations: vec![DQuat::IDENTITY; 2],
            scales: vec![DVec3::ONE; 2],
        };
        assert_eq!(
            map.local_transforms(&s, &pose).unwrap_err(),
            SkelError::NonFinite {
                attr: "translations",
                index: 1
            }
        );
    }
}
