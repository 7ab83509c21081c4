//! Binding knots to joints (thesis §4.2.6), with their tangent handles following.

use crate::error::AuthorError;
use crate::influences::{normalise, Influence};
use crate::net::{handle_slot, BoundCurvenet};

impl BoundCurvenet {
    /// Binds each knot to `joints` (name, weight), replacing its binding. A name is a joint's
    /// path, its own name or a unique suffix of its path ([`crate::resolve_joint`]). Weights
    /// must be finite and not negative, a joint listed twice has its weights summed, zero
    /// weights are dropped and the rest normalised to add up to 1. One joint is the thesis' parent constraint; several are
    /// a blended constraint. The handles of every spline at the knot get the same influences.
    pub fn bind_knots(&mut self, knots: &[u32], joints: &[(&str, f32)]) -> Result<(), AuthorError> {
        self.edit(|net| {
            let mut inf: Vec<Influence> = Vec::with_capacity(joints.len());
            for &(name, weight) in joints {
                let j = net.influences.resolve_joint(name)?;
                if !weight.is_finite() || weight < 0.0 {
                    return Err(AuthorError::BadWeight {
                        joint: name.to_string(),
                        weight,
                    });
                }
                inf.push((j, weight));
            }
            let inf = normalise(&inf);
            if inf.is_empty() {
                return Err(AuthorError::ZeroWeights);
            }
            for &k in knots {
                net.set_knot_influences(k, &inf)?;
            }
            Ok(())
        })
    }

    /// Removes joints from the knots' bindings (all of them with `None`), renormalising what is
    /// left; handles follow. Names resolve as [`BoundCurvenet::bind_knots`] reads them; naming a
    /// joint the curvenet does not have is an error.
    pub fn unbind_knots(
        &mut self,
        knots: &[u32],
        joints: Option<&[&str]>,
    ) -> Result<(), AuthorError> {
        self.edit(|net| {
            let remove: Option<Vec<u32>> = match joints {
                None => None,
                Some(names) => Some(
                    names
                        .iter()
                        .map(|n| net.influences.resolve_joint(n))
                        .collect::<Result<_, _>>()?,
                ),
            };
            for &k in knots {
                net.splines_at(k)?;
                let inf = match &remove {
                    None => Vec::new(),
                    Some(r) => {
                        let kept: Vec<Influence> = net.influences.per_point[k as usize]
                            .iter()
                            .copied()
                            .filter(|(j, _)| !r.contains(j))
                            .collect();
                        normalise(&kept)
                    }
                };
                net.set_knot_influences(k, &inf)?;
            }
            Ok(())
        })
    }

    /// Sets a knot's influences and its handles'.
    pub(crate) fn set_knot_influences(
        &mut self,
        knot: u32,
        inf: &[Influence],
    ) -> Result<(), AuthorError> {
        let incident = self.splines_at(knot)?;
        let basis = self.basis();
        self.influences.per_point[knot as usize] = inf.to_vec();
        for (s, end) in incident {
            let h = self.curvenet.splines[s][handle_slot(basis, end)];
            self.influences.per_point[h as usize] = inf.to_vec();
        }
        Ok(())
    }
}
