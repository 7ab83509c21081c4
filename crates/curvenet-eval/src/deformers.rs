//! Binding each curvenet's deformer once, when the stage opens, and running it on a mesh each
//! frame. The deformers themselves know nothing of USD; this is where their errors get the file,
//! prim and property a user can act on.

use curvenet_deform::wire::{WireBinding, WireError};
use curvenet_model::{Curvenet, MeshPrim};
use curvenet_profile::deformer::{DeformerOptions, ProfileDeformer, ProfileError};
use curvenet_profile::solve::SolveOptions;
use curvenet_usd::UsdError;
use glam::{DMat4, Vec3};
use std::path::Path;

/// A curvenet's deformer, bound to the mesh its `curvenet:surface` names.
#[derive(Debug)]
pub(crate) enum Bound {
    Wire(WireBinding),
    /// Bound in the mesh's space (the curvenet's drawn points carried there at bind time).
    Profile(Box<ProfileDeformer>),
}

impl Bound {
    pub(crate) fn wire(file: &Path, prim: &str, net: &Curvenet) -> Result<Bound, UsdError> {
        WireBinding::new(net)
            .map(Bound::Wire)
            .map_err(|e| wire_error(file, prim, &e))
    }

    /// Binds the profile deformer of curvenet `prim` to `mesh` (rest points, in its own space);
    /// `to_mesh` carries the curvenet's points into that space.
    pub(crate) fn profile(
        file: &Path,
        prim: &str,
        mesh_path: &str,
        mesh: &MeshPrim,
        net: &Curvenet,
        to_mesh: DMat4,
    ) -> Result<Bound, UsdError> {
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
            ..DeformerOptions::for_rig(mesh, net)
        };
        ProfileDeformer::bind(&mesh.mesh, &in_mesh, &options)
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
/// cause is one authored property, that property.
fn profile_error(file: &Path, prim: &str, mesh: &str, e: &ProfileError) -> UsdError {
    let message = format!("the profile deformer cannot bind to {mesh}: {e}");
    match e.property() {
        Some(p) => UsdError::property(file, prim, p, message),
        None => UsdError::prim(file, prim, message),
    }
}

/// A wire binding error in `prim.property: message` form, the property being the attribute the
/// message starts with.
fn wire_error(file: &Path, prim: &str, e: &WireError) -> UsdError {
    let text = e.to_string();
    match e.property() {
        Some(prop) => {
            let rest = text
                .strip_prefix(prop)
                .map(str::trim_start)
                .unwrap_or(&text);
            // "[3] = 0: …" keeps its element; "= 0: …" reads better as "is 0: …".
            let rest = rest
                .strip_prefix("= ")
                .map(|r| format!("is {r}"))
                .unwrap_or_else(|| rest.to_string());
            UsdError::property(file, prim, prop, rest)
        }
        None => UsdError::prim(file, prim, text),
    }
}
