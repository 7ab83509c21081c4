//! A prim's UsdSkel blend shapes (`skel:blendShapes`, `skel:blendShapeTargets` and the
//! `BlendShape` prims they target) and an animation's blend-shape weights.
//!
//! As usd-core 26.11 reads them (tests/conformance/test_blend_shapes_dq.py builds each case):
//! - the two binding properties are the prim's own, never inherited, and count only on a prim
//!   that applies SkelBindingAPI under a SkelRoot and is bound to a skeleton (it need not have
//!   joint influences);
//! - the weights are the `blendShapeWeights` of that skeleton's `skel:animationSource`, by the
//!   names in its `blendShapes`; without authored weights no shape applies;
//! - a shape's inbetweens are its `inbetweens:NAME` attributes with a `weight` (an inbetween at 0
//!   or 1 is skipped, as UsdSkel skips it), each with its own `inbetweens:NAME:normalOffsets`,
//!   sharing the shape's `pointIndices`.
//!
//! Input UsdSkel would apply wrongly or drop in full (a target that is not an active BlendShape,
//! more names than targets, offsets that do not fit the points) is refused with an error.

use super::skel_binding::Scope;
use super::StageReader;
use crate::error::UsdError;
use crate::tokens::{
    BLEND_SHAPE, BLEND_SHAPE_WEIGHTS, INBETWEENS_PREFIX, NORMAL_OFFSETS, NORMAL_OFFSETS_SUFFIX,
    OFFSETS, POINT_INDICES, SKEL_BLEND_SHAPES, SKEL_BLEND_SHAPE_TARGETS, WEIGHT,
};
use crate::value::{self, typed};
use curvenet_model::{BlendShape, BlendShapes, Inbetween, SkeletonPrim};
use glam::Vec3;
use openusd::gf;
use openusd::sdf::Value;
use openusd::usd;

impl StageReader {
    /// `prim`'s blend shapes, if UsdSkel would apply any; `num_points` is its point count.
    pub(super) fn read_blend_shapes(
        &self,
        prim: &usd::Prim,
        num_points: usize,
        skeletons: &[SkeletonPrim],
    ) -> Result<Option<BlendShapes>, UsdError> {
        let path = prim.path().to_string();
        let Scope::Traversed(chain) = self.skel_scope(prim) else {
            return Ok(None);
        };
        // Only the prim's own SkelBindingAPI makes its blend-shape properties count.
        if chain.first() != Some(&path) {
            return Ok(None);
        }
        let Some(names) =
            self.typed::<Vec<openusd::tf::Token>>(&path, SKEL_BLEND_SHAPES, "token[]")?
        else {
            return Ok(None);
        };
        let targets = match self.has_relationship(&path, SKEL_BLEND_SHAPE_TARGETS) {
            true => self.targets(&path, SKEL_BLEND_SHAPE_TARGETS)?,
            false => Vec::new(),
        };
        if targets.is_empty() {
            return Ok(None);
        }
        let Some(skeleton) = self.bound_skeleton(&chain, skeletons)? else {
            return Ok(None);
        };
        if names.len() != targets.len() {
            return Err(self.err_prop(
                &path,
                SKEL_BLEND_SHAPES,
                format!(
                    "names {} shapes but {SKEL_BLEND_SHAPE_TARGETS} has {} targets; UsdSkel \
                     needs one name per target",
                    names.len(),
                    targets.len()
                ),
            ));
        }
        let mut shapes = Vec::with_capacity(targets.len());
        for target in &targets {
            shapes.push(self.read_blend_shape(&path, target, num_points)?);
        }
        Ok(Some(BlendShapes {
            skeleton,
            names: names.iter().map(|n| n.as_str().to_string()).collect(),
            shapes,
        }))
    }

    /// One target of `prim`'s `skel:blendShapeTargets`.
    fn read_blend_shape(
        &self,
        prim: &str,
        target: &str,
        num_points: usize,
    ) -> Result<BlendShape, UsdError> {
        let not_a_shape = |what: &str| {
            self.err_prop(
                prim,
                SKEL_BLEND_SHAPE_TARGETS,
                format!("targets {target}, which is {what}"),
            )
        };
        let shape = self
            .stage
            .prim(target)
            .ok()
            .filter(|p| p.is_valid().unwrap_or(false));
        let Some(shape) = shape else {
            return Err(not_a_shape("not a BlendShape"));
        };
        // UsdSkel keeps a slot for an inactive target but fills it from the next shape.
        if !shape.is_active().unwrap_or(false) {
            return Err(not_a_shape("inactive"));
        }
        if !self.is_defined(target) || self.type_name(&shape) != BLEND_SHAPE {
            return Err(not_a_shape("not a BlendShape"));
        }
        let point_indices = self.point_indices(target, num_points)?;
        let fits = point_indices.as_ref().map_or(num_points, Vec::len);
        let offsets = |name: &str| self.offsets(target, name, fits, point_indices.is_some());
        let mut inbetweens = Vec::new();
        let names = shape
            .property_names()
            .map_err(|e| self.err_prim(target, e))?;
        for name in names.iter().map(|n| n.as_str()) {
            if !name.starts_with(INBETWEENS_PREFIX) || name.ends_with(NORMAL_OFFSETS_SUFFIX) {
                continue;
            }
            let Some(weight) = self.inbetween_weight(target, name)? else {
                continue;
            };
            inbetweens.push(Inbetween {
                name: name.to_string(),
                weight,
                offsets: offsets(name)?,
                normal_offsets: offsets(&format!("{name}{NORMAL_OFFSETS_SUFFIX}"))?,
            });
        }
        Ok(BlendShape {
            path: target.to_string(),
            offsets: offsets(OFFSETS)?,
            normal_offsets: offsets(NORMAL_OFFSETS)?,
            point_indices,
            inbetweens,
        })
    }

    /// `pointIndices` (int[], or the uint[] of older files), every one a point of the prim.
    fn point_indices(&self, shape: &str, num_points: usize) -> Result<Option<Vec<u32>>, UsdError> {
        let indices: Vec<i64> = match self.value(shape, POINT_INDICES, None)? {
            None => return Ok(None),
            Some(Value::UintVec(v)) => v.into_iter().map(i64::from).collect(),
            Some(v) => typed::<Vec<i32>>(v, "int[]")
                .map_err(|m| self.err_prop(shape, POINT_INDICES, m))?
                .into_iter()
                .map(i64::from)
                .collect(),
        };
        if let Some((at, i)) = indices
            .iter()
            .enumerate()
            .find(|(_, &i)| i < 0 || i as usize >= num_points)
        {
            return Err(self.err_prop(
                shape,
                POINT_INDICES,
                format!("[{at}] = {i} is out of range for {num_points} points"),
            ));
        }
        Ok(Some(indices.into_iter().map(|i| i as u32).collect()))
    }

    /// An offsets attribute (`offsets`, `normalOffsets` or an inbetween's): empty when
    /// unauthored, else one finite offset per point it moves (`fits` of them).
    fn offsets(
        &self,
        shape: &str,
        name: &str,
        fits: usize,
        sparse: bool,
    ) -> Result<Vec<Vec3>, UsdError> {
        let Some(v) = self.value(shape, name, None)? else {
            return Ok(Vec::new());
        };
        let offsets = value::vec3f_array(
            typed::<Vec<gf::Vec3f>>(v, "vector3f[]").map_err(|m| self.err_prop(shape, name, m))?,
        );
        if !offsets.is_empty() && offsets.len() != fits {
            let of = match sparse {
                true => format!("{POINT_INDICES} has {fits}"),
                false => format!("the prim has {fits} points"),
            };
            return Err(self.err_prop(
                shape,
                name,
                format!("has {} offsets but {of}", offsets.len()),
            ));
        }
        if let Some(i) = offsets.iter().position(|o| !o.is_finite()) {
            return Err(self.err_prop(shape, name, format!("offset {i} is not finite")));
        }
        Ok(offsets)
    }

    /// An inbetween's `weight`, or `None` for an attribute UsdSkel does not take as one (no
    /// weight, or a weight at 0 or 1, where the rest and primary shapes already are).
    fn inbetween_weight(&self, shape: &str, name: &str) -> Result<Option<f32>, UsdError> {
        let weight = match self.metadata::<Value>(shape, name, WEIGHT)? {
            None => return Ok(None),
            Some(Value::Float(w)) => w,
            Some(Value::Double(w)) => w as f32,
            Some(other) => {
                return Err(self.err_prop(
                    shape,
                    name,
                    format!(
                        "has a weight of type {}; expected float",
                        value::kind_name(&other)
                    ),
                ))
            }
        };
        if !weight.is_finite() {
            return Err(self.err_prop(shape, name, format!("weight {weight} is not finite")));
        }
        let near = |x: f64| (f64::from(weight) - x).abs() < 1e-6;
        Ok((!near(0.0) && !near(1.0)).then_some(weight))
    }

    /// An animation's `blendShapes`: the names its weights go by (empty when unauthored).
    pub(super) fn animation_blend_shapes(&self, anim: &str) -> Result<Vec<String>, UsdError> {
        let names: Option<Vec<openusd::tf::Token>> =
            self.typed(anim, crate::tokens::BLEND_SHAPES, "token[]")?;
        Ok(names
            .unwrap_or_default()
            .iter()
            .map(|n| n.as_str().to_string())
            .collect())
    }

    /// One sample of an animation's `blendShapeWeights` at stage time `time`, `None` when the
    /// animation authors none (UsdSkel then applies no blend shape). `expected` is the length
    /// of its `blendShapes`, which the weights must match.
    pub fn blend_shape_weights(
        &mut self,
        anim: &str,
        time: f64,
        expected: usize,
    ) -> Result<Option<Vec<f32>>, UsdError> {
        let Some(v) = self.value_at(anim, BLEND_SHAPE_WEIGHTS, time)? else {
            return Ok(None);
        };
        let weights: Vec<f32> =
            typed(v, "float[]").map_err(|m| self.err_prop(anim, BLEND_SHAPE_WEIGHTS, m))?;
        if weights.len() != expected {
            return Err(self.err_prop(
                anim,
                BLEND_SHAPE_WEIGHTS,
                format!(
                    "has {} weights at time {time} for {expected} blendShapes",
                    weights.len()
                ),
            ));
        }
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(self.err_prop(
                anim,
                BLEND_SHAPE_WEIGHTS,
                format!("weight {i} is not finite at time {time}"),
            ));
        }
        Ok(Some(weights))
    }
}

#[cfg(test)]
mod tests {
    use super::StageReader;
    use glam::Vec3;

    /// A SkelRoot with a skeleton, an animation driving `anim_shapes` and a three-point mesh
    /// bound to blend shape `/Root/Mesh/S` (whose body is `shape`).
    fn read(shape: &str, anim_shapes: &str) -> Result<curvenet_model::Scene, String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shapes.usda");
        let text = format!(
            r#"#usda 1.0
def SkelRoot "Root"
{{
    def Skeleton "Skel" (prepend apiSchemas = ["SkelBindingAPI"])
    {{
        uniform token[] joints = ["a"]
        uniform matrix4d[] bindTransforms = [((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,0,0,1))]
        uniform matrix4d[] restTransforms = [((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,0,0,1))]
        rel skel:animationSource = </Root/Anim>
    }}
    def SkelAnimation "Anim"
    {{
        uniform token[] blendShapes = {anim_shapes}
        float[] blendShapeWeights = [0.25, 0.75]
    }}
    def Mesh "Mesh" (prepend apiSchemas = ["SkelBindingAPI"])
    {{
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
        rel skel:skeleton = </Root/Skel>
        uniform token[] skel:blendShapes = ["s"]
        rel skel:blendShapeTargets = </Root/Mesh/S>
        def BlendShape "S"
        {{
            {shape}
        }}
    }}
}}
"#
        );
        std::fs::write(&path, text).unwrap();
        let mut reader = StageReader::open(&path).unwrap();
        reader.read_scene().map_err(|e| {
            let e = e.to_string();
            e.strip_prefix(&format!("{}: ", path.display()))
                .unwrap_or(&e)
                .to_string()
        })
    }

    #[test]
    fn a_sparse_shape_reads_with_its_usable_inbetweens() {
        let scene = read(
            r#"uniform vector3f[] offsets = [(0, 0, 1), (0, 0, 2)]
            uniform uint[] pointIndices = [2, 0]
            uniform point3f[] inbetweens:half = [(1, 0, 0), (2, 0, 0)] (weight = 0.5)
            uniform vector3f[] inbetweens:half:normalOffsets = [(0, 1, 0), (0, 2, 0)]
            uniform point3f[] inbetweens:full = [(9, 9, 9), (9, 9, 9)] (weight = 1)
            uniform point3f[] inbetweens:unweighted = [(9, 9, 9), (9, 9, 9)]"#,
            r#"["x", "s"]"#,
        )
        .unwrap();
        let shapes = scene.meshes[0].blend_shapes.as_ref().unwrap();
        assert_eq!(shapes.names, vec!["s".to_string()]);
        assert_eq!(
            scene.animations[0].blend_shapes,
            vec!["x".to_string(), "s".to_string()]
        );
        let s = &shapes.shapes[0];
        assert_eq!(s.point_indices.as_deref(), Some(&[2, 0][..]));
        assert_eq!(s.offsets, vec![Vec3::Z, Vec3::Z * 2.0]);
        assert!(s.normal_offsets.is_empty());
        // Only the inbetween with a weight between 0 and 1 (exclusive) counts.
        assert_eq!(s.inbetweens.len(), 1, "{:?}", s.inbetweens);
        assert_eq!(s.inbetweens[0].name, "inbetweens:half");
        assert_eq!(s.inbetweens[0].weight, 0.5);
        assert_eq!(s.inbetweens[0].normal_offsets, vec![Vec3::Y, Vec3::Y * 2.0]);
    }

    #[test]
    fn shapes_that_do_not_fit_the_points_are_errors_naming_the_shape() {
        let e = read("uniform vector3f[] offsets = [(0, 0, 1)]", r#"["s", "t"]"#).unwrap_err();
        assert_eq!(
            e,
            "/Root/Mesh/S.offsets: has 1 offsets but the prim has 3 points"
        );
        let e = read(
            "uniform vector3f[] offsets = [(0, 0, 1)]\n            uniform int[] pointIndices = [3]",
            r#"["s", "t"]"#,
        )
        .unwrap_err();
        assert_eq!(
            e,
            "/Root/Mesh/S.pointIndices: [0] = 3 is out of range for 3 points"
        );
    }
}
