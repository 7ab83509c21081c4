//! The bounds `UsdGeom.BBoxCache` gives a model, for the `extentsHint` a bake writes on each
//! SkelRoot it retypes (`UsdGeom.ModelAPI.ComputeExtentsHint`): one box per purpose, in the
//! model's own space, over the boundable prims below it.
//!
//! The rules, as usd-core 26.11 applies them (tests/conformance/test_extents_hint.py checks
//! each against it):
//! - the walk visits the prims the default predicate admits, typeless ones included, and stops
//!   at a prim that is invisible at the time (its own `visibility`) and below a boundable prim
//!   whose box it found (gprims do not nest);
//! - a prim's purpose is the nearest `purpose` authored on it or an ancestor, else `default`;
//! - a boundable prim's box is its authored `extent`, else the one its schema computes: from its
//!   points (curves padded by half their widest width, points each by half its own), from an
//!   intrinsic shape's sizes, a skeleton's from its posed joints;
//! - boxes are unioned axis-aligned in the space of the nearest `component` or `subcomponent`
//!   model at or above them (the world without one), so under a rotated transform the hint is
//!   the world-aligned box seen from the model — BBoxCache's own looseness, reproduced.

use super::StageReader;
use crate::error::UsdError;
use crate::tokens;
use crate::value::{self, typed};
use curvenet_geom::Aabb;
use glam::{DMat4, DVec3, Vec3};
use openusd::gf;
use openusd::sdf::Value;
use std::collections::HashMap;

/// The purposes in UsdGeom's order (`UsdGeomImageable::GetOrderedPurposeTokens`): an
/// `extentsHint` holds one box per purpose, in this order.
const PURPOSES: [&str; 4] = ["default", "render", "proxy", "guide"];

/// What a bake changes on the stage at one time: the boxes of the prims whose points it bakes
/// (and of the skeletons, posed), and the local transforms of the prims it moves whole.
#[derive(Clone, Debug, Default)]
pub struct BakedBounds {
    pub extents: HashMap<String, Aabb>,
    pub transforms: HashMap<String, DMat4>,
}

/// The prims below a model, walked once, to bound at any time.
#[derive(Clone, Debug)]
pub struct ModelPrims {
    root: Node,
    /// The nearest component or subcomponent model at or above the root; `None`: the world.
    space: Option<String>,
}

#[derive(Clone, Debug)]
struct Node {
    path: String,
    ty: String,
    /// Index into [`PURPOSES`].
    purpose: usize,
    component: bool,
    children: Vec<Node>,
}

/// A box in double precision, as BBoxCache accumulates them.
#[derive(Clone, Copy, Debug)]
struct Range {
    min: DVec3,
    max: DVec3,
}

impl Range {
    const EMPTY: Range = Range {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    fn union(self, o: Range) -> Range {
        Range {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The axis-aligned box of this box's image under `m`.
    fn transformed(self, m: &DMat4) -> Range {
        if self.is_empty() {
            return self;
        }
        let mut out = Range::EMPTY;
        for i in 0..8 {
            let pick = |bit: usize, lo: f64, hi: f64| if i & bit == 0 { lo } else { hi };
            let corner = DVec3::new(
                pick(1, self.min.x, self.max.x),
                pick(2, self.min.y, self.max.y),
                pick(4, self.min.z, self.max.z),
            );
            let p = m.transform_point3(corner);
            out = Range {
                min: out.min.min(p),
                max: out.max.max(p),
            };
        }
        out
    }

    fn padded(self, pad: f64) -> Range {
        Range {
            min: self.min - pad,
            max: self.max + pad,
        }
    }

    fn from_points(points: &[DVec3]) -> Range {
        points.iter().fold(Range::EMPTY, |r, &p| Range {
            min: r.min.min(p),
            max: r.max.max(p),
        })
    }
}

impl From<Aabb> for Range {
    fn from(b: Aabb) -> Range {
        match b.is_empty() {
            true => Range::EMPTY,
            false => Range {
                min: b.min.as_dvec3(),
                max: b.max.as_dvec3(),
            },
        }
    }
}

impl ModelPrims {
    /// The model's path.
    pub fn path(&self) -> &str {
        &self.root.path
    }
}

impl StageReader {
    /// The prims below `root` that can bound it, with what does not change over time.
    pub fn model_prims(&self, root: &str) -> Result<ModelPrims, UsdError> {
        let mut paths = Vec::new();
        self.stage()
            .traverse(openusd::usd::PrimPredicate::DEFAULT, |p| {
                paths.push(p.to_string())
            })
            .map_err(|e| UsdError::file(self.file(), format!("cannot traverse the stage: {e}")))?;
        let below = format!("{root}/");
        let mut children: HashMap<String, Vec<String>> = HashMap::new();
        for p in paths.into_iter().filter(|p| p.starts_with(&below)) {
            if let Some((parent, _)) = p.rsplit_once('/') {
                children.entry(parent.to_string()).or_default().push(p);
            }
        }
        let inherited = self.inherited_purpose(root);
        let root = self.node(root, inherited, &mut children)?;
        let mut space = None;
        let mut at = Some(root.path.clone());
        while let Some(path) = at {
            if self.is_component(&path) {
                space = Some(path);
                break;
            }
            at = path
                .rsplit_once('/')
                .map(|(p, _)| p.to_string())
                .filter(|p| !p.is_empty());
        }
        Ok(ModelPrims { root, space })
    }

    fn node(
        &self,
        path: &str,
        inherited: usize,
        children: &mut HashMap<String, Vec<String>>,
    ) -> Result<Node, UsdError> {
        let prim = self.prim(path)?;
        let purpose = self.authored_purpose(path).unwrap_or(inherited);
        let mut kids = Vec::new();
        for child in children.remove(path).unwrap_or_default() {
            kids.push(self.node(&child, purpose, children)?);
        }
        Ok(Node {
            path: path.to_string(),
            ty: self.type_name(&prim),
            purpose,
            component: self.is_component(path),
            children: kids,
        })
    }

    fn is_component(&self, path: &str) -> bool {
        self.prim(path).is_ok_and(|p| {
            p.is_component().unwrap_or(false) || p.is_subcomponent().unwrap_or(false)
        })
    }

    fn authored_purpose(&self, path: &str) -> Option<usize> {
        if !self.is_authored(path, tokens::PURPOSE) {
            return None;
        }
        match self.value(path, tokens::PURPOSE, None) {
            Ok(Some(Value::Token(t))) => PURPOSES.iter().position(|p| *p == t.as_str()),
            _ => None,
        }
    }

    /// The purpose `root` inherits from its ancestors.
    fn inherited_purpose(&self, root: &str) -> usize {
        let mut at = root.rsplit_once('/').map(|(p, _)| p);
        while let Some(path) = at.filter(|p| !p.is_empty()) {
            if let Some(p) = self.authored_purpose(path) {
                return p;
            }
            at = path.rsplit_once('/').map(|(p, _)| p);
        }
        0
    }

    /// `UsdGeom.ModelAPI.ComputeExtentsHint` of the model at `time` on the stage as `baked`
    /// changes it: `[min, max]` per purpose in [`PURPOSES`] order, trailing empty ones left
    /// out (an empty box is `[+FLT_MAX, -FLT_MAX]`; all empty leaves one).
    pub fn extents_hint(
        &mut self,
        model: &ModelPrims,
        time: f64,
        baked: &BakedBounds,
    ) -> Result<Vec<Vec3>, UsdError> {
        let mut worlds = HashMap::new();
        let root_world = self.world(&model.root.path, time, baked, &mut worlds)?;
        let (to_space, root_to_space) = match (&model.space, model.root.component) {
            (_, true) => (root_world.inverse(), DMat4::IDENTITY),
            (Some(space), false) => {
                let space = self.world(space, time, baked, &mut worlds)?.inverse();
                (space, space * root_world)
            }
            (None, false) => (DMat4::IDENTITY, root_world),
        };
        let mut boxes = [Range::EMPTY; 4];
        for child in &model.root.children {
            self.accumulate(child, &to_space, time, baked, &mut worlds, &mut boxes)?;
        }
        let from_space = root_to_space.inverse();
        let boxes = boxes.map(|b| b.transformed(&from_space));
        let kept = boxes
            .iter()
            .rposition(|b| !b.is_empty())
            .map_or(1, |i| i + 1);
        Ok(boxes[..kept]
            .iter()
            .flat_map(|b| match b.is_empty() {
                true => [Vec3::splat(f32::MAX), Vec3::splat(-f32::MAX)],
                false => [b.min.as_vec3(), b.max.as_vec3()],
            })
            .collect())
    }

    /// Adds `node`'s subtree to `boxes`, aligned in the space `to_space` maps the world into.
    fn accumulate(
        &mut self,
        node: &Node,
        to_space: &DMat4,
        time: f64,
        baked: &BakedBounds,
        worlds: &mut HashMap<String, DMat4>,
        boxes: &mut [Range; 4],
    ) -> Result<(), UsdError> {
        let invisible = matches!(
            self.value_at(&node.path, tokens::VISIBILITY, time),
            Ok(Some(Value::Token(t))) if t.as_str() == "invisible"
        );
        if invisible {
            return Ok(());
        }
        if tokens::BOUNDABLE_TYPES.contains(&node.ty.as_str()) || node.ty == tokens::SKELETON {
            if let Some(extent) = self.extent_at(node, time, baked) {
                let world = self.world(&node.path, time, baked, worlds)?;
                let b = &mut boxes[node.purpose];
                *b = b.union(extent.transformed(&(*to_space * world)));
                return Ok(());
            }
        }
        if !node.component {
            for child in &node.children {
                self.accumulate(child, to_space, time, baked, worlds, boxes)?;
            }
            return Ok(());
        }
        // A component gathers its prims in its own space; its boxes go on to the enclosing one.
        let world = self.world(&node.path, time, baked, worlds)?;
        let own = world.inverse();
        let mut inner = [Range::EMPTY; 4];
        for child in &node.children {
            self.accumulate(child, &own, time, baked, worlds, &mut inner)?;
        }
        let to_outer = *to_space * world;
        for (b, i) in boxes.iter_mut().zip(inner) {
            *b = b.union(i.transformed(&to_outer));
        }
        Ok(())
    }

    /// A prim's local-to-world transform on the baked stage.
    fn world(
        &mut self,
        path: &str,
        time: f64,
        baked: &BakedBounds,
        worlds: &mut HashMap<String, DMat4>,
    ) -> Result<DMat4, UsdError> {
        if let Some(m) = worlds.get(path) {
            return Ok(*m);
        }
        let m = match baked.transforms.get(path) {
            // The baked transform is the prim's only xformOp, so it keeps its parent's.
            Some(local) => match path.rsplit_once('/') {
                Some((parent, _)) if !parent.is_empty() => {
                    self.world(parent, time, baked, worlds)? * *local
                }
                _ => *local,
            },
            None => self.local_to_world(path, time)?,
        };
        worlds.insert(path.to_string(), m);
        Ok(m)
    }

    /// A boundable prim's box in its own space, or `None` when BBoxCache finds none.
    fn extent_at(&mut self, node: &Node, time: f64, baked: &BakedBounds) -> Option<Range> {
        if let Some(b) = baked.extents.get(&node.path) {
            return Some(Range::from(*b));
        }
        let path = node.path.as_str();
        // Only an authored extent: the intrinsic shapes' schema fallbacks are for their own
        // fallback sizes, and usd-core computes from the sizes instead.
        let authored = self.is_authored(path, tokens::EXTENT);
        if let Some(Ok(Some(v))) = authored.then(|| self.value_at(path, tokens::EXTENT, time)) {
            if let Ok(e) = value::vec3_array_f64(v, "float3[]") {
                if let [min, max] = e[..] {
                    return Some(Range { min, max });
                }
            }
        }
        match node.ty.as_str() {
            ty if tokens::OTHER_POINT_BASED_TYPES.contains(&ty) || ty == "Mesh" => {
                self.points_extent(path, ty, time)
            }
            "Curvenet" => self.points_extent(path, "Points", time),
            ty => self.intrinsic_extent(path, ty, time),
        }
    }

    /// The box of a point-based prim's points, padded by its widths as its schema pads them.
    fn points_extent(&mut self, path: &str, ty: &str, time: f64) -> Option<Range> {
        let points: Vec<gf::Vec3f> = typed(
            self.value_at(path, tokens::POINTS, time).ok()??,
            "point3f[]",
        )
        .ok()?;
        let points: Vec<DVec3> = points
            .into_iter()
            .map(|p| value::vec3f(p).as_dvec3())
            .collect();
        let widths: Option<Vec<f32>> = self
            .value_at(path, tokens::WIDTHS, time)
            .ok()
            .flatten()
            .and_then(|v| typed(v, "float[]").ok());
        match (ty, widths) {
            ("BasisCurves" | "NurbsCurves" | "HermiteCurves", Some(w)) => {
                let widest = w.iter().fold(0.0f32, |a, &b| a.max(b));
                Some(Range::from_points(&points).padded(f64::from(widest) / 2.0))
            }
            // Points are padded one by one, and need one width per point.
            ("Points", Some(w)) if w.len() == points.len() => Some(
                points
                    .iter()
                    .zip(&w)
                    .map(|(&p, &w)| Range { min: p, max: p }.padded(f64::from(w) / 2.0))
                    .fold(Range::EMPTY, Range::union),
            ),
            ("Points", Some(_)) => None,
            _ => Some(Range::from_points(&points)),
        }
    }

    /// An intrinsic shape's box from its sizes (schema fallbacks where unauthored); `None` for a
    /// type whose box this reader does not compute.
    fn intrinsic_extent(&mut self, path: &str, ty: &str, time: f64) -> Option<Range> {
        let axis = match self.value_at(path, tokens::AXIS, time) {
            Ok(Some(Value::Token(t))) if t.as_str() == "X" => 0,
            Ok(Some(Value::Token(t))) if t.as_str() == "Y" => 1,
            _ => 2,
        };
        let mut get = |name: &str, fallback: f64| -> f64 {
            match self.value_at(path, name, time) {
                Ok(Some(Value::Double(d))) => d,
                Ok(Some(Value::Float(f))) => f64::from(f),
                _ => fallback,
            }
        };
        // Half sizes: `along` the shape's axis, `across` the two others.
        let (along, across) = match ty {
            "Sphere" => {
                let r = get("radius", 1.0);
                (r, r)
            }
            "Cube" => {
                let s = get("size", 2.0) / 2.0;
                (s, s)
            }
            "Cylinder" | "Cone" => (get("height", 2.0) / 2.0, get("radius", 1.0)),
            "Capsule" => {
                let r = get("radius", 0.5);
                (get("height", 1.0) / 2.0 + r, r)
            }
            "Cylinder_1" => {
                let r = get("radiusTop", 1.0).max(get("radiusBottom", 1.0));
                (get("height", 2.0) / 2.0, r)
            }
            "Capsule_1" => {
                let (top, bottom) = (get("radiusTop", 0.5), get("radiusBottom", 0.5));
                return Some(capsule_1(top, bottom, get("height", 1.0), axis));
            }
            "Plane" => {
                let (w, l) = (get("width", 2.0) / 2.0, get("length", 2.0) / 2.0);
                // Flat along its axis; as usd-core lays it out, length runs along y (along z
                // for a Y-axis plane) and width along the remaining axis.
                let half = match axis {
                    0 => DVec3::new(0.0, l, w),
                    1 => DVec3::new(w, 0.0, l),
                    _ => DVec3::new(w, l, 0.0),
                };
                return Some(Range {
                    min: -half,
                    max: half,
                });
            }
            _ => return None,
        };
        let mut half = DVec3::splat(across);
        half[axis] = along;
        Some(Range {
            min: -half,
            max: half,
        })
    }
}

/// A capsule whose two radii differ: each cap is the sphere tangent to the tapered side where
/// it meets the end circle, so the sphere's centre moves along the axis by `r·k` and its radius
/// grows to `r·√(1+k²)`, `k` being the side's slope (radius lost per unit of height).
fn capsule_1(top: f64, bottom: f64, height: f64, axis: usize) -> Range {
    let k = (bottom - top) / height;
    let grow = (1.0 + k * k).sqrt();
    let (h, rt, rb) = (height / 2.0, top * grow, bottom * grow);
    let (zt, zb) = (h - top * k, -h - bottom * k);
    let across = rt.max(rb);
    let (mut min, mut max) = (DVec3::splat(-across), DVec3::splat(across));
    min[axis] = (zb - rb).min(zt - rt);
    max[axis] = (zt + rt).max(zb + rb);
    Range { min, max }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsule_with_equal_radii_is_its_cylinder_plus_its_caps() {
        let r = capsule_1(0.5, 0.5, 1.0, 2);
        assert_eq!(r.min, DVec3::new(-0.5, -0.5, -1.0));
        assert_eq!(r.max, DVec3::new(0.5, 0.5, 1.0));
    }

    #[test]
    fn a_tapered_capsule_matches_usd_core() {
        // usd-core 26.11: Capsule_1 radiusTop 1, radiusBottom 2, height 6, axis Z.
        let r = capsule_1(1.0, 2.0, 6.0, 2);
        assert!(
            (r.min - DVec3::new(-2.027_587, -2.027_587, -5.360_921))
                .abs()
                .max_element()
                < 1e-5
        );
        assert!(
            (r.max - DVec3::new(2.027_587, 2.027_587, 3.847_127))
                .abs()
                .max_element()
                < 1e-5
        );
    }

    #[test]
    fn a_rotated_box_is_bounded_by_its_corners() {
        let unit = Range {
            min: DVec3::splat(-1.0),
            max: DVec3::splat(1.0),
        };
        let r = unit.transformed(&DMat4::from_rotation_z(std::f64::consts::FRAC_PI_4));
        assert!((r.max.x - 2f64.sqrt()).abs() < 1e-12 && (r.max.z - 1.0).abs() < 1e-12);
        assert!(Range::EMPTY.transformed(&DMat4::IDENTITY).is_empty());
    }
}
