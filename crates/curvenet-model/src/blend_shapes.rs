//! A prim's UsdSkel blend shapes as plain data, and the mapping of an animation's blend-shape
//! weights onto them (`UsdSkelAnimMapper` for `blendShapes`).

use glam::Vec3;

/// The blend shapes bound to a prim (`skel:blendShapes`, `skel:blendShapeTargets`), driven by
/// the animation of the skeleton the prim is bound to.
#[derive(Clone, Debug)]
pub struct BlendShapes {
    /// Index into [`Scene::skeletons`](crate::Scene): whose `skel:animationSource` supplies the
    /// weights.
    pub skeleton: usize,
    /// `skel:blendShapes`: the name each shape goes by in animations, in `shapes` order.
    pub names: Vec<String>,
    /// One per `skel:blendShapeTargets` target, in target order.
    pub shapes: Vec<BlendShape>,
}

/// One `BlendShape` prim: offsets added to the prim's rest points (and normals) at full weight.
#[derive(Clone, Debug, Default)]
pub struct BlendShape {
    pub path: String,
    /// `offsets`: one per point, or one per `point_indices` entry. Empty when unauthored.
    pub offsets: Vec<Vec3>,
    /// `normalOffsets`, laid out like `offsets`. Empty when unauthored.
    pub normal_offsets: Vec<Vec3>,
    /// `pointIndices`: the points a sparse shape moves, every one in range. `None`: dense.
    pub point_indices: Option<Vec<u32>>,
    /// `inbetweens:*` with a usable `weight`, in property-name order.
    pub inbetweens: Vec<Inbetween>,
}

/// An inbetween shape: the offsets reached when the shape's weight is `weight`, laid out like
/// the shape's own.
#[derive(Clone, Debug, Default)]
pub struct Inbetween {
    /// The attribute's name, e.g. `inbetweens:half`.
    pub name: String,
    pub weight: f32,
    pub offsets: Vec<Vec3>,
    pub normal_offsets: Vec<Vec3>,
}

/// Maps an animation's `blendShapeWeights` (in its `blendShapes` order) onto a prim's
/// `skel:blendShapes` order. A name the animation does not drive gets weight 0, and one the prim
/// does not have is ignored, as UsdSkel's mapper does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WeightMap {
    /// For each prim shape, the animation entry that drives it.
    source: Vec<Option<usize>>,
    anim_len: usize,
}

impl WeightMap {
    pub fn new(anim_names: &[String], prim_names: &[String]) -> WeightMap {
        // A name listed twice takes its last entry, as UsdSkel's mapper reads them.
        let source = prim_names
            .iter()
            .map(|n| anim_names.iter().rposition(|a| a == n))
            .collect();
        WeightMap {
            source,
            anim_len: anim_names.len(),
        }
    }

    /// How many weights one sample of the animation must hold.
    pub fn anim_len(&self) -> usize {
        self.anim_len
    }

    /// The prim's shape weights from one sample of the animation's weights (which must hold
    /// [`anim_len`](Self::anim_len) values).
    pub fn prim_weights(&self, anim_weights: &[f32]) -> Vec<f32> {
        self.source
            .iter()
            .map(|s| s.and_then(|a| anim_weights.get(a).copied()).unwrap_or(0.0))
            .collect()
    }

    /// Whether the animation drives none of the prim's shapes.
    pub fn drives_nothing(&self) -> bool {
        self.source.iter().all(Option::is_none)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn weights_follow_names_and_missing_ones_are_zero() {
        let map = WeightMap::new(
            &names(&["smile", "blink", "frown"]),
            &names(&["blink", "jaw"]),
        );
        assert_eq!(map.anim_len(), 3);
        assert_eq!(map.prim_weights(&[0.25, 0.5, 0.75]), vec![0.5, 0.0]);
        assert!(!map.drives_nothing());
        let none = WeightMap::new(&names(&["a"]), &names(&["b"]));
        assert!(none.drives_nothing());
        assert_eq!(none.prim_weights(&[1.0]), vec![0.0]);
    }

    #[test]
    fn a_repeated_animation_name_takes_its_last_weight() {
        let map = WeightMap::new(&names(&["a", "a"]), &names(&["a"]));
        assert_eq!(map.prim_weights(&[0.1, 0.9]), vec![0.9]);
    }
}
