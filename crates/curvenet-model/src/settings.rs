//! A curvenet's settings one at a time, by [`Param`]: for tools that show and set them generically
//! (the editor's settings panel, `curvenet set`). The values are checked together, afterwards,
//! by [`Curvenet::validate`], as when a stage is read.

use crate::curvenet::{Basis, Curvenet, DeformerMethod, RestPose};
use crate::param::{Param, ParamError};

/// The value of one setting.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Basis(Basis),
    Deformer(DeformerMethod),
    RestPose(RestPose),
    Int(i32),
    Float(f32),
    /// A per-spline array.
    Floats(Vec<f32>),
}

impl ParamValue {
    /// What kind of value this is, as a message names what a setting expects.
    pub fn kind(&self) -> &'static str {
        match self {
            ParamValue::Basis(_) => "a basis",
            ParamValue::Deformer(_) => "a deformer method",
            ParamValue::RestPose(_) => "a rest pose",
            ParamValue::Int(_) => "an integer",
            ParamValue::Float(_) => "a number",
            ParamValue::Floats(_) => "a list of numbers",
        }
    }
}

impl Param {
    /// The parameters that are settings: all but the control points and the spline indices.
    pub fn settings() -> impl Iterator<Item = Param> {
        Param::ALL
            .into_iter()
            .filter(|p| !matches!(p, Param::Points | Param::SplineIndices))
    }
}

impl Curvenet {
    /// The value of setting `p`; `None` for the control points and the spline indices.
    pub fn setting(&self, p: Param) -> Option<ParamValue> {
        use ParamValue as V;
        let w = &self.wire;
        Some(match p {
            Param::Points | Param::SplineIndices => return None,
            Param::Basis => V::Basis(self.basis),
            Param::Deformer => V::Deformer(self.deformer),
            Param::RestPose => V::RestPose(self.rest_pose),
            Param::SamplesPerSpline => V::Int(self.samples_per_spline),
            Param::Order => V::Int(self.order),
            Param::Envelope => V::Float(self.envelope),
            Param::SurfaceTolerance => V::Float(self.surface_tolerance),
            Param::ProfileDropoffDistance => V::Float(self.profile.dropoff_distance),
            Param::WireDropoffDistance => V::Float(w.dropoff_distance),
            Param::WireSplineDropoffDistances => V::Floats(w.spline_dropoff_distances.clone()),
            Param::WireScale => V::Float(w.scale),
            Param::WireSplineScales => V::Floats(w.spline_scales.clone()),
            Param::WireRotation => V::Float(w.rotation),
            Param::WireTension => V::Float(w.tension),
            Param::WireCrossingEffect => V::Float(w.crossing_effect),
            Param::WireLocalInfluence => V::Float(w.local_influence),
        })
    }

    /// Sets `p` to `value`, refusing a value of another kind than the setting's (the message
    /// leaves the setting unnamed, as [`ParamError`]s do). Ranges are [`Curvenet::validate`]'s.
    pub fn set_setting(&mut self, p: Param, value: ParamValue) -> Result<(), ParamError> {
        use ParamValue as V;
        let expected = self
            .setting(p)
            .ok_or_else(|| ParamError::new(p, "is geometry, not a setting"))?;
        let w = &mut self.wire;
        match (p, value) {
            (Param::Basis, V::Basis(b)) => self.basis = b,
            (Param::Deformer, V::Deformer(d)) => self.deformer = d,
            (Param::RestPose, V::RestPose(r)) => self.rest_pose = r,
            (Param::SamplesPerSpline, V::Int(n)) => self.samples_per_spline = n,
            (Param::Order, V::Int(n)) => self.order = n,
            (Param::Envelope, V::Float(v)) => self.envelope = v,
            (Param::SurfaceTolerance, V::Float(v)) => self.surface_tolerance = v,
            (Param::ProfileDropoffDistance, V::Float(v)) => self.profile.dropoff_distance = v,
            (Param::WireDropoffDistance, V::Float(v)) => w.dropoff_distance = v,
            (Param::WireSplineDropoffDistances, V::Floats(v)) => w.spline_dropoff_distances = v,
            (Param::WireScale, V::Float(v)) => w.scale = v,
            (Param::WireSplineScales, V::Floats(v)) => w.spline_scales = v,
            (Param::WireRotation, V::Float(v)) => w.rotation = v,
            (Param::WireTension, V::Float(v)) => w.tension = v,
            (Param::WireCrossingEffect, V::Float(v)) => w.crossing_effect = v,
            (Param::WireLocalInfluence, V::Float(v)) => w.local_influence = v,
            (_, got) => {
                return Err(ParamError::new(
                    p,
                    format!("expects {}, not {}", expected.kind(), got.kind()),
                ))
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_reads_back_what_was_set() {
        let mut c = Curvenet::new(Basis::Bezier);
        for p in Param::settings() {
            let changed = match c.setting(p).unwrap() {
                ParamValue::Basis(_) => ParamValue::Basis(Basis::CatmullRom),
                ParamValue::Deformer(_) => ParamValue::Deformer(DeformerMethod::Wire),
                ParamValue::RestPose(_) => ParamValue::RestPose(RestPose::Preceding),
                ParamValue::Int(n) => ParamValue::Int(n + 3),
                ParamValue::Float(v) => ParamValue::Float(v + 0.25),
                ParamValue::Floats(_) => ParamValue::Floats(vec![0.5, 2.0]),
            };
            c.set_setting(p, changed.clone()).unwrap();
            assert_eq!(c.setting(p), Some(changed), "{p:?}");
        }
        assert_eq!(c.setting(Param::Points), None);
        assert_eq!(Param::settings().count(), Param::ALL.len() - 2);
    }

    #[test]
    fn a_value_of_the_wrong_kind_is_refused_and_changes_nothing() {
        let mut c = Curvenet::new(Basis::Bezier);
        let before = c.clone();
        let e = c
            .set_setting(Param::Envelope, ParamValue::Int(1))
            .unwrap_err();
        assert_eq!(e.param, Param::Envelope);
        assert_eq!(e.message, "expects a number, not an integer");
        let e = c
            .set_setting(Param::Points, ParamValue::Float(1.0))
            .unwrap_err();
        assert_eq!(e.message, "is geometry, not a setting");
        assert_eq!(c, before);
    }
}
