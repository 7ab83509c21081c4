//! UsdSkel's binding resolution: which prims a SkelRoot's skeleton skins, and with what.
//!
//! The rules, as usd-core's `UsdSkelCache` applies them (each checked against usd-core 26.11 in
//! tests/conformance/test_usdskel_bindings.py):
//! - only prims under a SkelRoot are skinned, and UsdSkel does not look below a prim that is not
//!   imageable (a typeless prim, a Material, an unknown type);
//! - binding properties (`skel:skeleton`, `skel:animationSource`, `skel:joints`, the
//!   `primvars:skel:*` influences and `geomBindTransform`) are read only from prims that apply
//!   SkelBindingAPI: the prim itself or its nearest such ancestor up to the SkelRoot;
//! - from an ancestor, joint influences inherit only when they are constant (rigid).

use super::StageReader;
use crate::error::UsdError;
use crate::tokens::UsdToken;
use crate::tokens::{
    self, CONSTANT, ELEMENT_SIZE, GEOM_BIND_TRANSFORM, INTERPOLATION, JOINT_INDICES, JOINT_WEIGHTS,
    SKEL_BINDING_API, SKEL_JOINTS, SKEL_ROOT, SKEL_SKELETON, SKINNING_METHOD, VERTEX,
};
use crate::value::{self, typed};
use curvenet_model::{Influences, SkelBinding, SkeletonPrim, SkinningMethod, Unskinned};
use glam::DMat4;
use openusd::gf;
use openusd::sdf::Value;
use openusd::usd;

/// Where UsdSkel stands on a prim.
pub(super) enum Scope {
    /// Under a SkelRoot and traversed. Holds the prim and its ancestors up to and including the
    /// SkelRoot that apply SkelBindingAPI, nearest first: the prims binding properties come from.
    Traversed(Vec<String>),
    /// Why UsdSkel does not skin the prim.
    Skipped(String),
}

const NOT_UNDER_SKEL_ROOT: &str = "it is not under a SkelRoot";

fn not_imageable(ancestor: &str, ty: &str) -> String {
    let ty = if ty.is_empty() { "typeless" } else { ty };
    format!("its ancestor {ancestor} is {ty}, not imageable, and UsdSkel does not look below it")
}

/// An attribute found on the prim or an ancestor, with the prim that authors it.
struct Found {
    owner: String,
    value: Value,
}

impl StageReader {
    /// The SkelRoots above any of `prims` (every one, nested ones too), in path order.
    pub fn skel_roots_above<'a>(&self, prims: impl IntoIterator<Item = &'a str>) -> Vec<String> {
        let mut roots = std::collections::BTreeSet::new();
        for path in prims {
            let mut at = path;
            while let Some(i) = at.rfind('/').filter(|&i| i > 0) {
                at = &at[..i];
                if self
                    .prim(at)
                    .is_ok_and(|p| self.type_name(&p) == tokens::SKEL_ROOT)
                {
                    roots.insert(at.to_string());
                }
            }
        }
        roots.into_iter().collect()
    }

    /// Where `prim` stands for UsdSkel's traversal of the SkelRoots.
    pub(super) fn skel_scope(&self, prim: &usd::Prim) -> Scope {
        let mut chain = Vec::new();
        let mut at = Some(prim.clone());
        let mut own = true;
        while let Some(p) = at {
            let path = p.path().to_string();
            if path == "/" {
                break;
            }
            let ty = self.type_name(&p);
            if !own && !tokens::IMAGEABLE_TYPES.contains(&ty.as_str()) {
                return Scope::Skipped(not_imageable(&path, &ty));
            }
            if self.has_api(&p, SKEL_BINDING_API) {
                chain.push(path);
            }
            if ty == SKEL_ROOT {
                return Scope::Traversed(chain);
            }
            own = false;
            at = p.parent();
        }
        Scope::Skipped(NOT_UNDER_SKEL_ROOT.into())
    }

    /// Why UsdSkel would not skin a prim at `path`, or `None` when it would be traversed under a
    /// SkelRoot. The prim need not exist yet: its nearest existing ancestor, which must then be
    /// imageable itself, stands in for it.
    pub fn unskinnable_place(&self, path: &str) -> Option<String> {
        let mut at = path.to_string();
        loop {
            let prim = self.stage.prim(at.as_str()).ok();
            if let Some(prim) = prim.filter(|p| p.is_valid().unwrap_or(false)) {
                let ty = self.type_name(&prim);
                if at != path && !tokens::IMAGEABLE_TYPES.contains(&ty.as_str()) {
                    return Some(not_imageable(&at, &ty));
                }
                return match self.skel_scope(&prim) {
                    Scope::Traversed(_) => None,
                    Scope::Skipped(reason) => Some(reason),
                };
            }
            match at.rsplit_once('/') {
                Some(("", _)) | None => return Some(NOT_UNDER_SKEL_ROOT.into()),
                Some((parent, _)) => at = parent.to_string(),
            }
        }
    }

    /// The nearest prim of `chain` that authors attribute `name`, and its value; from an
    /// ancestor of `prim` only a constant primvar counts (primvar inheritance).
    fn found(
        &self,
        prim: &str,
        chain: &[String],
        name: &str,
        constant_above: bool,
    ) -> Result<Option<Found>, UsdError> {
        for owner in chain {
            // A schema's fallback (skinningMethod has one) is no opinion: UsdSkel looks above.
            if !self.is_authored(owner, name) {
                continue;
            }
            let Some(value) = self.value(owner, name, None)? else {
                continue;
            };
            if constant_above && owner != prim && !self.is_constant(owner, name)? {
                return Ok(None);
            }
            return Ok(Some(Found {
                owner: owner.clone(),
                value,
            }));
        }
        Ok(None)
    }

    fn is_constant(&self, prim: &str, name: &str) -> Result<bool, UsdError> {
        let interp: Option<openusd::tf::Token> = self.metadata(prim, name, INTERPOLATION)?;
        Ok(interp.is_some_and(|t| t.as_str() == CONSTANT))
    }

    /// The targets of relationship `name` on the nearest prim of `chain` that has any: an empty
    /// one (SkelBindingAPI declares both relationships) binds nothing and hides nothing above.
    pub(super) fn found_targets(
        &self,
        chain: &[String],
        name: &str,
    ) -> Result<Option<(String, Vec<String>)>, UsdError> {
        for owner in chain {
            if self.has_relationship(owner, name) {
                let targets = self.targets(owner, name)?;
                if !targets.is_empty() {
                    return Ok(Some((owner.clone(), targets)));
                }
            }
        }
        Ok(None)
    }

    /// The prim and its ancestors that apply SkelBindingAPI, nearest first, up to the root (a
    /// Skeleton's `skel:animationSource` may come from any of them).
    pub(super) fn api_ancestors(&self, prim: &usd::Prim) -> Vec<String> {
        let mut chain = Vec::new();
        let mut at = Some(prim.clone());
        while let Some(p) = at {
            let path = p.path().to_string();
            if path == "/" {
                break;
            }
            if self.has_api(&p, SKEL_BINDING_API) {
                chain.push(path);
            }
            at = p.parent();
        }
        chain
    }

    /// The skeleton `skel:skeleton` binds on the nearest prim of `chain` that authors it.
    pub(super) fn bound_skeleton(
        &self,
        chain: &[String],
        skeletons: &[SkeletonPrim],
    ) -> Result<Option<usize>, UsdError> {
        let Some((owner, targets)) = self.found_targets(chain, SKEL_SKELETON)? else {
            return Ok(None);
        };
        let Some(target) = targets.first() else {
            return Ok(None);
        };
        match skeletons.iter().position(|s| &s.path == target) {
            Some(s) => Ok(Some(s)),
            None => Err(self.err_prop(
                &owner,
                SKEL_SKELETON,
                format!("targets {target}, which is not a Skeleton"),
            )),
        }
    }

    /// A prim's UsdSkel binding, if UsdSkel skins it. A prim with joint influences that UsdSkel
    /// leaves alone goes to `unskinned`, with the reason. Malformed binding data is an error.
    pub(super) fn read_binding(
        &self,
        prim: &usd::Prim,
        num_points: usize,
        skeletons: &[SkeletonPrim],
        unskinned: &mut Vec<Unskinned>,
    ) -> Result<Option<SkelBinding>, UsdError> {
        let path = prim.path().to_string();
        let own_influences = self.value(&path, JOINT_INDICES, None)?.is_some();
        let mut skip = |reason: String| {
            unskinned.push(Unskinned {
                path: path.clone(),
                reason,
            });
            Ok(None)
        };
        let chain = match self.skel_scope(prim) {
            Scope::Traversed(chain) => chain,
            Scope::Skipped(reason) if own_influences => return skip(reason),
            Scope::Skipped(_) => return Ok(None),
        };
        let (ji, jw) = (JOINT_INDICES, JOINT_WEIGHTS);
        let indices = self.found(&path, &chain, ji, true)?;
        let weights = self.found(&path, &chain, jw, true)?;
        let (indices, weights) = match (indices, weights) {
            (Some(i), Some(w)) => (i, w),
            (None, None) if own_influences => {
                return skip(format!(
                    "it authors {ji} but does not apply SkelBindingAPI, so UsdSkel ignores them"
                ))
            }
            (None, None) => return Ok(None),
            (Some(i), None) => {
                return skip(format!("{} authors {ji} but not {jw}", i.owner));
            }
            (None, Some(w)) => {
                return skip(format!("{} authors {jw} but not {ji}", w.owner));
            }
        };
        let Some(skeleton) = self.bound_skeleton(&chain, skeletons)? else {
            return skip(format!(
                "no {SKEL_SKELETON} is bound on it or an ancestor that applies {SKEL_BINDING_API}"
            ));
        };
        let (target, skel) = (&skeletons[skeleton].path, &skeletons[skeleton].skeleton);
        let joint_map = match self.found(&path, &chain, SKEL_JOINTS, false)? {
            None => None,
            Some(Found { owner, value }) => {
                let names: Vec<openusd::tf::Token> =
                    typed(value, "token[]").map_err(|m| self.err_prop(&owner, SKEL_JOINTS, m))?;
                let mut map = Vec::with_capacity(names.len());
                for n in &names {
                    map.push(skel.joint_index(n.as_str()).ok_or_else(|| {
                        self.err_prop(
                            &owner,
                            SKEL_JOINTS,
                            format!("names joint {n}, which {target} does not have"),
                        )
                    })?);
                }
                Some(map)
            }
        };
        let joints = joint_map.clone();
        let influences = self.influences(&indices, &weights, num_points, joint_map, skel.len())?;
        let method = self.skinning_method(&path, &chain)?;
        let geom_bind = match self.found(&path, &chain, GEOM_BIND_TRANSFORM, false)? {
            None => DMat4::IDENTITY,
            Some(Found { owner, value }) => {
                let m: gf::Matrix4d = typed(value, "matrix4d")
                    .map_err(|m| self.err_prop(&owner, GEOM_BIND_TRANSFORM, m))?;
                let m = value::matrix(m);
                if !m.is_finite() {
                    return Err(self.err_prop(&owner, GEOM_BIND_TRANSFORM, "is not finite"));
                }
                m
            }
        };
        Ok(Some(SkelBinding {
            skeleton,
            influences,
            geom_bind,
            method,
            joints,
        }))
    }

    /// `primvars:skel:skinningMethod`, inherited like the other binding properties; UsdSkel's
    /// default, classicLinear, when unauthored.
    fn skinning_method(&self, path: &str, chain: &[String]) -> Result<SkinningMethod, UsdError> {
        let Some(Found { owner, value }) = self.found(path, chain, SKINNING_METHOD, false)? else {
            return Ok(SkinningMethod::ClassicLinear);
        };
        let token: openusd::tf::Token =
            typed(value, "token").map_err(|m| self.err_prop(&owner, SKINNING_METHOD, m))?;
        SkinningMethod::from_token(token.as_str()).ok_or_else(|| {
            let allowed: Vec<&str> = SkinningMethod::TOKENS.iter().map(|(_, t)| *t).collect();
            self.err_prop(
                &owner,
                SKINNING_METHOD,
                format!(
                    "is \"{token}\"; UsdSkel skins with {}",
                    allowed.join(" or ")
                ),
            )
        })
    }

    /// The packed influences from the resolved `jointIndices` and `jointWeights` primvars.
    fn influences(
        &self,
        indices: &Found,
        weights: &Found,
        num_points: usize,
        joint_map: Option<Vec<usize>>,
        joints: usize,
    ) -> Result<Influences, UsdError> {
        let (ji, jw) = (JOINT_INDICES, JOINT_WEIGHTS);
        let index_values: Vec<i32> = typed(indices.value.clone(), "int[]")
            .map_err(|m| self.err_prop(&indices.owner, ji, m))?;
        let weight_values: Vec<f32> = typed(weights.value.clone(), "float[]")
            .map_err(|m| self.err_prop(&weights.owner, jw, m))?;
        let interp: Option<openusd::tf::Token> =
            self.metadata(&indices.owner, ji, INTERPOLATION)?;
        let rigid = match interp.as_ref().map(|t| t.as_str()) {
            Some(CONSTANT) => true,
            Some(VERTEX) | None => false,
            Some(other) => {
                return Err(self.err_prop(
                    &indices.owner,
                    ji,
                    format!("has interpolation \"{other}\"; UsdSkel needs vertex or constant"),
                ))
            }
        };
        let element_size: Option<i32> = self.metadata(&indices.owner, ji, ELEMENT_SIZE)?;
        let element_size_w: Option<i32> = self.metadata(&weights.owner, jw, ELEMENT_SIZE)?;
        if element_size.unwrap_or(1) != element_size_w.unwrap_or(1) {
            return Err(self.err_prop(
                &weights.owner,
                jw,
                "has a different elementSize from jointIndices",
            ));
        }
        Influences::new(
            &index_values,
            &weight_values,
            element_size.unwrap_or(1).into(),
            rigid,
            num_points,
            joint_map.as_deref(),
            joints,
        )
        .map_err(|e| match e {
            curvenet_model::InfluenceError::NonFiniteWeight { .. }
            | curvenet_model::InfluenceError::LengthMismatch { .. } => {
                self.err_prop(&weights.owner, jw, e)
            }
            _ => self.err_prop(&indices.owner, ji, e),
        })
    }
}
