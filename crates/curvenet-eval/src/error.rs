//! The evaluator's errors: a USD input problem, or a deformer that refused a curvenet.

use curvenet_model::Param;
use curvenet_usd::{tokens, UsdError};
use std::fmt;
use std::path::PathBuf;

/// Why a stage could not be evaluated or baked.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalError {
    /// A USD input problem: the stage, a prim or a property that does not read.
    Usd(UsdError),
    /// A curvenet's deformer refused it: at bind (e.g. the profile deformer cannot cut the mesh
    /// along the curves) or in a frame.
    Deformer {
        file: PathBuf,
        /// The curvenet prim.
        prim: String,
        /// The curvenet parameter to blame, where one is.
        param: Option<Param>,
        message: String,
    },
    /// The caller stopped a bake (Ctrl-C) after `done` of the `total` frames meant for `file`,
    /// which was not written.
    Cancelled {
        file: PathBuf,
        done: usize,
        total: usize,
    },
}

impl EvalError {
    /// The prim to blame (a curvenet, for a deformer's refusal), where one is.
    pub fn prim(&self) -> Option<&str> {
        match self {
            EvalError::Usd(e) => e.prim.as_deref(),
            EvalError::Deformer { prim, .. } => Some(prim),
            EvalError::Cancelled { .. } => None,
        }
    }

    /// The curvenet property to blame, as the schema names it.
    pub fn property(&self) -> Option<&str> {
        match self {
            EvalError::Usd(e) => e.property.as_deref(),
            EvalError::Deformer { param, .. } => param.map(tokens::param_property),
            EvalError::Cancelled { .. } => None,
        }
    }
}

impl From<UsdError> for EvalError {
    fn from(e: UsdError) -> EvalError {
        EvalError::Usd(e)
    }
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::Usd(e) => e.fmt(f),
            // One line in the same `file: prim.property: message` form as every other error.
            EvalError::Deformer {
                file,
                prim,
                param,
                message,
            } => match param {
                Some(p) => UsdError::property(file, prim, tokens::param_property(*p), message),
                None => UsdError::prim(file, prim, message),
            }
            .fmt(f),
            EvalError::Cancelled { file, done, total } => UsdError::file(
                file,
                format!("bake stopped after {done} of {total} frames; not written"),
            )
            .fmt(f),
        }
    }
}

impl std::error::Error for EvalError {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn deformer_errors_read_like_usd_errors() {
        let e = EvalError::Deformer {
            file: "a.usda".into(),
            prim: "/Arm/Net".into(),
            param: Some(Param::SamplesPerSpline),
            message: "the profile deformer cannot bind to /Arm/Mesh: sampling: no\n samples".into(),
        };
        assert_eq!(
            e.to_string(),
            "a.usda: /Arm/Net.curvenet:samplesPerSpline: the profile deformer cannot bind to \
             /Arm/Mesh: sampling: no samples"
        );
        assert_eq!(e.property(), Some("curvenet:samplesPerSpline"));
        let e = EvalError::Deformer {
            file: "a.usda".into(),
            prim: "/Arm/Net".into(),
            param: None,
            message: "m".into(),
        };
        assert_eq!(e.to_string(), "a.usda: /Arm/Net: m");
        let usd = UsdError::prim(Path::new("a.usda"), "/Arm", "missing");
        assert_eq!(EvalError::from(usd.clone()).to_string(), usd.to_string());
    }
}
