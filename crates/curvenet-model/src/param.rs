//! The curvenet's settings and arrays, named by what they are rather than by how the schema spells
//! them: deformers and checks report problems against a [`Param`], and `curvenet-usd` (the one
//! crate that knows property names) turns it into the property a user can act on.

use crate::curvenet::{Curvenet, DeformerMethod};

/// One of the curvenet's authored values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    /// The control-point pool.
    Points,
    /// Four pool indices per spline.
    SplineIndices,
    Basis,
    SamplesPerSpline,
    Deformer,
    RestPose,
    Order,
    Envelope,
    SurfaceTolerance,
    ProfileDropoffDistance,
    WireDropoffDistance,
    WireSplineDropoffDistances,
    WireScale,
    WireSplineScales,
    WireRotation,
    WireTension,
    WireCrossingEffect,
    WireLocalInfluence,
}

impl Param {
    /// Every parameter, in the schema's order.
    pub const ALL: [Param; 18] = [
        Param::Points,
        Param::SplineIndices,
        Param::Basis,
        Param::SamplesPerSpline,
        Param::Deformer,
        Param::RestPose,
        Param::Order,
        Param::Envelope,
        Param::SurfaceTolerance,
        Param::ProfileDropoffDistance,
        Param::WireDropoffDistance,
        Param::WireSplineDropoffDistances,
        Param::WireScale,
        Param::WireSplineScales,
        Param::WireRotation,
        Param::WireTension,
        Param::WireCrossingEffect,
        Param::WireLocalInfluence,
    ];
}

/// A value of one parameter (or of one element of it) that no deformer can use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ParamError {
    pub param: Param,
    /// The element at fault, for array parameters.
    pub index: Option<usize>,
    /// What is wrong, without the parameter's name (the caller names it in its own terms).
    pub message: String,
}

impl ParamError {
    pub fn new(param: Param, message: impl Into<String>) -> ParamError {
        ParamError {
            param,
            index: None,
            message: message.into(),
        }
    }

    pub fn at(param: Param, index: usize, message: impl Into<String>) -> ParamError {
        ParamError {
            param,
            index: Some(index),
            message: message.into(),
        }
    }
}

/// `is 0` for a value, `[3] = 0` for an element, as the messages begin.
fn refused(param: Param, index: Option<usize>, v: f32, why: &str) -> ParamError {
    let lead = match index {
        Some(i) => format!("[{i}] = {v}"),
        None => format!("is {v}"),
    };
    ParamError {
        param,
        index,
        message: format!("{lead}: {why}"),
    }
}

fn finite(param: Param, index: Option<usize>, v: f32) -> Result<f32, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(refused(param, index, v, "must be a finite number"))
    }
}

fn positive(param: Param, index: Option<usize>, v: f32) -> Result<f32, ParamError> {
    finite(param, index, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(refused(
            param,
            index,
            v,
            "the drop-off distance must be greater than 0",
        ))
    }
}

fn non_negative(param: Param, index: Option<usize>, v: f32) -> Result<f32, ParamError> {
    finite(param, index, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(refused(param, index, v, "must not be negative"))
    }
}

fn unit(param: Param, index: Option<usize>, v: f32) -> Result<f32, ParamError> {
    finite(param, index, v)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(refused(param, index, v, "must lie in [0, 1]"))
    }
}

/// A per-spline array: empty (every spline takes the global value) or one valid value per spline.
fn per_spline(
    param: Param,
    values: &[f32],
    splines: usize,
    check: fn(Param, Option<usize>, f32) -> Result<f32, ParamError>,
) -> Result<(), ParamError> {
    if !values.is_empty() && values.len() != splines {
        return Err(ParamError::new(
            param,
            format!(
                "has {} values; it needs none, or one per spline ({splines})",
                values.len()
            ),
        ));
    }
    for (i, &v) in values.iter().enumerate() {
        check(param, Some(i), v)?;
    }
    Ok(())
}

impl Curvenet {
    /// Checks the settings its deformer uses: the envelope finite; for the profile deformer, a
    /// reach finite and ≥ 0; for the wire, drop-offs finite and > 0, scales finite and ≥ 0,
    /// `rotation`, `crossingEffect` and `localInfluence` in [0, 1], `tension` finite, per-spline
    /// arrays empty or one value per spline. The pool and the spline indices are checked where
    /// they are read ([`Curvenet::splines_from_indices`]); the samples per spline by the profile
    /// deformer's sampling, whose refusal `curvenet check` reports as a bind failure.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_as(self.deformer)
    }

    /// [`validate`](Self::validate) as if the curvenet named `deformer`: for binding a deformer
    /// by hand, whatever the curvenet's own setting.
    pub fn validate_as(&self, deformer: DeformerMethod) -> Result<(), ParamError> {
        finite(Param::Envelope, None, self.envelope)?;
        match deformer {
            DeformerMethod::Profile => self.validate_profile(),
            DeformerMethod::Wire => self.validate_wire(),
        }
    }

    fn validate_profile(&self) -> Result<(), ParamError> {
        let param = Param::ProfileDropoffDistance;
        let d = self.profile.dropoff_distance;
        // Infinity is a reach ("no limit"); NaN and negative distances are not.
        if d.is_nan() || d < 0.0 {
            return Err(ParamError::new(
                param,
                format!(
                    "is {d}; it must be a distance of at least 0 (0: derived from the curvenet, inf: no limit)"
                ),
            ));
        }
        Ok(())
    }

    fn validate_wire(&self) -> Result<(), ParamError> {
        let w = &self.wire;
        let n = self.splines.len();
        positive(Param::WireDropoffDistance, None, w.dropoff_distance)?;
        non_negative(Param::WireScale, None, w.scale)?;
        per_spline(
            Param::WireSplineDropoffDistances,
            &w.spline_dropoff_distances,
            n,
            positive,
        )?;
        per_spline(Param::WireSplineScales, &w.spline_scales, n, non_negative)?;
        unit(Param::WireRotation, None, w.rotation)?;
        finite(Param::WireTension, None, w.tension)?;
        unit(Param::WireCrossingEffect, None, w.crossing_effect)?;
        unit(Param::WireLocalInfluence, None, w.local_influence)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Basis;

    #[test]
    fn schema_fallbacks_are_valid() {
        let mut c = Curvenet::new(Basis::Bezier);
        assert_eq!(c.validate(), Ok(()));
        c.deformer = DeformerMethod::Wire;
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn each_bad_value_names_its_parameter_and_element() {
        let wire = || Curvenet {
            deformer: DeformerMethod::Wire,
            ..Curvenet::new(Basis::Bezier)
        };
        let mut c = wire();
        c.splines = vec![[0, 1, 2, 3], [3, 4, 5, 6]];
        c.wire.spline_dropoff_distances = vec![1.0, 0.0];
        let e = c.validate().unwrap_err();
        assert_eq!(
            (e.param, e.index),
            (Param::WireSplineDropoffDistances, Some(1))
        );
        assert_eq!(
            e.message,
            "[1] = 0: the drop-off distance must be greater than 0"
        );

        let mut c = wire();
        c.wire.spline_scales = vec![1.0];
        c.splines = vec![[0, 1, 2, 3], [3, 4, 5, 6]];
        let e = c.validate().unwrap_err();
        assert_eq!((e.param, e.index), (Param::WireSplineScales, None));

        let mut c = wire();
        c.wire.rotation = 1.5;
        assert_eq!(c.validate().unwrap_err().param, Param::WireRotation);

        let mut c = Curvenet::new(Basis::Bezier);
        c.envelope = f32::NAN;
        assert_eq!(c.validate().unwrap_err().param, Param::Envelope);

        // Left to the profile deformer's sampling (a bind failure, as `curvenet check` says).
        let mut c = Curvenet::new(Basis::Bezier);
        c.samples_per_spline = 0;
        assert_eq!(c.validate(), Ok(()));

        let mut c = Curvenet::new(Basis::Bezier);
        c.profile.dropoff_distance = -1.0;
        let e = c.validate().unwrap_err();
        assert_eq!(e.param, Param::ProfileDropoffDistance);
        assert_eq!(
            e.message,
            "is -1; it must be a distance of at least 0 (0: derived from the curvenet, inf: no limit)"
        );
        c.profile.dropoff_distance = f32::NAN;
        assert_eq!(
            c.validate().unwrap_err().param,
            Param::ProfileDropoffDistance
        );
        c.profile.dropoff_distance = f32::INFINITY;
        assert_eq!(c.validate(), Ok(()), "inf: no limit");

        // A wire bound by hand checks the wire's settings, whatever the curvenet names.
        let mut c = Curvenet::new(Basis::Bezier);
        c.wire.dropoff_distance = 0.0;
        assert_eq!(c.validate(), Ok(()));
        let e = c.validate_as(DeformerMethod::Wire).unwrap_err();
        assert_eq!(e.param, Param::WireDropoffDistance);
        assert_eq!(
            e.message,
            "is 0: the drop-off distance must be greater than 0"
        );
    }
}
