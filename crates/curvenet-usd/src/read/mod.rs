//! Reading a composed stage into the scene model.
//!
//! [`StageReader`] opens a stage once. [`StageReader::read_scene`] gathers what does not change
//! over time (topology, rest points, bindings, curvenets); the evaluator then asks for what does —
//! joint poses and prim transforms at a stage time code — through cached attribute queries, so
//! each frame reads only the samples it needs. All times are stage times: openusd maps them
//! through layer offsets, scales and timeCodesPerSecond.

use crate::error::UsdError;
use crate::schema;
use crate::tokens::UsdToken;
use crate::value::{self, typed};
use curvenet_geom::xform::slerp_as_usd;
use curvenet_model::{JointPose, TimeRange};
use glam::{DMat4, DQuat};
use openusd::gf;
use openusd::sdf::Value;
use openusd::usd::{self, AttributeQuery, InterpolationType, TimeCode};
use openusd_schemas::geom::XformCache;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod blend_shapes;
mod bounds;
mod overlay;
mod point_based;
mod prims;
mod raw;
mod skel_binding;
#[cfg(test)]
mod tests;

pub use bounds::{BakedBounds, ModelPrims};
pub use raw::RawCurvenet;

/// openusd's reasons for refusing a file, minus the Rust type names some of them carry (which
/// mean nothing to a rigger).
fn describe_open_error(raw: &str) -> String {
    if raw.contains("openusd::") || raw.contains("failed to read pod") {
        "not a valid USD crate file (truncated or corrupt header)".to_string()
    } else {
        raw.to_string()
    }
}

/// An open stage and the caches that make per-frame reads cheap. Not `Send` (openusd's stage is
/// not): read on one thread and hand plain data to workers.
pub struct StageReader {
    stage: usd::Stage,
    file: PathBuf,
    queries: HashMap<String, AttributeQuery>,
    xforms: XformCache,
}

impl StageReader {
    pub fn open(path: &Path) -> Result<StageReader, UsdError> {
        StageReader::open_with_overrides(path, &[])
    }

    /// Opens `path` with the layers in `overrides` (file path, usda text) read from the given
    /// text instead of from disk: a stage as it would compose after saving pending edits, with
    /// nothing written. A layer there need not exist yet (a new rig layer), the root included.
    pub fn open_with_overrides(
        path: &Path,
        overrides: &[(PathBuf, String)],
    ) -> Result<StageReader, UsdError> {
        let root_overridden = {
            let id = overlay::identifier(path);
            overrides.iter().any(|(p, _)| overlay::identifier(p) == id)
        };
        if !root_overridden {
            StageReader::check_file(path)?;
        }
        let text = path.to_string_lossy();
        let mut builder = usd::Stage::builder()
            .schema_registry(schema::registry().map_err(|e| UsdError::file(path, e))?);
        if !overrides.is_empty() {
            builder = builder.resolver(overlay::OverlayResolver::new(overrides));
        }
        let stage = builder.open(&text).map_err(|e| {
            UsdError::file(
                path,
                format!(
                    "cannot open as USD: {}",
                    describe_open_error(&e.to_string())
                ),
            )
        })?;
        Ok(StageReader {
            stage,
            file: path.to_path_buf(),
            queries: HashMap::new(),
            xforms: XformCache::new(TimeCode::new(0.0)),
        })
    }

    /// The messages a user gets for a path that cannot be a stage, before openusd's own.
    fn check_file(path: &Path) -> Result<(), UsdError> {
        if !path.exists() {
            return Err(UsdError::file(path, "file not found"));
        }
        if path.is_dir() {
            return Err(UsdError::file(path, "is a directory, not a USD file"));
        }
        if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
            return Err(UsdError::file(
                path,
                "cannot open as USD: the file is empty",
            ));
        }
        Ok(())
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The stage itself, for the writers in this crate; nothing outside it sees openusd.
    pub(crate) fn stage(&self) -> &usd::Stage {
        &self.stage
    }

    /// The identifiers of the root layer stack (session layers, the root layer, its sublayers),
    /// strongest first.
    pub fn layer_stack(&self) -> Vec<String> {
        self.stage.layer_stack()
    }

    /// Whether a prim is defined at `path` (a `def` composes there, not only `over`s).
    pub fn is_defined(&self, path: &str) -> bool {
        self.stage
            .prim(path)
            .is_ok_and(|p| p.is_defined().unwrap_or(false))
    }

    /// Whether any prim composes at `path`: a `def`, or only `over`s (a name a new prim there
    /// would collide with).
    pub fn has_prim(&self, path: &str) -> bool {
        self.stage
            .prim(path)
            .is_ok_and(|p| p.is_valid().unwrap_or(false))
    }

    /// Composition problems openusd recovered from (missing sublayers, unresolved references).
    pub fn composition_warnings(&self) -> Vec<String> {
        self.stage
            .composition_errors()
            .iter()
            .map(|e| e.to_string())
            .collect()
    }

    fn err_prim(&self, prim: &str, message: impl std::fmt::Display) -> UsdError {
        UsdError::prim(&self.file, prim, message)
    }

    fn err_prop(&self, prim: &str, prop: &str, message: impl std::fmt::Display) -> UsdError {
        UsdError::property(&self.file, prim, prop, message)
    }

    fn prim(&self, path: &str) -> Result<usd::Prim, UsdError> {
        self.stage.prim(path).map_err(|e| self.err_prim(path, e))
    }

    /// The composed value of `prim.name` at `time` (None: the default), or None when unauthored
    /// and without fallback.
    pub fn value(
        &self,
        prim: &str,
        name: &str,
        time: Option<f64>,
    ) -> Result<Option<Value>, UsdError> {
        let attr = self
            .stage
            .attribute(format!("{prim}.{name}").as_str())
            .map_err(|e| self.err_prop(prim, name, e))?;
        attr.get_at::<Value>(time.map(TimeCode::new))
            .map_err(|e| self.err_prop(prim, name, e))
    }

    /// Whether some layer has an opinion on `prim.name`'s value (a default or time samples), as
    /// opposed to a schema's fallback.
    pub fn is_authored(&self, prim: &str, name: &str) -> bool {
        self.stage
            .attribute(format!("{prim}.{name}").as_str())
            .is_ok_and(|a| a.has_authored_value().unwrap_or(false))
            || self.sample_times(prim, name).is_ok_and(|t| !t.is_empty())
    }

    fn typed<T: TryFrom<Value>>(
        &self,
        prim: &str,
        name: &str,
        wanted: &str,
    ) -> Result<Option<T>, UsdError> {
        match self.value(prim, name, None)? {
            None => Ok(None),
            Some(v) => typed::<T>(v, wanted)
                .map(Some)
                .map_err(|m| self.err_prop(prim, name, m)),
        }
    }

    /// A `float[]` attribute's default value, if authored; another type is an error naming the
    /// property.
    pub fn float_array(&self, prim: &str, name: &str) -> Result<Option<Vec<f32>>, UsdError> {
        self.typed(prim, name, "float[]")
    }

    fn required<T: TryFrom<Value>>(
        &self,
        prim: &str,
        name: &str,
        wanted: &str,
    ) -> Result<T, UsdError> {
        self.typed(prim, name, wanted)?.ok_or_else(|| {
            self.err_prop(
                prim,
                name,
                format!("is required ({wanted}) but has no value"),
            )
        })
    }

    /// A curvenet schema property: the authored value, else the schema's fallback.
    fn schema_value<T: TryFrom<Value>>(
        &self,
        prim: &str,
        name: &str,
        wanted: &str,
    ) -> Result<T, UsdError> {
        let v = match self.value(prim, name, None)? {
            Some(v) => v,
            None => schema::fallback(schema::CURVENET, name).ok_or_else(|| {
                self.err_prop(
                    prim,
                    name,
                    "has no value and the schema declares no fallback",
                )
            })?,
        };
        typed::<T>(v, wanted).map_err(|m| self.err_prop(prim, name, m))
    }

    fn schema_token(&self, prim: &str, name: &str) -> Result<String, UsdError> {
        let t: openusd::tf::Token = self.schema_value(prim, name, "token")?;
        let allowed = schema::allowed_tokens(schema::CURVENET, name);
        if !allowed.is_empty() && !allowed.iter().any(|a| a == t.as_str()) {
            return Err(self.err_prop(
                prim,
                name,
                format!("is \"{t}\"; allowed: {}", allowed.join(", ")),
            ));
        }
        Ok(t.as_str().to_string())
    }

    /// A token-valued curvenet schema property as the model's enum.
    fn schema_enum<T: UsdToken>(&self, prim: &str, name: &str) -> Result<T, UsdError> {
        let t = self.schema_token(prim, name)?;
        // The schema's allowed tokens are the enum's (a test in `tokens` holds them together).
        T::from_token(&t).ok_or_else(|| {
            let allowed: Vec<&str> = T::TOKENS.iter().map(|(_, t)| *t).collect();
            self.err_prop(
                prim,
                name,
                format!("is \"{t}\"; allowed: {}", allowed.join(", ")),
            )
        })
    }

    fn metadata<T>(&self, prim: &str, name: &str, key: &str) -> Result<Option<T>, UsdError>
    where
        T: openusd::sdf::FromValue,
        T::Error: Into<openusd::Error>,
    {
        let attr = self
            .stage
            .attribute(format!("{prim}.{name}").as_str())
            .map_err(|e| self.err_prop(prim, name, e))?;
        attr.get_metadata::<T>(key)
            .map_err(|e| self.err_prop(prim, name, e))
    }

    pub fn targets(&self, prim: &str, name: &str) -> Result<Vec<String>, UsdError> {
        let rel = self
            .stage
            .relationship(format!("{prim}.{name}").as_str())
            .map_err(|e| self.err_prop(prim, name, e))?;
        let targets = rel.targets().map_err(|e| self.err_prop(prim, name, e))?;
        Ok(targets.iter().map(|p| p.to_string()).collect())
    }

    fn has_relationship(&self, prim: &str, name: &str) -> bool {
        self.prim(prim)
            .and_then(|p| p.property_names().map_err(|e| self.err_prim(prim, e)))
            .is_ok_and(|names| names.iter().any(|n| n.as_str() == name))
    }

    fn type_name(&self, prim: &usd::Prim) -> String {
        prim.type_name()
            .ok()
            .flatten()
            .map(|t| t.as_str().to_string())
            .unwrap_or_default()
    }

    fn has_api(&self, prim: &usd::Prim, api: &str) -> bool {
        prim.api_schemas()
            .is_ok_and(|a| a.iter().any(|t| t.as_str() == api))
    }

    pub fn time_range(&self) -> TimeRange {
        TimeRange {
            start: self.stage.start_time_code(),
            end: self.stage.end_time_code(),
            time_codes_per_second: self.stage.time_codes_per_second(),
            frames_per_second: self.stage.frames_per_second(),
        }
    }

    /// A token-valued stage metadata field (e.g. `upAxis`), if authored.
    pub fn root_metadata_token(&self, field: &str) -> Option<String> {
        match self.stage.stage_metadata(field) {
            Ok(Some(Value::Token(t))) => Some(t.as_str().to_string()),
            Ok(Some(Value::String(s))) => Some(s),
            _ => None,
        }
    }

    /// A double-valued stage metadata field (e.g. `metersPerUnit`), if authored.
    pub fn root_metadata_double(&self, field: &str) -> Option<f64> {
        match self.stage.stage_metadata(field) {
            Ok(Some(Value::Double(d))) => Some(d),
            _ => None,
        }
    }

    pub fn default_prim(&self) -> Option<String> {
        self.stage.default_prim().map(|t| t.as_str().to_string())
    }

    pub fn has_authored_time_range(&self) -> bool {
        self.stage.has_authored_time_code_range()
    }

    /// Every prim the default predicate visits (defined, active, loaded), with its type name.
    pub fn prims(&self) -> Result<Vec<(String, String)>, UsdError> {
        self.prims_matching(usd::PrimPredicate::DEFAULT)
    }

    /// Every prim with an opinion, including `over`s with no `def` under them — what a rig
    /// layer opened on its own consists of.
    pub fn all_prims(&self) -> Result<Vec<(String, String)>, UsdError> {
        self.prims_matching(usd::PrimPredicate::ALL)
    }

    fn prims_matching(
        &self,
        predicate: usd::PrimPredicate,
    ) -> Result<Vec<(String, String)>, UsdError> {
        let mut paths = Vec::new();
        self.stage
            .traverse(predicate, |p| paths.push(p.to_string()))
            .map_err(|e| UsdError::file(&self.file, format!("cannot traverse the stage: {e}")))?;
        let mut out = Vec::with_capacity(paths.len());
        for path in paths {
            let prim = self.prim(&path)?;
            out.push((path, self.type_name(&prim)));
        }
        Ok(out)
    }

    fn query(&mut self, prim: &str, name: &str) -> Result<&AttributeQuery, UsdError> {
        let key = format!("{prim}.{name}");
        if !self.queries.contains_key(&key) {
            let attr = self
                .stage
                .attribute(key.as_str())
                .map_err(|e| self.err_prop(prim, name, e))?;
            self.queries.insert(key.clone(), attr.query());
        }
        Ok(&self.queries[&key])
    }

    /// The composed value of `prim.name` at stage time `time`, through a cached query.
    pub fn value_at(
        &mut self,
        prim: &str,
        name: &str,
        time: f64,
    ) -> Result<Option<Value>, UsdError> {
        let file = self.file.clone();
        let q = self.query(prim, name)?;
        q.get_at::<Value>(TimeCode::new(time))
            .map_err(|e| UsdError::property(&file, prim, name, e))
    }

    /// The authored time samples of `prim.name`, in stage time.
    pub fn sample_times(&self, prim: &str, name: &str) -> Result<Vec<f64>, UsdError> {
        let attr = self
            .stage
            .attribute(format!("{prim}.{name}").as_str())
            .map_err(|e| self.err_prop(prim, name, e))?;
        attr.time_sample_times()
            .map_err(|e| self.err_prop(prim, name, e))
    }

    /// One frame of a SkelAnimation's joint components.
    pub fn joint_pose(&mut self, anim: &str, time: f64) -> Result<JointPose, UsdError> {
        let mut get = |name: &str, wanted: &str| -> Result<Value, UsdError> {
            self.value_at(anim, name, time)?.ok_or_else(|| {
                UsdError::property(
                    &self.file,
                    anim,
                    name,
                    format!("has no value ({wanted}) at time {time}"),
                )
            })
        };
        let t = get("translations", "float3[]")?;
        let s = get("scales", "half3[]")?;
        let wrap = |name: &'static str| |m: String| UsdError::property(&self.file, anim, name, m);
        let translations = value::vec3_array_f64(t, "float3[]").map_err(wrap("translations"))?;
        let scales = value::vec3_array_f64(s, "half3[]").map_err(wrap("scales"))?;
        Ok(JointPose {
            translations,
            rotations: self.quats_at(anim, "rotations", time)?,
            scales,
        })
    }

    /// A `quatf[]` at `time`, interpolated as USD interpolates quaternions
    /// ([`curvenet_geom::xform::slerp_as_usd`]) rather than by openusd's normalising slerp.
    fn quats_at(&mut self, prim: &str, name: &str, time: f64) -> Result<Vec<DQuat>, UsdError> {
        let wanted = "quatf[]";
        let file = self.file.clone();
        let err = |m: String| UsdError::property(&file, prim, name, m);
        let linear = self.stage.interpolation_type() == InterpolationType::Linear;
        let bracket = match linear {
            true => self
                .query(prim, name)?
                .attribute()
                .bracketing_time_samples(TimeCode::new(time))
                .map_err(|e| err(e.to_string()))?,
            false => None,
        };
        let mut at = |t: f64| -> Result<Vec<DQuat>, UsdError> {
            let v = self
                .value_at(prim, name, t)?
                .ok_or_else(|| err(format!("has no value ({wanted}) at time {t}")))?;
            value::quat_array(v, wanted).map_err(err)
        };
        match bracket {
            Some((lo, hi)) if lo < hi => {
                let (a, b) = (at(lo)?, at(hi)?);
                if a.len() != b.len() {
                    // USD holds the earlier sample when array lengths differ.
                    return Ok(a);
                }
                let u = (time - lo) / (hi - lo);
                Ok(a.iter()
                    .zip(&b)
                    .map(|(&a, &b)| slerp_as_usd(a, b, u))
                    .collect())
            }
            _ => at(time),
        }
    }

    /// A prim's own (local) transform at stage time `time`, from its xformOps.
    pub fn local_transform(&mut self, prim: &str, time: f64) -> Result<DMat4, UsdError> {
        self.transform(prim, time, |cache, p| {
            cache.local_transformation(p).map(|(m, _)| m)
        })
    }

    /// A prim's local-to-world transform at stage time `time`.
    pub fn local_to_world(&mut self, prim: &str, time: f64) -> Result<DMat4, UsdError> {
        self.transform(prim, time, |cache, p| cache.local_to_world_transform(p))
    }

    fn transform(
        &mut self,
        prim: &str,
        time: f64,
        compute: impl FnOnce(
            &mut XformCache,
            &usd::Prim,
        ) -> Result<gf::Matrix4d, openusd_schemas::SchemaError>,
    ) -> Result<DMat4, UsdError> {
        let p = self.prim(prim)?;
        self.xforms.set_time(TimeCode::new(time));
        let m = compute(&mut self.xforms, &p).map_err(|e| {
            UsdError::prim(
                &self.file,
                prim,
                format!("cannot compute its transform: {e}"),
            )
        })?;
        let m = value::matrix(m);
        if !m.is_finite() {
            return Err(self.non_finite_transform(prim, time));
        }
        Ok(m)
    }

    /// Names the xformOp that makes `prim`'s transform non-finite at `time`: the first one, from
    /// the root down, so a NaN on an ancestor is blamed on the ancestor.
    fn non_finite_transform(&self, prim: &str, time: f64) -> UsdError {
        let mut chain = Vec::new();
        let mut at = self.prim(prim).ok();
        while let Some(p) = at {
            let path = p.path().to_string();
            if path == "/" {
                break;
            }
            chain.push(path);
            at = p.parent();
        }
        for path in chain.iter().rev() {
            let Ok(Some(Value::TokenVec(order))) = self.value(path, "xformOpOrder", None) else {
                continue;
            };
            for op in order {
                let name = op.as_str().trim_start_matches("!invert!");
                if name.starts_with('!') {
                    continue;
                }
                let v = self.value(path, name, Some(time)).ok().flatten();
                if v.as_ref().and_then(value::is_finite) == Some(false) {
                    return UsdError::property(
                        &self.file,
                        path,
                        name,
                        format!("is not finite at time {time}"),
                    );
                }
            }
        }
        UsdError::prim(
            &self.file,
            prim,
            format!("transform at time {time} is not finite"),
        )
    }
}
