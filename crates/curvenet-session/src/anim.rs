//! The animator's side of a session: [`Op::Adjust`](crate::Op::Adjust) keys a knot's
//! `CurvenetAdjustment` in the animation layer the session was given
//! ([`Session::with_anim_layer`]); the rig layer is not touched.
//!
//! The knot's adjustment prim is the one the stage already has for that knot, else one this
//! session made, else a new one beside the curvenet, named `<Curvenet>Knot<K>Adjust` (the
//! example rigs' `…Adjust` suffix, with the knot in the name since it is made for one knot).

use crate::op::OpDetail;
use crate::session::{EditError, Session};
use curvenet_author::{handle_slot, AuthorError, End, InvariantError};
use curvenet_model::Curvenet;
use curvenet_usd::anim::{self, AdjustOp, AdjustValues, Existing, NewAdjustment};
use curvenet_usd::layer::LayerFile;
use curvenet_usd::StageReader;
use glam::DVec3;
use std::collections::BTreeMap;
use std::path::Path;

/// The animation layer being keyed.
pub(crate) struct AnimEdit {
    pub(crate) layer: LayerFile,
    /// Not in the stage's layer stack yet: sublayered into the root (strongest) on save.
    pub(crate) sublayer_into_root: Option<String>,
    /// Its text when opened, for diffs.
    pub(crate) original_text: String,
    /// Whether anything was keyed (only then does saving write it).
    pub(crate) edited: bool,
    /// Adjustment prims this session defined, by (curvenet, knot).
    pub(crate) made: BTreeMap<(String, u32), String>,
}

impl AnimEdit {
    /// Whether saving must write the layer: something was keyed, or its text is not the file's
    /// (a session rebuilt from earlier texts, as an editor's undo past a save makes).
    pub(crate) fn unsaved(&self) -> bool {
        self.edited
            || !self.original_text.is_empty()
                && self.layer.to_text().is_ok_and(|t| t != self.original_text)
    }
}

/// Where a knot's adjustment prim comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Origin {
    /// The stage as opened has it (in this layer or another).
    Stage,
    /// This session defined it.
    Made,
    /// It is to be defined now.
    New,
}

/// The message when no animation layer was given: the flag and argument that give one.
pub const NO_ANIM_LAYER: &str =
    "adjust: no animation layer to key in (give one: --anim-layer FILE, or anim_layer= in Python)";

impl Session {
    /// Adds the layer [`Op::Adjust`](crate::Op::Adjust) keys go to (created when it does not
    /// exist, and then sublayered into the stage's root layer, strongest, on save — or into the
    /// stage file of [`Session::edit_stage`] when that root is not ours to rewrite). It must not
    /// be the rig layer: the two are saved separately.
    pub fn with_anim_layer(mut self, path: &Path) -> Result<Session, EditError> {
        if crate::session::same_file(path, self.layer_path()) {
            return Err(self.err(format!(
                "{}: the animation layer must be another layer than the one rig edits go to ({})",
                path.display(),
                self.layer_path().display()
            )));
        }
        let mut layer = anim::open_layer(path)?;
        let original_text = match self.overridden(path) {
            Some(text) => {
                layer.restore(text)?;
                text.to_string()
            }
            None if layer.was_created() => String::new(),
            None => layer.to_text()?,
        };
        // New to a root that must not be rewritten: it goes into a stage file of its own.
        self.plan_root_for(path)?;
        if self.edit_stage() != self.stage_path()
            && crate::session::same_file(path, self.edit_stage())
        {
            return Err(self.err(format!(
                "{}: the animation layer must be another layer than the stage file that sublayers the edits",
                path.display()
            )));
        }
        let sublayer_into_root = self.sublayer_entry(path);
        // The pending root layer gains this sublayer too.
        self.pending_root = std::cell::OnceCell::new();
        self.anim = Some(AnimEdit {
            layer,
            sublayer_into_root,
            original_text,
            edited: false,
            made: BTreeMap::new(),
        });
        Ok(self)
    }

    /// The animation layer, if the session has one.
    pub fn anim_layer_path(&self) -> Option<&Path> {
        self.anim.as_ref().map(|a| a.layer.path())
    }

    /// The animation layer's text as saving would write it.
    pub fn anim_layer_text(&self) -> Result<Option<String>, EditError> {
        match &self.anim {
            Some(a) => Ok(Some(a.layer.to_text()?)),
            None => Ok(None),
        }
    }

    /// Keys `values` on knot `knot` of `curvenet` at stage time `time`.
    pub(crate) fn adjust(
        &mut self,
        curvenet: &str,
        knot: u32,
        time: f64,
        values: &AdjustValues,
    ) -> Result<OpDetail, EditError> {
        if self.anim.is_none() {
            return Err(self.err(NO_ANIM_LAYER));
        }
        check_values(time, values).map_err(|m| self.err(format!("{curvenet}: adjust: {m}")))?;
        self.check_knot(curvenet, knot)?;
        let (prim, origin) = self.adjustment_prim(curvenet, knot);
        // An adjustment the stage has: its samples in other layers, for the first key here.
        let existing = match origin {
            Origin::Stage => Some(Existing::read(&mut self.reader, &prim)?),
            Origin::Made | Origin::New => None,
        };
        let created = origin == Origin::New;
        let new = created.then_some(NewAdjustment { curvenet, knot });
        let before = match self.anim.as_mut() {
            Some(anim) => {
                let before = anim.layer.to_text()?;
                anim::key(&mut anim.layer, &prim, new, existing.as_ref(), time, values)?;
                before
            }
            None => return Err(self.err(NO_ANIM_LAYER)),
        };
        if existing.is_some() {
            if let Err(e) = self.check_key_shows(&prim, time, values) {
                if let Some(a) = self.anim.as_mut() {
                    a.layer.restore(&before)?;
                }
                return Err(e);
            }
        }
        if let Some(a) = self.anim.as_mut() {
            a.edited = true;
            if created {
                a.made.insert((curvenet.to_string(), knot), prim.clone());
            }
        }
        Ok(OpDetail::Adjusted {
            prim,
            knot,
            time,
            created,
            values: *values,
        })
    }

    /// Refuses a point that is not a knot of the curvenet as the session knows it.
    fn check_knot(&mut self, curvenet: &str, knot: u32) -> Result<(), EditError> {
        if self.is_deleted(curvenet) {
            return Err(self.err(format!(
                "{curvenet}: deleted in this session (save and reopen to edit it again)"
            )));
        }
        let net = match self.edited().get(curvenet) {
            Some(l) => l.net.curvenet().clone(),
            None => self
                .scene()
                .curvenets
                .iter()
                .find(|c| c.path == curvenet)
                .map(|c| c.curvenet.clone())
                .ok_or_else(|| self.err(format!("{curvenet}: no such curvenet on the stage")))?,
        };
        match not_a_knot(&net, knot) {
            None => Ok(()),
            Some(error) => Err(EditError::Author {
                file: self.stage_path().to_path_buf(),
                curvenet: curvenet.to_string(),
                error,
            }),
        }
    }

    /// The knot's adjustment prim, and where it comes from.
    fn adjustment_prim(&self, curvenet: &str, knot: u32) -> (String, Origin) {
        let made = self.anim.as_ref().map(|a| &a.made);
        if let Some(p) = made.and_then(|m| m.get(&(curvenet.to_string(), knot))) {
            return (p.clone(), Origin::Made);
        }
        let scene = self.scene();
        let on_stage = scene.adjustments.iter().find(|a| {
            a.knot == knot
                && scene
                    .curvenets
                    .get(a.curvenet)
                    .is_some_and(|c| c.path == curvenet)
        });
        if let Some(a) = on_stage {
            return (a.path.clone(), Origin::Stage);
        }
        let (parent, name) = curvenet.rsplit_once('/').unwrap_or(("", curvenet));
        let taken =
            |p: &str| self.reader.is_defined(p) || made.is_some_and(|m| m.values().any(|v| v == p));
        let base = format!("{parent}/{name}Knot{knot}Adjust");
        let mut prim = base.clone();
        let mut n = 2;
        while taken(&prim) {
            prim = format!("{base}{n}");
            n += 1;
        }
        (prim, Origin::New)
    }

    /// Refuses a key that the composed stage would not show: a layer stronger than the
    /// animation layer has its own samples of the op (USD takes an attribute's samples from the
    /// strongest layer that has any) or leaves the op out of `xformOpOrder`.
    fn check_key_shows(
        &self,
        prim: &str,
        time: f64,
        values: &AdjustValues,
    ) -> Result<(), EditError> {
        let pending = self.pending_layers()?;
        let mut reader = StageReader::open_with_overrides(self.edit_stage(), &pending)?;
        let shown = anim::values_at(&mut reader, prim, time)?;
        for op in AdjustOp::ALL {
            let Some(want) = values.get(op) else { continue };
            let close = shown.get(op).is_some_and(|got| {
                (got - want).abs().max_element() <= 1e-5 * want.abs().max_element().max(1.0)
            });
            if !close {
                let layer = self.anim_layer_path().map(Path::display);
                return Err(self.err(format!(
                    "{prim}.{}: a layer stronger than {} decides this value, so a key there would not show; key it in that layer",
                    op.attribute(),
                    layer.map(|l| l.to_string()).unwrap_or_default()
                )));
            }
        }
        Ok(())
    }
}

/// Why `time` and `values` cannot be keyed, if they cannot.
fn check_values(time: f64, values: &AdjustValues) -> Result<(), String> {
    if !time.is_finite() {
        return Err(format!("time {time} is not a finite time code"));
    }
    if AdjustOp::ALL.iter().all(|&op| values.get(op).is_none()) {
        return Err("nothing to key (give translate, rotate or scale)".into());
    }
    for (op, name) in [
        (AdjustOp::Translate, "translate"),
        (AdjustOp::Rotate, "rotate"),
        (AdjustOp::Scale, "scale"),
    ] {
        if let Some(v) = values.get(op).filter(|v| !v.is_finite()) {
            return Err(format!("{name} {}: expected three finite numbers", fmt3(v)));
        }
    }
    Ok(())
}

fn fmt3(v: DVec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// Why point `k` of `net` is not a knot an adjustment can move, if it is not.
fn not_a_knot(net: &Curvenet, k: u32) -> Option<AuthorError> {
    if net.knots().contains(&k) {
        return None;
    }
    if k as usize >= net.points.len() {
        return Some(AuthorError::PointOutOfRange {
            point: k,
            points: net.points.len(),
        });
    }
    for (spline, s) in net.splines.iter().enumerate() {
        for end in [End::Start, End::End] {
            if s[handle_slot(net.basis, end)] == k {
                return Some(AuthorError::NotAKnot {
                    point: k,
                    spline,
                    end,
                });
            }
        }
    }
    Some(InvariantError::UnusedPoint(k).into())
}
