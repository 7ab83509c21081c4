//! Baking: evaluate a stage over a frame range and write the result as a layer over it — in one
//! layer, or for render farms as one value clip per chunk of frames plus a layer that stitches
//! them (USD value clips), so each chunk can bake in its own process.

use crate::evaluator::{Deformed, Evaluator, Moved};
use crate::EvalError;
use curvenet_geom::Aabb;
use curvenet_usd::bake::{
    write_bake_as, write_clip_manifest, BakeLayer, BakeOutput, BakedPrim, BakedRoot,
};
use curvenet_usd::read::{BakedBounds, ModelPrims};
use curvenet_usd::{tokens, UsdError};
use glam::Vec3;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod motion;
pub use motion::Motion;
use motion::MotionPlan;

/// What a bake did, for the CLI's report.
#[derive(Clone, Debug, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct BakeReport {
    pub output: String,
    pub frames: usize,
    pub first_frame: f64,
    pub last_frame: f64,
    pub prims: Vec<String>,
    pub points_per_frame: usize,
    /// The clip layers written or stitched by a chunked bake.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub clips: Vec<String>,
    /// Wall-clock seconds per phase, for benchmarks and pipeline logs.
    pub seconds: BakeTimings,
    /// Things the user should know that did not stop the bake.
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BakeTimings {
    /// Opening the stage and binding the scene.
    pub open: f64,
    /// Evaluating every frame (reading poses, skinning, deforming).
    pub evaluate: f64,
    /// Building and writing the baked layer(s).
    pub write: f64,
}

/// The time codes a bake samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// First and last time code, inclusive; `None`: the stage's ([`Evaluator::default_frames`]).
    pub range: Option<(f64, f64)>,
    /// Time codes between samples: 1 samples every time code, whatever the stage's
    /// `timeCodesPerSecond`; 0.25 four times per time code (motion blur).
    pub step: f64,
    /// Velocities and accelerations written beside the points (see [`Motion`]).
    pub motion: Motion,
}

impl Default for Sampling {
    fn default() -> Sampling {
        Sampling {
            range: None,
            step: 1.0,
            motion: Motion::default(),
        }
    }
}

impl Sampling {
    /// Every time code of `start..=end`.
    pub fn frames(start: f64, end: f64) -> Sampling {
        Sampling {
            range: Some((start, end)),
            ..Sampling::default()
        }
    }
}

/// How a bake splits its frames into value clips (`--chunk`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunking {
    /// Frames per clip.
    pub size: usize,
    /// What this process does.
    pub part: ChunkPart,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkPart {
    /// Every chunk, then the stitching layer.
    All,
    /// Only chunk `k` (0-based): one job of a farm's job array.
    One(usize),
    /// Only the stitching layer and the clip manifest, once every chunk is baked.
    Stitch,
}

/// The clip layer of chunk `k` beside `out`: `name.chunk0003.usdc` for `name.usdc`.
pub fn clip_path(out: &Path, k: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "usdc".into());
    out.with_file_name(format!("{stem}.chunk{k:04}.{ext}"))
}

/// The clip manifest beside `out`: `name.manifest.usda`.
pub fn manifest_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}.manifest.usda"))
}

/// Bakes `frames` of `stage` into `out`; `progress` hears about each finished frame (done,
/// total) and stops the bake by answering [`ControlFlow::Break`]: the bake then ends with
/// [`EvalError::Cancelled`] before it writes the file it was evaluating frames for.
pub fn bake(
    stage: &Path,
    out: &Path,
    sampling: Sampling,
    progress: impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<BakeReport, EvalError> {
    bake_with(stage, out, sampling, None, progress)
}

/// Bakes, optionally in value-clip chunks (see [`Chunking`]). A cancelled chunked bake keeps the
/// chunks it finished (each a whole clip, which a later `ChunkPart::One` need not redo).
pub fn bake_with(
    stage: &Path,
    out: &Path,
    sampling: Sampling,
    chunking: Option<Chunking>,
    mut progress: impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<BakeReport, EvalError> {
    // Fail before the work, not after it: a long bake must not end on a missing directory.
    curvenet_usd::write::check_output(out)?;
    let clock = Instant::now();
    let mut job = Job::open(stage, sampling)?;
    let mut seconds = BakeTimings {
        open: clock.elapsed().as_secs_f64(),
        ..BakeTimings::default()
    };
    let all = job.frames.clone();
    let Some(chunking) = chunking else {
        let layer = job.evaluate(out, stage, &all, &mut progress, &mut seconds)?;
        let report = job.report(out, &layer, Vec::new(), seconds);
        let clock = Instant::now();
        write_bake_as(out, layer, BakeOutput::Single)?;
        return Ok(BakeReport {
            seconds: BakeTimings {
                write: clock.elapsed().as_secs_f64(),
                ..report.seconds
            },
            ..report
        });
    };
    if chunking.size == 0 {
        return Err(UsdError::file(out, "--chunk must be at least 1 frame").into());
    }
    let chunks: Vec<&[f64]> = all.chunks(chunking.size).collect();
    let clips: Vec<PathBuf> = (0..chunks.len()).map(|k| clip_path(out, k)).collect();
    let todo: Vec<usize> = match chunking.part {
        ChunkPart::All => (0..chunks.len()).collect(),
        ChunkPart::One(k) if k < chunks.len() => vec![k],
        ChunkPart::One(k) => {
            return Err(UsdError::file(
                out,
                format!(
                    "--chunk-index {k} is out of range: {} frames make {} chunks of {}",
                    all.len(),
                    chunks.len(),
                    chunking.size
                ),
            )
            .into())
        }
        ChunkPart::Stitch => Vec::new(),
    };
    let mut total = 0;
    let mut written = Vec::new();
    for &k in &todo {
        let layer = job.evaluate(
            &clips[k],
            stage,
            chunks[k],
            &mut |i, _| progress(total + i, all.len()),
            &mut seconds,
        )?;
        total += chunks[k].len();
        let clock = Instant::now();
        write_bake_as(&clips[k], layer, BakeOutput::Clip)?;
        seconds.write += clock.elapsed().as_secs_f64();
        written.push(clips[k].display().to_string());
    }
    if let ChunkPart::One(k) = chunking.part {
        let meta = job.layer(stage, chunks[k], Vec::new(), Vec::new());
        return Ok(job.report(&clips[k], &meta, written, seconds));
    }
    // Stitch: every clip must be there, or a renderer would read holes.
    if let Some(missing) = clips.iter().find(|c| !c.exists()) {
        return Err(UsdError::file(
            out,
            format!(
                "cannot stitch: chunk {} has not been baked",
                missing.display()
            ),
        )
        .into());
    }
    let clock = Instant::now();
    let meta = job.layer(stage, &all, Vec::new(), Vec::new());
    let manifest = manifest_path(out);
    write_clip_manifest(&manifest, &meta)?;
    // The clips and the manifest sit beside `out`, which names them as it names any layer.
    let names = |p: &Path| curvenet_usd::layer::sublayer_path(p, out);
    let entries: Vec<(f64, String)> = chunks
        .iter()
        .zip(&clips)
        .map(|(c, p)| Ok((c[0], names(p)?)))
        .collect::<Result<_, UsdError>>()?;
    let report = job.report(
        out,
        &meta,
        clips.iter().map(|c| c.display().to_string()).collect(),
        seconds,
    );
    write_bake_as(
        out,
        meta,
        BakeOutput::Stitch {
            clips: &entries,
            manifest: &names(&manifest)?,
        },
    )?;
    Ok(BakeReport {
        seconds: BakeTimings {
            write: report.seconds.write + clock.elapsed().as_secs_f64(),
            ..report.seconds
        },
        ..report
    })
}

/// The samples of `start..=end`, `step` apart, or why there are none.
fn sampled(stage: &Path, start: f64, end: f64, step: f64) -> Result<Vec<f64>, UsdError> {
    match curvenet_model::sampling_problem(start, end, step) {
        Some(problem) => Err(UsdError::file(stage, format!("cannot bake: {problem}"))),
        None => Ok(curvenet_model::samples_between(start, end, step)),
    }
}

/// One stage opened for baking.
struct Job {
    eval: Evaluator,
    frames: Vec<f64>,
    /// The prims baked as points: what the evaluator deforms, but for the meshes in `moved`.
    deformed: Vec<Deformed>,
    /// The prims baked as transforms.
    moved: Vec<Moved>,
    /// The SkelRoots above the baked prims, which the bake retypes and bounds afresh.
    roots: Vec<ModelPrims>,
    /// What is derived for motion blur, and how (see [`motion`]).
    motion: MotionPlan,
    /// Warnings of the bake's own, beside the evaluator's.
    warnings: Vec<String>,
}

impl Job {
    fn open(stage: &Path, sampling: Sampling) -> Result<Job, EvalError> {
        let eval = Evaluator::open(stage)?;
        if eval.scene().meshes.is_empty() {
            // With nothing to bake, what composition dropped is the likely reason: say it.
            let why = eval.reader_ref().composition_warnings().into_iter().next();
            let message = match why {
                Some(w) => format!("the stage has no mesh to bake ({w})"),
                None => "the stage has no mesh to bake".to_string(),
            };
            return Err(UsdError::file(stage, message).into());
        }
        eval.check_rate()?;
        let frames = match (sampling.range, sampling.step) {
            (Some((a, b)), step) => sampled(stage, a, b, step)?,
            (None, 1.0) => eval.default_frames()?,
            (None, step) => match eval.default_frames()?.as_slice() {
                [] => Vec::new(),
                [a, .., b] => sampled(stage, *a, *b, step)?,
                [a] => sampled(stage, *a, *a, step)?,
            },
        };
        if frames.is_empty() {
            return Err(UsdError::file(
                stage,
                "no frames to bake: the stage has no time range and no animation; pass --frames",
            )
            .into());
        }
        let moved = eval.moved();
        let deformed = eval
            .deformed()
            .into_iter()
            .filter(|d| !matches!(d, Deformed::Mesh(m) if moved.contains(&Moved::Mesh(*m))))
            .collect();
        let mut job = Job {
            motion: MotionPlan::new(&eval, sampling),
            eval,
            frames,
            deformed,
            moved,
            roots: Vec::new(),
            warnings: Vec::new(),
        };
        job.plan_motion(stage)?;
        let baked: Vec<String> = job.slots(0).into_iter().map(|p| p.path).collect();
        let reader = job.eval.reader();
        job.roots = reader
            .skel_roots_above(baked.iter().map(String::as_str))
            .iter()
            .map(|r| reader.model_prims(r))
            .collect::<Result<_, _>>()?;
        Ok(job)
    }

    /// The layer's description, with the samples given (none: only the description).
    fn layer(
        &mut self,
        stage: &Path,
        frames: &[f64],
        mut meshes: Vec<BakedPrim>,
        mut hints: Vec<Vec<Vec<Vec3>>>,
    ) -> BakeLayer {
        if meshes.is_empty() {
            meshes = self.slots(0);
        }
        hints.resize(self.roots.len(), Vec::new());
        let skel_roots = self
            .roots
            .iter()
            .zip(hints)
            .map(|(r, extents_hints)| BakedRoot {
                path: r.path().to_string(),
                extents_hints,
            })
            .collect();
        let reader = self.eval.reader();
        BakeLayer {
            source: stage.to_path_buf(),
            frames: frames.to_vec(),
            time_codes_per_second: reader.time_range().time_codes_per_second,
            frames_per_second: reader.time_range().frames_per_second,
            up_axis: reader.root_metadata_token(tokens::UP_AXIS),
            meters_per_unit: reader.root_metadata_double(tokens::METERS_PER_UNIT),
            default_prim: reader.default_prim(),
            skel_roots,
            meshes,
        }
    }

    /// One empty slot per baked prim: those baked as points, then those baked as transforms.
    fn slots(&self, capacity: usize) -> Vec<BakedPrim> {
        let scene = self.eval.scene();
        let moved = self.moved.iter().map(|m| {
            let (path, was_skinned) = match *m {
                Moved::Mesh(m) => (&scene.meshes[m].path, true),
                Moved::Rigid(r) => (&scene.rigid[r].path, true),
            };
            BakedPrim {
                path: path.clone(),
                transforms: Vec::with_capacity(capacity),
                was_skinned,
                ..BakedPrim::default()
            }
        });
        let points = self.deformed.iter().map(|d| match *d {
            Deformed::Mesh(m) => {
                let mesh = &scene.meshes[m];
                BakedPrim {
                    path: mesh.path.clone(),
                    points: Vec::with_capacity(capacity),
                    normals: mesh
                        .normals
                        .as_ref()
                        .map(|n| (n.name.clone(), Vec::with_capacity(capacity))),
                    // Blend shapes too are UsdSkel's: the baked points already hold them.
                    was_skinned: mesh.binding.is_some() || mesh.blend_shapes.is_some(),
                    ..BakedPrim::default()
                }
            }
            Deformed::Curvenet(c) => BakedPrim {
                path: scene.curvenets[c].path.clone(),
                points: Vec::with_capacity(capacity),
                was_skinned: scene.curvenets[c].binding.is_some(),
                ..BakedPrim::default()
            },
            Deformed::PointBased(i) => BakedPrim {
                path: scene.point_based[i].path.clone(),
                points: Vec::with_capacity(capacity),
                was_skinned: scene.point_based[i].binding.is_some(),
                ..BakedPrim::default()
            },
        });
        let points = points
            .enumerate()
            .map(|(i, p)| self.motion.series(p, i, capacity));
        points.chain(moved).collect()
    }

    /// Decides which point slots get velocities: all but those whose topology changes over
    /// time, which get a warning instead.
    fn plan_motion(&mut self, stage: &Path) -> Result<(), EvalError> {
        if !self.motion.motion.any() {
            return Ok(());
        }
        let paths: Vec<String> = self.slots(0).into_iter().map(|p| p.path).collect();
        for path in paths.iter().take(self.deformed.len()) {
            let varies = self.eval.reader_ref().topology_varies(path)?;
            if varies {
                self.warn(format!(
                    "{}: {path}: its topology changes over time, so no velocities are written \
                     for it (its points do not correspond from one sample to the next)",
                    stage.display()
                ));
            }
            self.motion.moving.push(!varies);
        }
        Ok(())
    }

    /// Records a warning once (each chunk of a bake may find the same).
    fn warn(&mut self, warning: String) {
        if !self.warnings.contains(&warning) {
            self.warnings.push(warning);
        }
    }

    /// The baked point slots' points at `time`, in slot order: a sample the differences read
    /// beyond the written ones.
    fn points_at(&mut self, time: f64) -> Result<Vec<Vec<Vec3>>, EvalError> {
        let frame = self.eval.evaluate(time)?;
        Ok(frame
            .prims
            .into_iter()
            .filter(|(d, _, _)| self.deformed.contains(d))
            .map(|(_, points, _)| points)
            .collect())
    }

    /// Evaluates `frames` for the file `out`, asking `progress` after each whether to go on.
    fn evaluate(
        &mut self,
        out: &Path,
        stage: &Path,
        frames: &[f64],
        progress: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
        seconds: &mut BakeTimings,
    ) -> Result<BakeLayer, EvalError> {
        let clock = Instant::now();
        let mut baked = self.slots(frames.len());
        let mut hints = vec![Vec::with_capacity(frames.len()); self.roots.len()];
        let (before, after) = self.motion.padding(frames);
        let before = before
            .into_iter()
            .map(|t| self.points_at(t))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, &t) in frames.iter().enumerate() {
            let frame = self.eval.evaluate(t)?;
            // The frame lists every deformed prim, rigid meshes included; the slots skip those.
            let points = frame
                .prims
                .into_iter()
                .filter(|(d, _, _)| self.deformed.contains(d));
            let (point_slots, transform_slots) = baked.split_at_mut(self.deformed.len());
            for (slot, (_, points, normals)) in point_slots.iter_mut().zip(points) {
                slot.extents.push(Aabb::from_points(&points));
                slot.points.push(points);
                if let (Some((_, out)), Some(n)) = (slot.normals.as_mut(), normals) {
                    out.push(n);
                }
            }
            for (slot, (_, xf)) in transform_slots.iter_mut().zip(frame.transforms) {
                slot.transforms.push(xf);
            }
            self.extents_hints(&baked, t, &mut hints)?;
            if progress(i + 1, frames.len()).is_break() {
                return Err(EvalError::Cancelled {
                    file: out.to_path_buf(),
                    done: i + 1,
                    total: frames.len(),
                });
            }
        }
        let after = after
            .into_iter()
            .map(|t| self.points_at(t))
            .collect::<Result<Vec<_>, _>>()?;
        let (points, _) = baked.split_at_mut(self.deformed.len());
        for warning in self.motion.derive(stage, points, &before, &after) {
            self.warn(warning);
        }
        seconds.evaluate += clock.elapsed().as_secs_f64();
        Ok(self.layer(stage, frames, baked, hints))
    }

    /// Appends each SkelRoot's `extentsHint` at `time` over the frame just baked (the last
    /// sample of each slot) to `hints`.
    fn extents_hints(
        &mut self,
        baked: &[BakedPrim],
        time: f64,
        hints: &mut [Vec<Vec<Vec3>>],
    ) -> Result<(), EvalError> {
        if self.roots.is_empty() {
            return Ok(());
        }
        let mut bounds = BakedBounds::default();
        for slot in baked {
            if let Some(extent) = slot.extents.last() {
                bounds.extents.insert(slot.path.clone(), *extent);
            }
            if let Some(xf) = slot.transforms.last() {
                bounds.transforms.insert(slot.path.clone(), *xf);
            }
        }
        bounds.extents.extend(self.eval.skeleton_bounds(time));
        for (root, out) in self.roots.iter().zip(hints) {
            out.push(self.eval.reader().extents_hint(root, time, &bounds)?);
        }
        Ok(())
    }

    fn points_per_frame(&self) -> usize {
        let scene = self.eval.scene();
        self.deformed
            .iter()
            .map(|d| match *d {
                Deformed::Mesh(m) => scene.meshes[m].mesh.points.len(),
                Deformed::Curvenet(c) => scene.curvenets[c].curvenet.points.len(),
                Deformed::PointBased(i) => scene.point_based[i].points.len(),
            })
            .sum()
    }

    fn report(
        &self,
        out: &Path,
        layer: &BakeLayer,
        clips: Vec<String>,
        seconds: BakeTimings,
    ) -> BakeReport {
        BakeReport {
            output: out.display().to_string(),
            frames: layer.frames.len(),
            first_frame: layer.frames.first().copied().unwrap_or(0.0),
            last_frame: layer.frames.last().copied().unwrap_or(0.0),
            prims: layer.meshes.iter().map(|m| m.path.clone()).collect(),
            points_per_frame: self.points_per_frame(),
            clips,
            seconds,
            warnings: self
                .eval
                .warnings()
                .iter()
                .chain(&self.warnings)
                .cloned()
                .collect(),
        }
    }
}
