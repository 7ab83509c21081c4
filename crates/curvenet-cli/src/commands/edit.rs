//! The authoring subcommands: each reads its arguments into a `curvenet_session::Op`, opens a
//! session on the stage, applies the operation and writes the result into the edit layer (or,
//! with `--dry-run`, prints what it would write).

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use curvenet_author::Options;
use curvenet_session::{parse, Op, OpDetail, OpOutcome, Session};
use glam::{DVec3, Vec3};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args)]
pub struct Common {
    /// The composed stage the curvenet lives on.
    pub stage: PathBuf,
    /// The Curvenet prim, e.g. /Arm/ElbowNet.
    pub curvenet: String,
    /// The layer to write (default: the stage's root layer; a .usdz needs one). A new layer is
    /// created and sublayered into the root layer on save; when the root is an asset as handed
    /// over — a .usdz package or a binary crate file (.usdc, binary .usd), never rewritten — it
    /// goes into a new stage file beside the layer instead, <layer stem>.stage.usda (rig.usda →
    /// rig.stage.usda), which sublayers it over the asset: open that file to see the edits.
    #[arg(long)]
    pub layer: Option<PathBuf>,
    /// Print what would change and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Print a JSON report on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct DrawOptions {
    /// Reuse an existing knot when a stroke ends within its handle radius (default on).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    merge: bool,
    /// Handle radius (also the merge threshold): `local` (half the local edge length, the default),
    /// `thesis` (the Maya tool's algorithm 5) or a length in scene units.
    #[arg(long, default_value = "local")]
    sizing: String,
    /// How far a stroke end may be from the surface: a length in scene units (default: one local
    /// edge length).
    #[arg(long)]
    tolerance: Option<f32>,
}

#[derive(Subcommand)]
pub enum EditCommand {
    /// Start a new curvenet on a mesh.
    #[command(
        after_help = "Examples:\n  curvenet create shot.usda /Arm/ElbowNet --mesh /Arm/Mesh --layer rig_arms.usda\n  curvenet create shot.usda /Arm/ElbowNet --mesh /Arm/Mesh --rest-pose preceding --layer rig_arms.usda\n  \
curvenet create character.usdz /Char/ArmNet --mesh /Char/Body --layer rig.usda\n    (writes rig.usda and rig.stage.usda, which sublayers it over character.usdz: open that one)"
    )]
    Create {
        #[command(flatten)]
        common: Common,
        /// The Mesh prim it profiles.
        #[arg(long)]
        mesh: String,
        #[arg(long, default_value = "bezier", value_parser = ["bezier", "catmullRom"])]
        basis: String,
        #[arg(long, value_parser = ["profile", "wire"])]
        deformer: Option<String>,
        /// What the profile deformer deforms from: the pose the curvenet is drawn in
        /// (`projection`, the schema's fallback) or the mesh as skinning left it (`preceding`).
        /// Default: `preceding` on a skinned mesh (authored), else the fallback.
        #[arg(long, value_parser = ["projection", "preceding"])]
        rest_pose: Option<String>,
    },
    /// Remove a curvenet's spec from the edit layer.
    #[command(
        name = "delete",
        after_help = "Example:\n  curvenet delete shot.usda /Arm/ElbowNet --layer rig.usda"
    )]
    DeleteNet {
        #[command(flatten)]
        common: Common,
    },
    /// Draw splines between world-space points snapped to the surface.
    #[command(
        after_help = "Examples:\n  curvenet draw shot.usda /Arm/ElbowNet --from 0.6,0.25,0 --to 1.5,0.25,0\n  \
curvenet draw shot.usda /Arm/ElbowNet --strokes strokes.json\n\nstrokes.json: [[[x,y,z],[x,y,z]], ...] (world space)"
    )]
    Draw {
        #[command(flatten)]
        common: Common,
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        from: Option<String>,
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        to: Option<String>,
        /// A JSON file of strokes: [[[x,y,z],[x,y,z]], ...].
        #[arg(long)]
        strokes: Option<PathBuf>,
        #[command(flatten)]
        options: DrawOptions,
    },
    /// Split a spline at a parameter or at the curve point nearest a position.
    #[command(
        after_help = "Examples:\n  curvenet split shot.usda /Arm/ElbowNet --spline 2 --at 0.5\n  \
curvenet split shot.usda /Arm/ElbowNet --spline 2 --near 1.2,0.25,0"
    )]
    Split {
        #[command(flatten)]
        common: Common,
        #[arg(long)]
        spline: usize,
        #[arg(long, conflicts_with = "near")]
        at: Option<f32>,
        #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
        near: Option<String>,
    },
    /// Delete splines; control points no other spline uses go with them.
    #[command(
        name = "delete-spline",
        after_help = "Example:\n  curvenet delete-spline shot.usda /Arm/ElbowNet --spline 3,4"
    )]
    DeleteSpline {
        #[command(flatten)]
        common: Common,
        #[arg(long, value_delimiter = ',', required = true)]
        spline: Vec<usize>,
    },
    /// Merge knots into one (their mean, on the surface).
    #[command(after_help = "Example:\n  curvenet merge shot.usda /Arm/ElbowNet --knots 3,7")]
    Merge {
        #[command(flatten)]
        common: Common,
        #[arg(long, value_delimiter = ',', required = true)]
        knots: Vec<u32>,
    },
    /// Separate a shared knot into one copy per spline.
    #[command(after_help = "Example:\n  curvenet separate shot.usda /Arm/ElbowNet --knot 3")]
    Separate {
        #[command(flatten)]
        common: Common,
        #[arg(long)]
        knot: u32,
    },
    /// Slide a knot along the surface by a world-space offset; its tangents come along.
    #[command(
        after_help = "Example:\n  curvenet slide shot.usda /Arm/ElbowNet --knot 3 --by 0,0,0.05"
    )]
    Slide {
        #[command(flatten)]
        common: Common,
        #[arg(long)]
        knot: u32,
        #[arg(long, value_name = "DX,DY,DZ", allow_hyphen_values = true)]
        by: String,
    },
    /// Mirror splines across a plane (default: the character's left/right plane), binding the
    /// copies to the mirrored joints (L_/R_, _l/_r, Left/Right).
    #[command(after_help = "Examples:\n  curvenet mirror shot.usda /Body/Net\n  \
curvenet mirror shot.usda /Body/Net --splines 0,1 --normal 1,0,0 --point 0,0,0")]
    Mirror {
        #[command(flatten)]
        common: Common,
        #[arg(long, value_delimiter = ',')]
        splines: Option<Vec<usize>>,
        /// World-space plane normal (with --point).
        #[arg(
            long,
            value_name = "X,Y,Z",
            allow_hyphen_values = true,
            requires = "point"
        )]
        normal: Option<String>,
        #[arg(
            long,
            value_name = "X,Y,Z",
            allow_hyphen_values = true,
            requires = "normal"
        )]
        point: Option<String>,
    },
    /// Bind knots (and their tangents) to weighted joints of the skeleton, or by the skin under
    /// them (--from-skin: the mesh's joint weights at each knot's surface point, so the knot
    /// moves with the skinned surface it sits on).
    #[command(
        after_help = "Examples:\n  curvenet bind shot.usda /Arm/ElbowNet --knots 0,1 --joint shoulder/elbow\n  \
curvenet bind shot.usda /Arm/ElbowNet --knots 2 --joint shoulder=0.3 --joint shoulder/elbow=0.7\n  \
curvenet bind shot.usda /Arm/ElbowNet --from-skin              # every knot\n  \
curvenet bind shot.usda /Arm/ElbowNet --from-skin --knots 0,3"
    )]
    Bind {
        #[command(flatten)]
        common: Common,
        /// The knots to bind (with --from-skin: default every knot).
        #[arg(long, value_delimiter = ',', required_unless_present = "from_skin")]
        knots: Vec<u32>,
        /// A joint, optionally with a weight (JOINT=W); repeat for a blended constraint. Its
        /// path, its own name or any unique end of its path (whole components: `LeftFoot` for
        /// `Hips/LeftUpLeg/LeftLeg/LeftFoot`, or `LeftLeg/LeftFoot`); reported as the full path.
        #[arg(
            long = "joint",
            required_unless_present = "from_skin",
            conflicts_with = "from_skin"
        )]
        joints: Vec<String>,
        /// Bind by the skin of the curvenet's mesh instead of to named joints.
        #[arg(long)]
        from_skin: bool,
    },
    /// Remove joints (default: all) from knots' bindings.
    #[command(after_help = "Example:\n  curvenet unbind shot.usda /Arm/ElbowNet --knots 0,1")]
    Unbind {
        #[command(flatten)]
        common: Common,
        #[arg(long, value_delimiter = ',', required = true)]
        knots: Vec<u32>,
        /// A joint to remove, named as bind's --joint names it; repeat for several (default: all).
        #[arg(long = "joint")]
        joints: Vec<String>,
    },
    /// Set curvenet settings (basis, deformer, rest pose, envelope, the profile and wire
    /// parameters, ...), each checked as reading the stage checks it.
    #[command(after_help = SET_HELP)]
    Set {
        #[command(flatten)]
        common: Common,
        /// NAME=VALUE, NAME a curvenet property (`curvenet:envelope`); VALUE a number, a token
        /// or a list of numbers (`[1, 0.5]`). Later values of one NAME win.
        #[arg(required = true, value_name = "NAME=VALUE")]
        values: Vec<String>,
    },
}

const SET_HELP: &str = "\
Settings: curvenet:basis, curvenet:deformer, curvenet:restPose, curvenet:samplesPerSpline, \
curvenet:order, curvenet:envelope, curvenet:surfaceTolerance, curvenet:profile:dropoffDistance, \
curvenet:wire:dropoffDistance, curvenet:wire:splineDropoffDistances, curvenet:wire:scale, \
curvenet:wire:splineScales, curvenet:wire:rotation, curvenet:wire:tension, \
curvenet:wire:crossingEffect, curvenet:wire:localInfluence (the schema documents each).

Examples:
  curvenet set shot.usda /Arm/ElbowNet curvenet:envelope=0.5 --layer rig.usda
  curvenet set shot.usda /Arm/ElbowNet curvenet:deformer=wire curvenet:wire:splineScales=[1,1,2,1]";

/// A library parser's refusal as the CLI's error (the message names the flag).
fn flag<T>(r: Result<T, String>) -> Result<T> {
    r.map_err(anyhow::Error::msg)
}

fn vec3(s: &str, name: &str) -> Result<Vec3> {
    flag(parse::vec3_text(s, &format!("--{name}")))
}

/// [`vec3`] in double precision (adjustment values are keyed as doubles where USD has them).
pub(crate) fn dvec3(s: &str, name: &str) -> Result<DVec3> {
    flag(parse::dvec3_text(s, &format!("--{name}")))
}

fn draw_options(o: &DrawOptions) -> Result<Options> {
    Ok(Options {
        snap: flag(parse::tolerance(o.tolerance, "--tolerance"))?,
        merge: o.merge,
        sizing: flag(parse::sizing(&o.sizing, "--sizing"))?,
    })
}

fn read_strokes(path: &Path) -> Result<Vec<(Vec3, Vec3)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let raw: Vec<[[f32; 3]; 2]> = serde_json::from_str(&text)
        .with_context(|| format!("{}: expected [[[x,y,z],[x,y,z]], ...]", path.display()))?;
    let what = format!("{} (--strokes)", path.display());
    raw.into_iter()
        .map(|[a, b]| flag(parse::vec3(a, &what).and_then(|a| Ok((a, parse::vec3(b, &what)?)))))
        .collect()
}

pub fn run(cmd: EditCommand) -> Result<ExitCode> {
    let common = match &cmd {
        EditCommand::Create { common, .. }
        | EditCommand::DeleteNet { common }
        | EditCommand::Draw { common, .. }
        | EditCommand::Split { common, .. }
        | EditCommand::DeleteSpline { common, .. }
        | EditCommand::Merge { common, .. }
        | EditCommand::Separate { common, .. }
        | EditCommand::Slide { common, .. }
        | EditCommand::Mirror { common, .. }
        | EditCommand::Bind { common, .. }
        | EditCommand::Unbind { common, .. }
        | EditCommand::Set { common, .. } => common,
    };
    // Arguments are read before the session opens, so a typo costs no stage read.
    let op = to_op(&cmd, common)?;
    let mut session = Session::open(&common.stage, common.layer.as_deref())?;
    let outcome = session.apply(&op)?;
    let layer = session.layer_path().to_path_buf();
    let out = Output {
        dry_run: common.dry_run,
        json: common.json,
    };
    finish(&mut session, &common.curvenet, &layer, out, &outcome)
}

/// The verb's arguments as the session's operation.
fn to_op(cmd: &EditCommand, common: &Common) -> Result<Op> {
    let curvenet = common.curvenet.clone();
    Ok(match cmd {
        EditCommand::DeleteNet { .. } => Op::Delete { curvenet },
        EditCommand::Create {
            mesh,
            basis,
            deformer,
            rest_pose,
            ..
        } => Op::Create {
            curvenet,
            mesh: mesh.clone(),
            basis: flag(parse::basis(basis))?,
            deformer: deformer.clone(),
            rest_pose: rest_pose.clone(),
        },
        EditCommand::Draw {
            from,
            to,
            strokes,
            options,
            ..
        } => {
            let strokes = match (from, to, strokes) {
                (Some(a), Some(b), None) => vec![(vec3(a, "from")?, vec3(b, "to")?)],
                (None, None, Some(file)) => read_strokes(file)?,
                _ => bail!("draw needs either --from and --to, or --strokes FILE"),
            };
            Op::Draw {
                curvenet,
                strokes,
                options: draw_options(options)?,
            }
        }
        EditCommand::Split {
            spline, at, near, ..
        } => Op::Split {
            curvenet,
            spline: *spline,
            at: match (at, near) {
                (None, None) => bail!("split needs --at T or --near X,Y,Z"),
                (at, near) => {
                    let near = near.as_deref().map(|p| vec3(p, "near")).transpose()?;
                    flag(parse::split_point(*at, near))?
                }
            },
        },
        EditCommand::DeleteSpline { spline, .. } => Op::DeleteSpline {
            curvenet,
            splines: spline.clone(),
        },
        EditCommand::Merge { knots, .. } => Op::Merge {
            curvenet,
            knots: knots.clone(),
        },
        EditCommand::Separate { knot, .. } => Op::Separate {
            curvenet,
            knot: *knot,
        },
        EditCommand::Slide { knot, by, .. } => Op::Slide {
            curvenet,
            knot: *knot,
            by: vec3(by, "by")?,
        },
        EditCommand::Mirror {
            splines,
            normal,
            point,
            ..
        } => Op::Mirror {
            curvenet,
            splines: splines.clone(),
            plane: flag(parse::mirror_plane(
                normal.as_deref().map(|n| vec3(n, "normal")).transpose()?,
                point.as_deref().map(|p| vec3(p, "point")).transpose()?,
            ))?,
        },
        EditCommand::Bind {
            knots,
            from_skin: true,
            ..
        } => Op::BindSkin {
            curvenet,
            knots: knots.clone(),
        },
        EditCommand::Bind { knots, joints, .. } => Op::Bind {
            curvenet,
            knots: knots.clone(),
            joints: joints
                .iter()
                .map(|j| flag(parse::joint_weight_text(j, "--joint")))
                .collect::<Result<_>>()?,
        },
        EditCommand::Unbind { knots, joints, .. } => Op::Unbind {
            curvenet,
            knots: knots.clone(),
            joints: joints.clone(),
        },
        EditCommand::Set { values, .. } => Op::Set {
            curvenet,
            values: values
                .iter()
                .map(|nv| flag(parse::setting_text(nv)))
                .collect::<Result<_>>()?,
        },
    })
}

/// How a verb reports: `--dry-run` and `--json`.
#[derive(Clone, Copy)]
pub(crate) struct Output {
    pub dry_run: bool,
    pub json: bool,
}

/// Saves (unless a dry run) and reports: the CLI's `--json` document, or a line. `layer` is the
/// layer the operation writes.
pub(crate) fn finish(
    session: &mut Session,
    curvenet: &str,
    layer: &Path,
    out: Output,
    outcome: &OpOutcome,
) -> Result<ExitCode> {
    for w in session.take_warnings() {
        eprintln!("curvenet: warning: {w}");
    }
    let mut result = outcome.to_json();
    let written = if out.dry_run {
        Vec::new()
    } else {
        session
            .save()?
            .iter()
            .map(|p| p.display().to_string())
            .collect()
    };
    // A stage file beside the layer (the asset's root is never rewritten): the one to open.
    let stage_file = (session.edit_stage() != session.stage_path())
        .then(|| session.edit_stage().display().to_string());
    if let Some(obj) = result.as_object_mut() {
        obj.insert("curvenet".into(), json!(curvenet));
        obj.insert("layer".into(), json!(layer.display().to_string()));
        obj.insert(
            "stage".into(),
            json!(session.edit_stage().display().to_string()),
        );
        obj.insert("dryRun".into(), json!(out.dry_run));
        obj.insert("written".into(), json!(written));
    }
    if out.json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else if out.dry_run {
        println!("dry run: nothing written; changes to {}:", layer.display());
        print!("{}", session.pending_diff()?);
        if let Some(file) = stage_file.as_ref().filter(|_| session.writes_new_stage()) {
            println!(
                "saving would also write {file}, sublayering the edits over {} (which is not rewritten)",
                session.stage_path().display()
            );
        }
    } else {
        let summary = match (&outcome.detail, outcome.counts) {
            (
                OpDetail::Adjusted {
                    prim, knot, time, ..
                },
                _,
            ) => {
                format!(" knot {knot}: keyed {prim} at time {time}")
            }
            (OpDetail::Set { values }, _) => {
                let set: Vec<String> = values
                    .iter()
                    .map(|(p, v)| {
                        let name = curvenet_usd::tokens::param_property(*p);
                        format!("{name} = {}", curvenet_usd::settings::to_json(v))
                    })
                    .collect();
                format!(": set {}", set.join(", "))
            }
            // The joints as bound: full paths, whatever part of them was typed.
            (OpDetail::Bound { knots, joints }, _) => {
                let knots: Vec<String> = knots.iter().map(u32::to_string).collect();
                let joints: Vec<String> = match joints.as_slice() {
                    [(j, _)] => vec![j.clone()],
                    many => many.iter().map(|(j, w)| format!("{j}={w}")).collect(),
                };
                let s = if knots.len() == 1 { "" } else { "s" };
                format!(
                    ": bound knot{s} {} to {}",
                    knots.join(","),
                    joints.join(", ")
                )
            }
            (_, Some(c)) => format!(
                ": {} splines, {} knots, {} control points",
                c.splines, c.knots, c.control_points
            ),
            (_, None) => String::new(),
        };
        println!("{curvenet}{summary}; wrote {}", written.join(", "));
        if let Some(file) = stage_file.filter(|_| !written.is_empty()) {
            println!(
                "open {file} to see {} with the edits (it is not rewritten)",
                session.stage_path().display()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
