//! Curvenets as authored, unchecked: what `curvenet diff` compares. Unlike
//! [`StageReader::read_scene`] this needs no mesh or skeleton, so a rig layer opened on its own —
//! its mesh and skeleton in layers that are not there — still reads.

use super::StageReader;
use crate::error::UsdError;
use crate::schema;
use crate::tokens;
use crate::value;
use glam::Vec3;
use openusd::gf;
use openusd::sdf::Value;

/// The settings [`RawCurvenet::settings`] holds, in the order they are reported.
const SETTINGS: &[&str] = &[
    tokens::BASIS,
    tokens::SAMPLES_PER_SPLINE,
    tokens::DEFORMER,
    tokens::REST_POSE,
    tokens::ORDER,
    tokens::ENVELOPE,
    tokens::SURFACE_TOLERANCE,
    tokens::WIRE_DROPOFF_DISTANCE,
    tokens::WIRE_SPLINE_DROPOFF_DISTANCES,
    tokens::WIRE_SCALE,
    tokens::WIRE_SPLINE_SCALES,
    tokens::WIRE_ROTATION,
    tokens::WIRE_TENSION,
    tokens::WIRE_CROSSING_EFFECT,
    tokens::WIRE_LOCAL_INFLUENCE,
    tokens::PROFILE_LAMBDA,
    tokens::PROFILE_DROPOFF_DISTANCE,
];
const RELATIONSHIPS: &[&str] = &[tokens::SURFACE, tokens::SKEL_SKELETON];

/// One curvenet's composed values. A value of the wrong type reads as absent (empty), and
/// splines with an index outside the pool are left out: a comparison reports what is there
/// rather than refusing a half-edited rig.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawCurvenet {
    pub points: Vec<Vec3>,
    pub splines: Vec<[u32; 4]>,
    /// Every schema setting by property name, with its value (else the schema's fallback) as
    /// JSON text, empty when it has neither.
    pub settings: Vec<(&'static str, String)>,
    /// `curvenet:surface` and `skel:skeleton`, by name, with their targets.
    pub relationships: Vec<(&'static str, Vec<String>)>,
    /// `skel:joints`, `primvars:skel:jointIndices` and `primvars:skel:jointWeights` as authored.
    pub joints: Vec<String>,
    pub joint_indices: Vec<i32>,
    pub joint_weights: Vec<f32>,
}

impl StageReader {
    /// Every curvenet with an opinion on the stage (`over`s included), by prim path.
    pub fn raw_curvenets(&self) -> Result<Vec<(String, RawCurvenet)>, UsdError> {
        let mut out = Vec::new();
        for (prim, ty) in self.all_prims()? {
            if ty == schema::CURVENET {
                let net = self.raw_curvenet(&prim)?;
                out.push((prim, net));
            }
        }
        Ok(out)
    }

    /// Curvenet `prim` as authored (see [`RawCurvenet`]); errs only where the stage cannot
    /// answer for a setting or the joints.
    pub fn raw_curvenet(&self, prim: &str) -> Result<RawCurvenet, UsdError> {
        let points = value::vec3f_array(self.lenient::<gf::Vec3f>(prim, tokens::POINTS));
        let indices: Vec<i32> = self.lenient(prim, tokens::SPLINE_INDICES);
        let splines = indices
            .chunks_exact(4)
            .filter(|c| c.iter().all(|&i| i >= 0 && (i as usize) < points.len()))
            .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32, c[3] as u32])
            .collect();
        let mut settings = Vec::with_capacity(SETTINGS.len());
        for &name in SETTINGS {
            let v = self
                .value(prim, name, None)?
                .or_else(|| schema::fallback(schema::CURVENET, name));
            let text = v
                .as_ref()
                .map(|v| value::to_json(v).to_string())
                .unwrap_or_default();
            settings.push((name, text));
        }
        let relationships = RELATIONSHIPS
            .iter()
            .map(|&name| (name, self.targets(prim, name).unwrap_or_default()))
            .collect();
        let joints = self
            .value(prim, tokens::SKEL_JOINTS, None)?
            .and_then(|v| Vec::<openusd::tf::Token>::try_from(v).ok())
            .map(|t| t.iter().map(|j| j.as_str().to_string()).collect())
            .unwrap_or_default();
        Ok(RawCurvenet {
            points,
            splines,
            settings,
            relationships,
            joints,
            joint_indices: self.lenient(prim, tokens::JOINT_INDICES),
            joint_weights: self.lenient(prim, tokens::JOINT_WEIGHTS),
        })
    }

    /// An array attribute's default value; empty when unreadable, unauthored or of another type.
    fn lenient<T>(&self, prim: &str, name: &str) -> Vec<T>
    where
        Vec<T>: TryFrom<Value>,
    {
        self.value(prim, name, None)
            .ok()
            .flatten()
            .and_then(|v| Vec::<T>::try_from(v).ok())
            .unwrap_or_default()
    }
}
