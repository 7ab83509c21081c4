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
    AdjustmentPrim, AnimationPrim, Curvenet, CurvenetPrim, MeshPrim, NormalsPrimvar, ProfileParams,
    Scene, Skeleton, SkeletonPrim, Unskinned, WireParams,
};
use glam::DMat4;
use openusd::gf;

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
        // An animation is a problem only for a skeleton bound to it: UsdSkel never reads a stray.
        let mut animations = Vec::new();
        let mut unread_animations = Vec::new();
        for path in of_type("SkelAnimation") {
            keep(
                self.read_animation(&path),
                &mut animations,
                &mut unread_animations,
            );
        }
        let mut skeletons = Vec::new();
        for path in of_type("Skeleton") {
            keep(
                self.read_skeleton(&path, &animations, &unread_animations),
                &mut skeletons,
                &mut problems,
            );
        }
        let mut unskinned = Vec::new();
        let mut meshes = Vec::new();
        for path in of_type("Mesh") {
            keep(
                self.read_mesh(&path, &skeletons, &mut unskinned),
                &mut meshes,
                &mut problems,
            );
        }
        let mut point_based = Vec::new();
        let mut rigid = Vec::new();
        for (path, ty) in &prims {
            let ty = ty.as_str();
            if ty == tokens::MESH
                || ty == schema::CURVENET
                || !tokens::BOUNDABLE_TYPES.contains(&ty)
            {
                continue;
            }
            if tokens::OTHER_POINT_BASED_TYPES.contains(&ty) {
                let read = self.read_point_based(path, &skeletons, &mut unskinned);
                keep_some(read, &mut point_based, &mut problems);
            } else {
                let read = self.read_rigid(path, &skeletons, &mut unskinned);
                keep_some(read, &mut rigid, &mut problems);
            }
        }
        let mut curvenets = Vec::new();
        for path in of_type(schema::CURVENET) {
            keep(
                self.read_curvenet(&path, &skeletons, &meshes, &mut unskinned),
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
                point_based,
                rigid,
                unskinned,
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

    /// A SkelAnimation; one without `joints` animates no joint (it may drive blend shapes only).
    fn read_animation(&self, path: &str) -> Result<AnimationPrim, UsdError> {
        let joints: Option<Vec<openusd::tf::Token>> =
            self.typed(path, tokens::JOINTS, "token[]")?;
        Ok(AnimationPrim {
            path: path.to_string(),
            joints: joints
                .unwrap_or_default()
                .iter()
                .map(|t| t.as_str().to_string())
                .collect(),
            blend_shapes: self.animation_blend_shapes(path)?,
        })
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
        unread_animations: &[UsdError],
    ) -> Result<SkeletonPrim, UsdError> {
        // UsdSkel takes a Skeleton without joints (one that exists to carry a SkelAnimation of
        // blend-shape weights, as in Pixar's own blend-shape tests): no joints, no transforms.
        let joints: Vec<String> = self
            .typed::<Vec<openusd::tf::Token>>(path, tokens::JOINTS, "token[]")?
            .unwrap_or_default()
            .iter()
            .map(|t| t.as_str().to_string())
            .collect();
        let bind = match self.matrices(path, "bindTransforms")? {
            Some(bind) => bind,
            None if joints.is_empty() => Vec::new(),
            None => {
                return Err(self.err_prop(path, "bindTransforms", "is required but has no value"))
            }
        };
        let rest = self.matrices(path, "restTransforms")?.unwrap_or_default();
        let skeleton = Skeleton::new(joints, bind, rest).map_err(|e| {
            let prop = match &e {
                curvenet_model::SkelError::WrongLength { attr, .. } => *attr,
                _ => "joints",
            };
            self.err_prop(path, prop, e)
        })?;
        let sources = self.api_ancestors(&self.prim(path)?);
        let animation = match self.found_targets(&sources, tokens::SKEL_ANIMATION_SOURCE)? {
            None => None,
            Some((owner, targets)) => match targets.first() {
                None => None,
                Some(target) => {
                    if let Some(e) = unread_animations
                        .iter()
                        .find(|e| e.prim.as_deref() == Some(target.as_str()))
                    {
                        return Err(e.clone());
                    }
                    Some(
                        animations
                            .iter()
                            .position(|a| &a.path == target)
                            .ok_or_else(|| {
                                self.err_prop(
                                    &owner,
                                    tokens::SKEL_ANIMATION_SOURCE,
                                    format!("targets {target}, which is not a SkelAnimation"),
                                )
                            })?,
                    )
                }
            },
        };
        Ok(SkeletonPrim {
            path: path.to_string(),
            skeleton,
            animation,
        })
    }

    /// Whether `points` varies over time (two time samples or more).
    pub(super) fn points_animated(&self, prim: &str) -> Result<bool, UsdError> {
        Ok(self.sample_times(prim, tokens::POINTS)?.len() > 1)
    }

    /// A prim's `points` at stage time `time` (animated rest points).
    pub fn points_at(&mut self, prim: &str, time: f64) -> Result<Vec<glam::Vec3>, UsdError> {
        let v = self.value_at(prim, tokens::POINTS, time)?.ok_or_else(|| {
            self.err_prop(prim, tokens::POINTS, format!("has no value at time {time}"))
        })?;
        let pts: Vec<gf::Vec3f> =
            typed(v, "point3f[]").map_err(|m| self.err_prop(prim, tokens::POINTS, m))?;
        let pts = value::vec3f_array(pts);
        if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
            return Err(self.err_prop(
                prim,
                tokens::POINTS,
                format!("point {i} is not finite at time {time}"),
            ));
        }
        Ok(pts)
    }

    pub(super) fn points(&self, prim: &str) -> Result<Vec<glam::Vec3>, UsdError> {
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

    fn read_mesh(
        &self,
        path: &str,
        skeletons: &[SkeletonPrim],
        unskinned: &mut Vec<Unskinned>,
    ) -> Result<MeshPrim, UsdError> {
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
        let normals = self.read_normals(path, n, indices.len())?;
        let orientation: Option<openusd::tf::Token> = self.typed(path, "orientation", "token")?;
        let left_handed = orientation.is_some_and(|o| o.as_str() == "leftHanded");
        let prim = self.prim(path)?;
        let binding = self.read_binding(&prim, n, skeletons, unskinned)?;
        Ok(MeshPrim {
            path: path.to_string(),
            mesh,
            subdivision,
            subdiv_tags,
            normals,
            left_handed,
            blend_shapes: self.read_blend_shapes(&prim, n, skeletons)?,
            points_animated: self.points_animated(path)?,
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
        face_vertices: usize,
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
            // Per-point and per-face-vertex normals follow the points, as UsdSkel skins them;
            // uniform, constant and indexed ones are left as they are.
            let per_point =
                (interp == "vertex" || interp == "varying") && values.len() == num_points;
            let face_varying = interp == "faceVarying" && values.len() == face_vertices;
            if indexed || !(per_point || face_varying) {
                return Ok(None);
            }
            return Ok(Some(NormalsPrimvar {
                name: name.to_string(),
                values: value::vec3f_array(values),
                face_varying,
            }));
        }
        Ok(None)
    }

    fn read_curvenet(
        &self,
        path: &str,
        skeletons: &[SkeletonPrim],
        meshes: &[MeshPrim],
        unskinned: &mut Vec<Unskinned>,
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
                // `inf` is a reach (no limit): the curvenet's validation below judges it.
                dropoff_distance: self.schema_value(
                    path,
                    tokens::PROFILE_DROPOFF_DISTANCE,
                    "float",
                )?,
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
        let binding = self.read_binding(&prim, curvenet.points.len(), skeletons, unskinned)?;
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

/// [`keep`] for readers that skip prims they have nothing to do with.
fn keep_some<T>(
    read: Result<Option<T>, UsdError>,
    into: &mut Vec<T>,
    problems: &mut Vec<UsdError>,
) {
    match read {
        Ok(Some(v)) => into.push(v),
        Ok(None) => {}
        Err(e) => problems.push(e),
    }
}

/// Files a prim that read into `into`, or its error into `problems`.
fn keep<T>(read: Result<T, UsdError>, into: &mut Vec<T>, problems: &mut Vec<UsdError>) {
    match read {
        Ok(v) => into.push(v),
        Err(e) => problems.push(e),
    }
}
