//! Binding each curvenet's deformer once, when the stage opens, and running it on a mesh each
//! frame. The deformers themselves know nothing of USD; this is where their errors get the file
//! and prim, and the parameter they blame, for [`EvalError`] to name as a property.

use crate::EvalError;
use curvenet_model::{Curvenet, MeshPrim};
use curvenet_profile::deformer::{DeformerOptions, ProfileDeformer, ProfileError};
use curvenet_profile::solve::SolveOptions;
use curvenet_wire::{WireDeformer, WireError};
use glam::{DMat4, Vec3};
use std::path::Path;

/// A curvenet's deformer, bound to the mesh its `curvenet:surface` names.
#[derive(Debug)]
pub(crate) enum Bound {
    Wire(WireDeformer),
    /// Bound in the mesh's space (the curvenet's drawn points carried there at bind time).
    Profile(Box<ProfileDeformer>),
}

impl Bound {
    pub(crate) fn wire(file: &Path, prim: &str, net: &Curvenet) -> Result<Bound, EvalError> {
        WireDeformer::new(net)
            .map(Bound::Wire)
            .map_err(|e| wire_error(file, prim, &e))
    }

    /// What the profile bind of `net` on `mesh` reads besides the mesh: the curvenet carried
    /// into the mesh's space by `to_mesh`, and the options the rig implies.
    pub(crate) fn profile_inputs(
        mesh: &MeshPrim,
        net: &Curvenet,
        to_mesh: DMat4,
    ) -> (Curvenet, DeformerOptions) {
        let mut in_mesh = net.clone();
        for p in &mut in_mesh.points {
            *p = to_mesh.transform_point3(p.as_dvec3()).as_vec3();
        }
        // Frames are evaluated one after another (the stage is read on one thread), so the
        // per-frame solve may use two cores: it splits its right-hand sides in two.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(2));
        let options = DeformerOptions {
            solve: SolveOptions {
                threads,
                ..SolveOptions::default()
            },
            ..crate::profile_options(mesh, net)
        };
        (in_mesh, options)
    }

    /// Binds the profile deformer of curvenet `prim` to `mesh` (rest points, in its own space),
    /// with what [`Bound::profile_inputs`] made of it.
    pub(crate) fn profile(
        file: &Path,
        prim: &str,
        mesh_path: &str,
        mesh: &MeshPrim,
        in_mesh: &Curvenet,
        options: &DeformerOptions,
    ) -> Result<Bound, EvalError> {
        ProfileDeformer::bind(&mesh.mesh, in_mesh, options)
            .map(|d| Bound::Profile(Box::new(d)))
            .map_err(|e| profile_error(file, prim, mesh_path, &e))
    }

    /// Deforms `points` (the mesh as earlier deformers left it, in its space) in place.
    /// `base` and `posed` are the curvenet posed by the rig alone and with the animator's
    /// adjustments, both in the mesh's space.
    pub(crate) fn apply(
        &self,
        net: &Curvenet,
        base: &[Vec3],
        posed: &[Vec3],
        points: &mut [Vec3],
    ) -> Result<(), String> {
        match self {
            Bound::Wire(wire) => wire
                .deform(base, posed, points)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            // An envelope of 0 switches the deformer off: skip the solve rather than blend it away.
            Bound::Profile(_) if net.envelope == 0.0 => Ok(()),
            Bound::Profile(profile) => {
                let mut out = vec![Vec3::ZERO; points.len()];
                profile
                    .deform_layered(posed, points, net.rest_pose, &mut out)
                    .map_err(|e| format!("the profile deformer failed: {e}"))?;
                // The envelope blends from what came in to the full deformation, as a Maya
                // deformer's does.
                let e = net.envelope;
                for (p, o) in points.iter_mut().zip(&out) {
                    *p += (*o - *p) * e;
                }
                Ok(())
            }
        }
    }
}

/// A profile bind error naming the curvenet, the mesh, the stage that failed and, where the
/// cause is one parameter, that parameter.
fn profile_error(file: &Path, prim: &str, mesh: &str, e: &ProfileError) -> EvalError {
    EvalError::Deformer {
        file: file.to_path_buf(),
        prim: prim.to_string(),
        param: e.param(),
        message: format!("the profile deformer cannot bind to {mesh}: {e}"),
    }
}

/// A wire bind error. The reader has already validated the settings and the spline indices; the
/// wire checks them again for library users, and this names what it found.
fn wire_error(file: &Path, prim: &str, e: &WireError) -> EvalError {
    EvalError::Deformer {
        file: file.to_path_buf(),
        prim: prim.to_string(),
        param: e.param(),
        message: e.message(),
    }
}
