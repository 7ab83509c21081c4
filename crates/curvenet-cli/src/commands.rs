//! The subcommands. Each parses its arguments, calls the library, and prints a human summary or,
//! with `--json`, one JSON document on stdout for pipelines.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use curvenet_eval::bake::{bake_with, ChunkPart, Chunking, Motion, Sampling};
use curvenet_eval::EvalError;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

const EXAMPLES: &str = "\
Examples:
  curvenet bake examples/arm/shot.usda -o out/arm_baked.usdc
  curvenet bake shot.usda -o baked.usda --frames 1001:1100
  curvenet info ../shared/assets/CesiumMan.usdz --json
  curvenet value shot.usda /Arm/Anim.rotations --times 1,1.5,2 --json
  curvenet create shot.usda /Arm/Net --mesh /Arm/Mesh --layer rig_arms.usda
  curvenet draw shot.usda /Arm/Net --from 0.6,0.25,0 --to 1.5,0.25,0 --layer rig_arms.usda
  curvenet bind shot.usda /Arm/Net --knots 0,1 --joint shoulder/elbow --layer rig_arms.usda
  curvenet set shot.usda /Arm/Net curvenet:envelope=0.5 curvenet:deformer=wire --layer rig_arms.usda
  curvenet adjust shot.usda /Arm/Net --knot 1 --time 24 --translate 0,0.1,0 --anim-layer anim.usda
  curvenet edit examples/arm/shot.usda --layer examples/arm/rig.usda   (the browser editor)
  curvenet refine examples/arm/shot_skin.usda --level 2 --mesh /Arm/Mesh -o arm_l2.usdc   (opensubdiv build)

Exit codes: 0 success, 1 bad input or a failed operation, 2 bad command line.";

#[derive(Parser)]
#[command(name = "curvenet", version, about = "Curvenet articulation for USD: bake skinned and curvenet-deformed meshes, inspect rigs.", after_help = EXAMPLES)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a stage over a frame range and write a layer of time-sampled points over it.
    #[command(
        after_help = "The output sublayers the input by relative path and carries `over` specs with points and \
extent (and per-point normals) at every frame; the meshes' skinning is switched off in it so nothing deforms twice. \
Rigidly bound prims get their transform (xformOp:transform) instead, as UsdSkel.BakeSkinning writes them. \
Every time code of the range is sampled, whatever the stage's timeCodesPerSecond; --step 0.25 samples four times per \
time code for motion blur, or --velocities writes UsdGeom velocities beside one sample a frame (a renderer extrapolates \
the points from them). The file appears only when complete.\n\nExamples:\n  curvenet bake examples/arm/shot.usda -o \
out/arm_baked.usdc --frames 1:48\n  curvenet bake shot.usda -o shot_mb.usdc --frames 1001:1100 --step 0.25\n  \
curvenet bake shot.usda -o shot_v.usdc --frames 1001:1100 --velocities"
    )]
    Bake {
        /// The stage to bake (.usda, .usdc, .usd or .usdz).
        stage: PathBuf,
        /// The baked layer to write (.usda or .usdc).
        #[arg(short, long)]
        output: PathBuf,
        /// Inclusive frame range START:END (default: the stage's startTimeCode:endTimeCode).
        #[arg(long, value_name = "START:END")]
        frames: Option<String>,
        /// Time codes between samples (default 1: every time code of the range, whatever the
        /// stage's timeCodesPerSecond). 0.25 bakes four samples per time code, as renderers need
        /// for motion blur; with --chunk, N counts samples.
        #[arg(long, value_name = "S", default_value_t = 1.0)]
        step: f64,
        /// Also write `velocities` (units per second) on every baked point-based prim at every
        /// sample, from the points at the neighbouring samples, for renderers' motion blur from
        /// one sample a frame.
        #[arg(long)]
        velocities: bool,
        /// Also write `accelerations` (units per second squared); implies --velocities.
        #[arg(long)]
        accelerations: bool,
        /// Bake in value clips of N frames each (for render farms): NAME.chunkKKKK.EXT per chunk,
        /// NAME.manifest.usda, and the output itself stitching them with USD value clips.
        #[arg(long, value_name = "N")]
        chunk: Option<usize>,
        /// With --chunk: bake only chunk K (0-based) — one task of a job array.
        #[arg(long, value_name = "K", requires = "chunk", conflicts_with = "stitch")]
        chunk_index: Option<usize>,
        /// With --chunk: only write the stitching layer, once every chunk is baked.
        #[arg(long, requires = "chunk")]
        stitch: bool,
        /// Print a JSON report on stdout.
        #[arg(long)]
        json: bool,
    },
    /// List the meshes, skeletons, animations and curvenets of a stage, and its frame range.
    #[command(after_help = "Example:\n  curvenet info examples/arm/shot.usda --json")]
    Info {
        stage: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Print an attribute's composed time samples (in stage time) and its values at given times.
    #[command(
        after_help = "Example:\n  curvenet value examples/arm/shot.usda /Arm/Anim.rotations --times 1,2.5 --json"
    )]
    Value {
        stage: PathBuf,
        /// The attribute path, e.g. /Arm/Anim.rotations.
        attribute: String,
        /// Comma-separated stage times to evaluate (default: the authored sample times).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        times: Vec<f64>,
        #[arg(long)]
        json: bool,
    },
    /// Validate curvenet rigs beyond the schema: one finding per line; exit 1 when there are any.
    #[command(
        after_help = "Checks: unreadable prims (dangling relationships, indices out of range, unknown joints, bad types), curvenets without a surface, empty curvenets, zero-length splines, knots off the surface (curvenet:surfaceTolerance x the mesh diagonal, default 1e-3), partly bound curvenets, weights that do not sum to one, overlapping curvenets on one mesh.\n\nExit codes: 0 clean, 1 findings (or an unreadable stage).\n\n\
Example:\n  curvenet check shot.usda --json"
    )]
    Check {
        stage: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// What changed between two rig layers or stages: curvenets, splines, knots, bindings and
    /// settings. Exit 0 when they are the same rig, 1 when not.
    #[command(
        after_help = "Reordering or reformatting is no change.\n\nExamples:\n  curvenet diff rig_v1.usda rig_v2.usda\n  \
curvenet diff old/rig.usda new/rig.usda --json\n\nAs a git diff driver for rig layers:\n  \
git config diff.curvenet.command 'curvenet diff'\n  echo 'rig*.usda diff=curvenet' >> .gitattributes\n\
(git passes seven arguments: path old-file old-hex old-mode new-file new-hex new-mode; both forms work.)"
    )]
    Diff {
        /// OLD NEW, or git's seven external-diff arguments.
        #[arg(num_args = 2..=7, required = true)]
        files: Vec<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Refine meshes uniformly to a level (a denser cage of the same limit surface) and write a
    /// layer over the stage. Needs the `opensubdiv` build.
    #[command(after_help = refine::HELP)]
    Refine {
        /// The stage to refine (.usda, .usdc, .usd or .usdz).
        stage: PathBuf,
        /// Refinement level: each level splits every quad into 4 (an n-gon into n quads first).
        #[arg(long)]
        level: u32,
        /// The refined layer to write (.usda or .usdc); never the input.
        #[arg(short, long)]
        output: PathBuf,
        /// A Mesh prim to refine (repeatable; default: every mesh whose subdivisionScheme
        /// subdivides).
        #[arg(long = "mesh", value_name = "PRIM")]
        meshes: Vec<String>,
        /// Print a JSON report on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Serve the interactive editor for a stage in the browser (local, token-protected).
    #[command(name = "edit", after_help = serve::HELP)]
    Serve(serve::EditArgs),
    /// Key an animator's adjustment of a knot (translate, rotate, scale in the knot's frame) at
    /// a time, in an animation layer.
    #[command(after_help = adjust::HELP)]
    Adjust(adjust::AdjustArgs),
    #[command(flatten)]
    Edit(edit::EditCommand),
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Bake {
            stage,
            output,
            frames,
            step,
            velocities,
            accelerations,
            chunk,
            chunk_index,
            stitch,
            json,
        } => {
            let range = frames.as_deref().map(parse_frames).transpose()?;
            if let Some(problem) = curvenet_model::sampling_problem(0.0, 1.0, step)
                .or_else(|| range.and_then(|(a, b)| curvenet_model::sampling_problem(a, b, step)))
            {
                bail!("--step {step}: {problem}");
            }
            let motion = Motion {
                velocities,
                accelerations,
            };
            let sampling = Sampling {
                range,
                step,
                motion,
            };
            let chunking = chunk.map(|size| Chunking {
                size,
                part: match (chunk_index, stitch) {
                    (Some(k), _) => ChunkPart::One(k),
                    (None, true) => ChunkPart::Stitch,
                    (None, false) => ChunkPart::All,
                },
            });
            run_bake(stage, output, sampling, chunking, json)
        }
        Command::Info { stage, json } => crate::commands::info::run(&stage, json),
        Command::Value {
            stage,
            attribute,
            times,
            json,
        } => crate::commands::value::run(&stage, &attribute, &times, json),
        Command::Check { stage, json } => {
            let report = curvenet_check::check(&stage)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                for line in report.lines() {
                    println!("{line}");
                }
                if report.findings.is_empty() {
                    println!("{}: no problems found", stage.display());
                }
            }
            Ok(if report.findings.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Diff { files, json } => {
            let (old, new) = match files.as_slice() {
                [old, new] => (old.clone(), new.clone()),
                [_path, old, _, _, new, _, _] => (old.clone(), new.clone()),
                _ => bail!("diff takes OLD NEW, or git's seven external-diff arguments"),
            };
            let changes = curvenet_diff::diff(&old, &new)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&changes)?);
            } else {
                for c in &changes {
                    println!("{}: {} [{}]", c.curvenet, c.detail, c.kind);
                }
                if changes.is_empty() {
                    println!("no curvenet changes");
                }
            }
            Ok(if changes.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Refine {
            stage,
            level,
            output,
            meshes,
            json,
        } => refine::run(&stage, level, &output, &meshes, json),
        Command::Serve(args) => serve::run(args),
        Command::Adjust(args) => adjust::run(args),
        Command::Edit(cmd) => edit::run(cmd),
    }
}

fn parse_frames(s: &str) -> Result<(f64, f64)> {
    let (a, b) = s
        .split_once(':')
        .with_context(|| format!("--frames {s}: expected START:END"))?;
    let parse = |x: &str| {
        x.trim()
            .parse::<f64>()
            .with_context(|| format!("--frames {s}: '{x}' is not a number"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if !(a.is_finite() && b.is_finite()) || b < a {
        bail!("--frames {s}: END must be a number no smaller than START");
    }
    if let Some(problem) = curvenet_model::frame_range_problem(a, b) {
        bail!("--frames {s}: {problem}");
    }
    Ok((a, b))
}

/// Set by Ctrl-C from now on, so that a bake stops between frames and writes nothing half-done
/// instead of dying mid-write. Installed once per process (the Python package's `curvenet`
/// command runs the CLI in-process); if a host already handles SIGINT, its handler stays.
fn interrupted() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        let _ = ctrlc::set_handler(move || set.store(true, Ordering::Relaxed));
        flag
    })
    .clone()
}

fn run_bake(
    stage: PathBuf,
    output: PathBuf,
    sampling: Sampling,
    chunking: Option<Chunking>,
    json: bool,
) -> Result<ExitCode> {
    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} baking {pos}/{len} frames [{bar:40}] {elapsed_precise}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let stop = interrupted();
    let report = bake_with(&stage, &output, sampling, chunking, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        match stop.load(Ordering::Relaxed) {
            true => ControlFlow::Break(()),
            false => ControlFlow::Continue(()),
        }
    });
    bar.finish_and_clear();
    let report = match report {
        Err(e @ EvalError::Cancelled { .. }) => {
            eprintln!("curvenet: {e}");
            // 128 + SIGINT, as a shell reports a command Ctrl-C ended.
            return Ok(ExitCode::from(130));
        }
        r => r?,
    };
    for w in &report.warnings {
        eprintln!("curvenet: warning: {w}");
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for clip in &report.clips {
            println!("clip {clip}");
        }
        println!(
            "baked {} frames ({}..{}) of {} prim(s), {} points per frame, to {}",
            report.frames,
            report.first_frame,
            report.last_frame,
            report.prims.len(),
            report.points_per_frame,
            report.output
        );
    }
    Ok(ExitCode::SUCCESS)
}

mod adjust;
mod edit;
pub mod info;
mod refine;
mod serve;
mod value;
