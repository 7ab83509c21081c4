//! `curvenet adjust`: key an animator's adjustment of one knot (a `CurvenetAdjustment`) in an
//! animation layer, through the session's `Op::Adjust` as the editor and Python do.

use super::edit::{dvec3, finish, Output};
use anyhow::Result;
use clap::Args;
use curvenet_session::{Op, Session};
use std::path::PathBuf;
use std::process::ExitCode;

pub const HELP: &str = "\
Values are in the knot's own frame, as the evaluator applies them: its position on the deformed \
surface, turned with the joints that carry it. Each given op gets a sample at --time; a later \
key at another time adds a sample. The knot's adjustment prim is the one the stage has, else a \
new <Curvenet>Knot<K>Adjust beside the curvenet. Only the animation layer is written (created, \
and sublayered into the stage's root layer, if new; a .usdz or binary crate root is never \
rewritten: the layer goes into a stage file beside it, <anim layer stem>.stage.usda, instead).

Examples:
  curvenet adjust examples/arm/shot.usda /Arm/ElbowNet --knot 13 --time 24 --translate 0,0.1,0 --anim-layer examples/arm/anim.usda
  curvenet adjust shot.usda /Arm/ElbowNet --knot 13 --time 30 --rotate 0,0,15 --anim-layer anim_shot.usda --json";

#[derive(Args)]
pub struct AdjustArgs {
    /// The composed stage the curvenet lives on.
    pub stage: PathBuf,
    /// The Curvenet prim, e.g. /Arm/ElbowNet.
    pub curvenet: String,
    /// The animation layer to key in.
    #[arg(long, required = true)]
    pub anim_layer: PathBuf,
    /// The knot: an index into the curvenet's points that is a knot (`curvenet info` lists them).
    #[arg(long)]
    pub knot: u32,
    /// The time code to key at.
    #[arg(long, allow_hyphen_values = true)]
    pub time: f64,
    /// Translation in the knot's frame.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub translate: Option<String>,
    /// Rotation of the knot's tangents: Euler degrees about X, then Y, then Z (rotateXYZ).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub rotate: Option<String>,
    /// Scale of the knot's tangents, in the knot's frame.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub scale: Option<String>,
    /// Print what would change and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Print a JSON report on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: AdjustArgs) -> Result<ExitCode> {
    let parse = |v: &Option<String>, flag| v.as_deref().map(|s| dvec3(s, flag)).transpose();
    let op = Op::Adjust {
        curvenet: args.curvenet.clone(),
        knot: args.knot,
        time: args.time,
        translate: parse(&args.translate, "translate")?,
        rotate: parse(&args.rotate, "rotate")?,
        scale: parse(&args.scale, "scale")?,
    };
    let mut session = Session::open(&args.stage, None)?.with_anim_layer(&args.anim_layer)?;
    let outcome = session.apply(&op)?;
    let out = Output {
        dry_run: args.dry_run,
        json: args.json,
    };
    let layer = session
        .anim_layer_path()
        .unwrap_or(&args.anim_layer)
        .to_path_buf();
    finish(&mut session, &args.curvenet, &layer, out, &outcome)
}
