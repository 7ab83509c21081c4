//! The per-prim readers: what `read_scene` gathers from each prim type, with UsdSkel's rules for
//! bindings (SkelBindingAPI, inherited skel:skeleton and skel:joints, influence layout) and the
//! curvenet schema's fallbacks.

use super::StageReader;
use crate::error::UsdError;
use crate::schema;
use crate::tokens;
use crate::value::{self, typed};
use curvenet_geom::PolyMesh;
use curvenet_geom::{Boundary, Scheme, Tags, TriangleRule};
use curvenet_model::{
    AdjustmentPrim, AnimationPrim, Curvenet, CurvenetPrim, Influences, MeshPrim, NormalsPrimvar,
    ProfileParams, Scene, SkelBinding, Skeleton, SkeletonPrim, WireParams,
};
use glam::DMat4;
use openusd::gf;
use openusd::sdf::Value;
use openusd::usd;

impl StageReader {
    /// Reads everything the evaluator binds once; the first bad prim is an error.
    pub fn read_scene(&mut self) -> Result<Scene, UsdError> {
        let (scene, mut problems) = self.read_scene_collecting()?;
        match problems.is_empty() {
            true => Ok(scene),
            false => Err(problems.remove(0)),
        }
    }

    /// Reads everything it can: a prim that does not read is left out of the scene and its error
    /// is collected (what `curvenet check` reports), so one bad prim hides nothing else. Prims
    /// that depend on a left-out one report that in turn.
    pub fn read_scene_collecting(&mut self) -> Result<(Scene, Vec<UsdError>), UsdError> {
        let prims = self.prims()?;
        let of_type = |t: &str| {
            prims
                .iter()
                .filter(|(_, ty)| ty == t)
                .map(|(p, _)| p.clone())
                .collect::<Vec<_>>()
        };
        let mut problems = Vec::new();
        let mut animations = Vec::new();
        for path in of_type("SkelAnimation") {
            let joints = self
                .tokens(&path, "joints")
                .map(|joints| AnimationPrim { path, joints });
            keep(joints, &mut animations, &mut problems);
        }
        let mut skeletons = Vec::new();
        for path in of_type("Skeleton") {
            keep(
                self.read_skeleton(&path, &animations),
                &mut skeletons,
                &mut problems,
            );
        }
        let mut meshes = Vec::new();
        for path in of_type("Mesh") {
            keep(
                self.read_mesh(&path, &skeletons),
                &mut meshes,
                &mut problems,
            );
        }
        let mut curvenets = Vec::new();
        for path in of_type(schema::CURVENET) {
            keep(
                self.read_curvenet(&path, &skeletons, &meshes),
                &mut curvenets,
                &mut problems,
            );
        }
        let mut adjustments = Vec::new();
        for path in of_type(schema::ADJUSTMENT) {
            keep(
                self.read_adjustment(&path, &curvenets),
                &mut adjustments,
                &mut problems,
            );
        }
        // UsdGeom's fallbacks when unauthored.
        let up_axis = self
            .root_metadata_token(tokens::UP_AXIS)
            .unwrap_or_else(|| "Y".to_string());
        let meters_per_unit = self
            .root_metadata_double(tokens::METERS_PER_UNIT)
            .unwrap_or(0.01);
        Ok((
            Scene {
                source: self.file.display().to_string(),
                time: self.time_range(),
                up_axis,
                meters_per_unit,
                meshes,
                skeletons,
                animations,
                curvenets,
                adjustments,
            },
            problems,
        ))
    }

    fn read_adjustment(
        &self,
        path: &str,
        curvenets: &[CurvenetPrim],
    ) -> Result<AdjustmentPrim, UsdError> {
        let rel = "curvenet:adjust:curvenet";
        let target = match self.targets(path, rel)?.as_slice() {
            [one] => one.clone(),
            other => {
                return Err(self.err_prop(
                    path,
                    rel,
                    format!("has {} targets; it needs exactly one Curvenet", other.len()),
                ))
            }
        };
        let curvenet = curvenets
            .iter()
            .position(|c| c.path == target)
            .ok_or_else(|| {
                self.err_prop(
                    path,
                    rel,
                    format!("targets {target}, which is not a Curvenet"),
                )
            })?;
        let knot_prop = "curvenet:adjust:knot";
        let knot: i32 = match self.value(path, knot_prop, None)? {
            Some(v) => typed(v, "int").map_err(|m| self.err_prop(path, knot_prop, m))?,
            None => -1,
        };
        let net = &curvenets[curvenet].curvenet;
        if knot < 0 || !net.knots().contains(&(knot as u32)) {
            return Err(self.err_prop(
                path,
                knot_prop,
                format!("is {knot}, which is not a knot of {target}"),
            ));
        }
        Ok(AdjustmentPrim {
            path: path.to_string(),
            curvenet,
            knot: knot as u32,
        })
    }

    fn tokens(&self, prim: &str, name: &str) -> Result<Vec<String>, UsdError> {
        let t: Vec<openusd::tf::Token> = self.required(prim, name, "token[]")?;
        Ok(t.iter().map(|t| t.as_str().to_string()).collect())
    }

    fn matrices(&self, prim: &str, name: &str) -> Result<Option<Vec<DMat4>>, UsdError> {
        let m: Option<Vec<gf::Matrix4d>> = self.typed(prim, name, "matrix4d[]")?;
        let m: Option<Vec<DMat4>> = m.map(|m| m.into_iter().map(value::matrix).collect());
        if let Some(i) = m
            .as_ref()
            .and_then(|m| m.iter().position(|x| !x.is_finite()))
        {
            return Err(self.err_prop(prim, name, format!("element {i} is not finite")));
        }
        Ok(m)
    }

    fn read_skeleton(
        &self,
        path: &str,
        animations: &[AnimationPrim],
    ) -> Result<SkeletonPrim, UsdError> {
        let joints = self.tokens(path, "joints")?;
        let bind = self
            .matrices(path, "bindTransforms")?
            .ok_or_else(|| self.err_prop(path, "bindTransforms", "is required but has no value"))?;
        let rest = self.matrices(path, "restTransforms")?.unwrap_or_default();
        let skeleton = Skeleton::new(joints, bind, rest).map_err(|e| {
            let prop = match &e {
                curvenet_model::SkelError::WrongLength { attr, .. } => *attr,
                _ => "joints",
            };
            self.err_prop(path, prop, e)
        })?;
        let animation = match self.inherited_targets(path, "skel:animationSource")? {
            None => None,
            Some((owner, targets)) => match targets.first() {
                None => None,
                Some(target) => Some(
                    animations
                        .iter()
                        .position(|a| &a.path == target)
                        .ok_or_else(|| {
                            self.err_prop(
                                &owner,
                                "skel:animationSource",
                                format!("targets {target}, which is not a SkelAnimation"),
                            )
                        })?,
                ),
            },
        };
        Ok(SkeletonPrim {
            path: path.to_string(),
            skeleton,
            animation,
        })
    }

    fn points(&self, prim: &str) -> Result<Vec<glam::Vec3>, UsdError> {
        let mut v = self.value(prim, "points", None)?;
        if v.is_none() {
            // Only time samples: the rest shape is the earliest one.
            let samples = self.sample_times(prim, "points")?;
            if let Some(&t) = samples.first() {
                v = self.value(prim, "points", Some(t))?;
            }
        }
        let v = v.ok_or_else(|| self.err_prop(prim, "points", "has no value"))?;
        let pts: Vec<gf::Vec3f> =
            typed(v, "point3f[]").map_err(|m| self.err_prop(prim, "points", m))?;
        let pts = value::vec3f_array(pts);
        if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
            return Err(self.err_prop(prim, "points", format!("point {i} is not finite")));
        }
        Ok(pts)
    }

    fn read_mesh(&self, path: &str, skeletons: &[SkeletonPrim]) -> Result<MeshPrim, UsdError> {
        let points = self.points(path)?;
        let counts: Vec<i32> = self.required(path, "faceVertexCounts", "int[]")?;
        let indices: Vec<i32> = self.required(path, "faceVertexIndices", "int[]")?;
        let n = points.len();
        let mesh = PolyMesh::new(points, &counts, &indices).map_err(|e| {
            let prop = match e {
                curvenet_geom::MeshError::FaceTooSmall { .. } => "faceVertexCounts",
                curvenet_geom::MeshError::NonFinitePoint { .. } => "points",
                _ => "faceVertexIndices",
            };
            self.err_prop(path, prop, e)
        })?;
        let scheme: Option<openusd::tf::Token> = self.typed(path, "subdivisionScheme", "token")?;
        let subdivision = match scheme.as_ref().map(|t| t.as_str()) {
            None | Some("catmullClark") => Scheme::CatmullClark,
            Some("none") => Scheme::None,
            Some("loop") => Scheme::Loop,
            Some("bilinear") => Scheme::Bilinear,
            Some(other) => {
                return Err(self.err_prop(
                    path,
                    "subdivisionScheme",
                    format!("unknown scheme \"{other}\""),
                ))
            }
        };
        let subdiv_tags = self.read_subdiv_tags(path, n)?;
        let normals = self.read_normals(path, n)?;
        let orientation: Option<openusd::tf::Token> = self.typed(path, "orientation", "token")?;
        let left_handed = orientation.is_some_and(|o| o.as_str() == "leftHanded");
        let prim = self.prim(path)?;
        let binding = self.read_binding(&prim, n, skeletons, true)?;
        Ok(MeshPrim {
            path: path.to_string(),
            mesh,
            subdivision,
            subdiv_tags,
            normals,
            left_handed,
            has_blend_shapes: binding.is_some()
                && self.value(path, "skel:blendShapes", None)?.is_some(),
            binding,
        })
    }

    /// `interpolateBoundary`, `triangleSubdivisionRule`, `crease*` and `corner*`.
    fn read_subdiv_tags(&self, path: &str, points: usize) -> Result<Tags, UsdError> {
        let token = |name: &str| -> Result<Option<String>, UsdError> {
            let t: Option<openusd::tf::Token> = self.typed(path, name, "token")?;
            Ok(t.map(|t| t.as_str().to_string()))
        };
        let boundary = match token("interpolateBoundary")?.as_deref() {
            None | Some("edgeAndCorner") => Boundary::EdgeAndCorner,
            Some("edgeOnly") => Boundary::EdgeOnly,
            Some("none") => Boundary::None,
            Some(other) => {
                return Err(self.err_prop(
                    path,
                    "interpolateBoundary",
                    format!("unknown value \"{other}\" (edgeAndCorner, edgeOnly or none)"),
                ))
            }
        };
        let triangle_rule = match token("triangleSubdivisionRule")?.as_deref() {
            None | Some("catmullClark") => TriangleRule::CatmullClark,
            Some("smooth") => TriangleRule::Smooth,
            Some(other) => {
                return Err(self.err_prop(
                    path,
                    "triangleSubdivisionRule",
                    format!("unknown value \"{other}\" (catmullClark or smooth)"),
                ))
            }
        };
        let ints = |name: &str| -> Result<Vec<i32>, UsdError> {
            Ok(self
                .typed::<Vec<i32>>(path, name, "int[]")?
                .unwrap_or_default())
        };
        let floats = |name: &str| -> Result<Vec<f32>, UsdError> {
            Ok(self
                .typed::<Vec<f32>>(path, name, "float[]")?
                .unwrap_or_default())
        };
        let (creases, corners) = Tags::from_chains(
            points,
            &ints("creaseIndices")?,
            &ints("creaseLengths")?,
            &floats("creaseSharpnesses")?,
            &ints("cornerIndices")?,
            &floats("cornerSharpnesses")?,
        )
        .map_err(|e| self.err_prop(path, crate::tokens::tag_array(e.array), e.message))?;
        Ok(Tags {
            boundary,
            triangle_rule,
            creases,
            corners,
        })
    }

    fn read_normals(
        &self,
        path: &str,
        num_points: usize,
    ) -> Result<Option<NormalsPrimvar>, UsdError> {
        for name in ["primvars:normals", "normals"] {
            let Some(v) = self.value(path, name, None)? else {
                continue;
            };
            let interp: Option<openusd::tf::Token> = self.metadata(path, name, "interpolation")?;
            let interp = interp
                .map(|t| t.as_str().to_string())
                .unwrap_or_else(|| "vertex".into());
            let indexed = self
                .value(path, &format!("{name}:indices"), None)?
                .is_some();
            let Ok(values) = typed::<Vec<gf::Vec3f>>(v, "normal3f[]") else {
                continue;
            };
            // Only per-point normals follow the points; others are left for the renderer.
            if (interp == "vertex" || interp == "varying") && !indexed && values.len() == num_points
            {
                return Ok(Some(NormalsPrimvar {
                    name: name.to_string(),
                    values: value::vec3f_array(values),
                }));
            }
            return Ok(None);
        }
        Ok(None)
    }

    /// A prim's UsdSkel binding, if it is skinned: SkelBindingAPI applied (and, for meshes, under
    /// a SkelRoot, as UsdSkel requires), a bound skeleton, and joint influences.
    fn read_binding(
        &self,
        prim: &usd::Prim,
        num_points: usize,
        skeletons: &[SkeletonPrim],
        need_skel_root: bool,
    ) -> Result<Option<SkelBinding>, UsdError> {
        let path = prim.path().to_string();
        if !self.has_api(prim, "SkelBindingAPI") || (need_skel_root && !self.under_skel_root(prim))
        {
            return Ok(None);
        }
        let Some((owner, targets)) = self.inherited_targets(&path, "skel:skeleton")? else {
            return Ok(None);
        };
        let Some(target) = targets.first() else {
            return Ok(None);
        };
        let skeleton = skeletons
            .iter()
            .position(|s| &s.path == target)
            .ok_or_else(|| {
                self.err_prop(
                    &owner,
                    "skel:skeleton",
                    format!("targets {target}, which is not a Skeleton"),
                )
            })?;
        let (ji, jw) = ("primvars:skel:jointIndices", "primvars:skel:jointWeights");
        let indices: Option<Vec<i32>> = self.typed(&path, ji, "int[]")?;
        let weights: Option<Vec<f32>> = self.typed(&path, jw, "float[]")?;
        let (indices, weights) = match (indices, weights) {
            (None, None) => return Ok(None),
            (Some(i), Some(w)) => (i, w),
            (None, Some(_)) => {
                return Err(self.err_prop(&path, ji, "is missing while jointWeights is authored"))
            }
            (Some(_), None) => {
                return Err(self.err_prop(&path, jw, "is missing while jointIndices is authored"))
            }
        };
        let interp: Option<openusd::tf::Token> = self.metadata(&path, ji, "interpolation")?;
        let rigid = match interp.as_ref().map(|t| t.as_str()) {
            Some("constant") => true,
            Some("vertex") | None => false,
            Some(other) => {
                return Err(self.err_prop(
                    &path,
                    ji,
                    format!("has interpolation \"{other}\"; UsdSkel needs vertex or constant"),
                ))
            }
        };
        let element_size: Option<i32> = self.metadata(&path, ji, "elementSize")?;
        let element_size_w: Option<i32> = self.metadata(&path, jw, "elementSize")?;
        if element_size.unwrap_or(1) != element_size_w.unwrap_or(1) {
            return Err(self.err_prop(&path, jw, "has a different elementSize from jointIndices"));
        }
        let skel = &skeletons[skeleton].skeleton;
        let joint_map = match self.inherited_value(prim, "skel:joints")? {
            None => None,
            Some((owner, v)) => {
                let names: Vec<openusd::tf::Token> =
                    typed(v, "token[]").map_err(|m| self.err_prop(&owner, "skel:joints", m))?;
                let mut map = Vec::with_capacity(names.len());
                for n in &names {
                    map.push(skel.joint_index(n.as_str()).ok_or_else(|| {
                        self.err_prop(
                            &owner,
                            "skel:joints",
                            format!("names joint {n}, which {target} does not have"),
                        )
                    })?);
                }
                Some(map)
            }
        };
        let influences = Influences::new(
            &indices,
            &weights,
            element_size.unwrap_or(1).into(),
            rigid,
            num_points,
            joint_map.as_deref(),
            skel.len(),
        )
        .map_err(|e| {
            let prop = match e {
                curvenet_model::InfluenceError::NonFiniteWeight { .. } => jw,
                curvenet_model::InfluenceError::LengthMismatch { .. } => jw,
                _ => ji,
            };
            self.err_prop(&path, prop, e)
        })?;
        let method: Option<openusd::tf::Token> =
            self.typed(&path, "skel:skinningMethod", "token")?;
        if let Some(m) = method.filter(|m| m.as_str() != "classicLinear") {
            return Err(self.err_prop(
                &path,
                "skel:skinningMethod",
                format!("\"{m}\" is not supported yet; only classicLinear"),
            ));
        }
        let geom_bind = match self.value(&path, "primvars:skel:geomBindTransform", None)? {
            None => DMat4::IDENTITY,
            Some(v) => {
                let m: gf::Matrix4d = typed(v, "matrix4d")
                    .map_err(|m| self.err_prop(&path, "primvars:skel:geomBindTransform", m))?;
                let m = value::matrix(m);
                if !m.is_finite() {
                    return Err(self.err_prop(
                        &path,
                        "primvars:skel:geomBindTransform",
                        "is not finite",
                    ));
                }
                m
            }
        };
        Ok(Some(SkelBinding {
            skeleton,
            influences,
            geom_bind,
        }))
    }

    /// An attribute's value on `prim` or its nearest ancestor that authors it.
    fn inherited_value(
        &self,
        prim: &usd::Prim,
        name: &str,
    ) -> Result<Option<(String, Value)>, UsdError> {
        let mut at = Some(prim.clone());
        while let Some(p) = at {
            let path = p.path().to_string();
            if path == "/" {
                break;
            }
            if let Some(v) = self.value(&path, name, None)? {
                return Ok(Some((path, v)));
            }
            at = p.parent();
        }
        Ok(None)
    }

    fn read_curvenet(
        &self,
        path: &str,
        skeletons: &[SkeletonPrim],
        meshes: &[MeshPrim],
    ) -> Result<CurvenetPrim, UsdError> {
        let points = self.points(path)?;
        let indices: Vec<i32> = self
            .typed(path, tokens::SPLINE_INDICES, "int[]")?
            .unwrap_or_default();
        let splines = Curvenet::splines_from_indices(&indices, points.len()).map_err(|e| {
            let prop = tokens::param_property(e.param());
            self.err_prop(path, prop, spelled_out(prop, &e))
        })?;
        let f = |name: &str| -> Result<f32, UsdError> {
            let v: f32 = self.schema_value(path, name, "float")?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(self.err_prop(path, name, "is not finite"))
            }
        };
        let floats = |name: &str| -> Result<Vec<f32>, UsdError> {
            Ok(self.typed(path, name, "float[]")?.unwrap_or_default())
        };
        let curvenet = Curvenet {
            points,
            splines,
            basis: self.schema_enum(path, tokens::BASIS)?,
            samples_per_spline: self.schema_value(path, tokens::SAMPLES_PER_SPLINE, "int")?,
            deformer: self.schema_enum(path, tokens::DEFORMER)?,
            rest_pose: self.schema_enum(path, tokens::REST_POSE)?,
            order: self.schema_value(path, tokens::ORDER, "int")?,
            envelope: f(tokens::ENVELOPE)?,
            surface_tolerance: f(tokens::SURFACE_TOLERANCE)?,
            profile: ProfileParams {
                dropoff_distance: f(tokens::PROFILE_DROPOFF_DISTANCE)?,
            },
            wire: WireParams {
                dropoff_distance: f(tokens::WIRE_DROPOFF_DISTANCE)?,
                spline_dropoff_distances: floats(tokens::WIRE_SPLINE_DROPOFF_DISTANCES)?,
                scale: f(tokens::WIRE_SCALE)?,
                spline_scales: floats(tokens::WIRE_SPLINE_SCALES)?,
                rotation: f(tokens::WIRE_ROTATION)?,
                tension: f(tokens::WIRE_TENSION)?,
                crossing_effect: f(tokens::WIRE_CROSSING_EFFECT)?,
                local_influence: f(tokens::WIRE_LOCAL_INFLUENCE)?,
            },
        };
        // Once, here, for every consumer: a deformer then binds only values it can use.
        curvenet
            .validate()
            .map_err(|e| self.err_prop(path, tokens::param_property(e.param), e.message))?;
        let surface = match self.targets(path, tokens::SURFACE)?.as_slice() {
            [] => None,
            [one] => {
                if !meshes.iter().any(|m| &m.path == one) {
                    return Err(self.err_prop(
                        path,
                        tokens::SURFACE,
                        format!("targets {one}, which is not a Mesh"),
                    ));
                }
                Some(one.clone())
            }
            many => {
                return Err(self.err_prop(
                    path,
                    tokens::SURFACE,
                    format!("has {} targets; it needs exactly one", many.len()),
                ))
            }
        };
        let prim = self.prim(path)?;
        let binding = self.read_binding(&prim, curvenet.points.len(), skeletons, false)?;
        Ok(CurvenetPrim {
            path: path.to_string(),
            curvenet,
            surface,
            binding,
        })
    }
}

/// The model's message with the array named in front (`curvenet:splineIndices[5] = 40 is out of
/// range…`, `curvenet:splineIndices has 7 entries…`), as the reader's messages read.
fn spelled_out(prop: &str, e: &impl std::fmt::Display) -> String {
    let message = e.to_string();
    match message.starts_with('[') {
        true => format!("{prop}{message}"),
        false => format!("{prop} {message}"),
    }
}

/// Files a prim that read into `into`, or its error into `problems`.
fn keep<T>(read: Result<T, UsdError>, into: &mut Vec<T>, problems: &mut Vec<UsdError>) {
    match read {
        Ok(v) => into.push(v),
        Err(e) => problems.push(e),
    }
}
