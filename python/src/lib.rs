//! `curvenet._native`: the Python module's native half, thin over the library crates.
//!
//! Each function converts Python values to the library's, calls it, and converts back; rich
//! results cross as JSON text (the CLI's `--json` documents, the editor's operation format) that
//! `curvenet/__init__.py` parses, so there is one serialisation of each and no second schema.
//!
//! The GIL: openusd's stage is not `Send`, so [`Stage`] and [`EditSession`] are `unsendable`
//! (PyO3 refuses their use from another thread) and run on the calling thread holding the GIL.
//! Calls that take only paths and open their own stage inside (`bake`, `check`, `diff`,
//! `cli_main`) release it for their whole run: nothing of openusd's crosses a thread.

use curvenet_eval::bake::{bake_with, ChunkPart, Chunking, Motion, Sampling};
use curvenet_eval::{BindCache, Deformed, EvalError, Evaluator, UsdError};
use curvenet_session::EditError;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ffi::OsString;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// A `curvenet.Error` subclass (defined in `curvenet/_errors.py`, so Python code can subclass and
/// document them) carrying the file, prim and property the library names.
fn error(
    py: Python<'_>,
    class: &str,
    message: String,
    file: Option<&Path>,
    prim: Option<&str>,
    property: Option<&str>,
) -> PyErr {
    let made = py.import("curvenet._errors").and_then(|m| {
        m.getattr(class)?.call1((
            message.clone(),
            file.map(|f| f.display().to_string()),
            prim,
            property,
        ))
    });
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// The file itself (missing, not USD, bad metadata), a prim, or one of its properties.
fn usd_error(py: Python<'_>, e: &UsdError) -> PyErr {
    let class = match (&e.prim, &e.property) {
        (None, _) => "FileError",
        (Some(_), None) => "PrimError",
        (Some(_), Some(_)) => "PropertyError",
    };
    error(
        py,
        class,
        e.to_string(),
        Some(&e.file),
        e.prim.as_deref(),
        e.property.as_deref(),
    )
}

fn eval_error(py: Python<'_>, e: &EvalError) -> PyErr {
    match e {
        EvalError::Usd(u) => usd_error(py, u),
        // Only a Python signal handler stops a bake here, and its own exception is raised.
        EvalError::Cancelled { file, .. } => {
            error(py, "Error", e.to_string(), Some(file), None, None)
        }
        EvalError::Deformer { file, prim, .. } => error(
            py,
            "DeformerError",
            e.to_string(),
            Some(file),
            Some(prim),
            e.property(),
        ),
    }
}

/// A session's own error: USD input, an authoring refusal on a curvenet, or another problem.
fn edit_error(py: Python<'_>, e: &EditError) -> PyErr {
    match e {
        EditError::Usd(u) => usd_error(py, u),
        EditError::Author { file, curvenet, .. } => error(
            py,
            "EditError",
            e.to_string(),
            Some(file),
            Some(curvenet),
            None,
        ),
        EditError::Other { file, .. } => {
            error(py, "EditError", e.to_string(), Some(file), None, None)
        }
    }
}

fn json_text(value: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A composed stage, opened and bound once for evaluation (`curvenet.open`).
#[pyclass(unsendable, module = "curvenet._native")]
struct Stage {
    path: PathBuf,
    evaluator: Evaluator,
    /// The Python-visible path of each prim `evaluate` returns, in the evaluator's order.
    prims: Vec<String>,
}

#[pymethods]
impl Stage {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Stage> {
        let evaluator = Evaluator::open(&path).map_err(|e| eval_error(py, &e))?;
        let prims = deformed_paths(&evaluator);
        Ok(Stage {
            path,
            evaluator,
            prims,
        })
    }

    /// `curvenet info --json` for this stage (the library's `SceneReport`), as JSON text.
    fn info_json(&self, py: Python<'_>) -> PyResult<String> {
        let report = curvenet_eval::report::SceneReport::new(
            &self.path,
            self.evaluator.reader_ref(),
            self.evaluator.scene(),
        )
        .map_err(|e| usd_error(py, &e))?;
        // Through a JSON value, as `info --json` prints it (single-precision numbers as the
        // doubles they are), so the two documents are equal.
        let value =
            serde_json::to_value(&report).map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_text(&value)
    }

    /// The frames a bake without `frames` evaluates.
    fn default_frames(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        self.evaluator
            .default_frames()
            .map_err(|e| usd_error(py, &e))
    }

    /// Warnings gathered while binding (each a `file: prim: message` line).
    fn warnings(&self) -> Vec<String> {
        self.evaluator.warnings().to_vec()
    }

    /// Prim path → float32 (N, 3) points in the prim's local space at stage time `time`.
    fn evaluate<'py>(&mut self, py: Python<'py>, time: f64) -> PyResult<Bound<'py, PyDict>> {
        // Holds the GIL: the evaluator owns a stage, which is not `Send`.
        evaluate_to_dict(py, &mut self.evaluator, &self.prims, time)
    }
}

/// The Python-visible path of each prim an evaluator's frames hold, in its order.
fn deformed_paths(evaluator: &Evaluator) -> Vec<String> {
    let scene = evaluator.scene();
    evaluator
        .deformed()
        .iter()
        .map(|d| match *d {
            Deformed::Mesh(m) => scene.meshes[m].path.clone(),
            Deformed::Curvenet(c) => scene.curvenets[c].path.clone(),
            Deformed::PointBased(i) => scene.point_based[i].path.clone(),
        })
        .collect()
}

/// Prim path → float32 (N, 3) points in the prim's local space at stage time `time`.
fn evaluate_to_dict<'py>(
    py: Python<'py>,
    evaluator: &mut Evaluator,
    prims: &[String],
    time: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let frame = evaluator.evaluate(time).map_err(|e| eval_error(py, &e))?;
    let out = PyDict::new(py);
    for ((_, points, _), path) in frame.prims.into_iter().zip(prims) {
        let n = points.len();
        // The evaluator's buffer becomes the array's: `Vec3` is three packed f32, so the
        // cast reinterprets the allocation and `from_vec` adopts it; no copy at all.
        let flat: Vec<f32> = bytemuck::allocation::try_cast_vec(points)
            .unwrap_or_else(|(_, v)| bytemuck::cast_slice(&v).to_vec());
        let array = PyArray1::from_vec(py, flat).reshape([n, 3])?;
        out.set_item(path, array)?;
    }
    Ok(out)
}

/// `curvenet bake`: returns the `--json` report as JSON text.
#[pyfunction]
#[pyo3(signature = (stage, out, frames=None, step=1.0, chunk=None, chunk_index=None, stitch=false,
    velocities=false, accelerations=false))]
#[allow(clippy::too_many_arguments)] // the CLI's flags, one for one
fn bake(
    py: Python<'_>,
    stage: PathBuf,
    out: PathBuf,
    frames: Option<(f64, f64)>,
    step: f64,
    chunk: Option<usize>,
    chunk_index: Option<usize>,
    stitch: bool,
    velocities: bool,
    accelerations: bool,
) -> PyResult<String> {
    let (a, b) = frames.unwrap_or((0.0, 1.0));
    if let Some(problem) = curvenet_model::sampling_problem(a, b, step) {
        let what = match frames {
            Some(_) => format!("frames ({a}, {b}), step {step}"),
            None => format!("step {step}"),
        };
        return Err(PyValueError::new_err(format!("{what}: {problem}")));
    }
    let sampling = Sampling {
        range: frames,
        step,
        motion: Motion {
            velocities,
            accelerations,
        },
    };
    let chunking = match (chunk, chunk_index, stitch) {
        (None, None, false) => None,
        (None, _, _) => {
            return Err(PyValueError::new_err(
                "chunk_index and stitch need chunk (frames per clip)",
            ))
        }
        (Some(_), Some(_), true) => {
            return Err(PyValueError::new_err(
                "chunk_index and stitch exclude each other",
            ))
        }
        (Some(size), k, stitch) => Some(Chunking {
            size,
            part: match (k, stitch) {
                (Some(k), _) => ChunkPart::One(k),
                (None, true) => ChunkPart::Stitch,
                (None, false) => ChunkPart::All,
            },
        }),
    };
    // Paths in, a report out: the bake opens its own stage on this thread, so the GIL can go.
    // After each frame it is taken back for a moment to run Python's signal handlers: Ctrl-C
    // (KeyboardInterrupt, or whatever a handler raises) stops the bake before it writes.
    let mut raised = None;
    let report = py.detach(|| {
        bake_with(
            &stage,
            &out,
            sampling,
            chunking,
            |_, _| match Python::attach(|py| py.check_signals()) {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    raised = Some(e);
                    ControlFlow::Break(())
                }
            },
        )
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let report = report.map_err(|e| eval_error(py, &e))?;
    json_text(&report)
}

/// `curvenet check --json` as JSON text.
#[pyfunction]
fn check(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    let report = py.detach(|| curvenet_check::check(&path));
    json_text(&report.map_err(|e| usd_error(py, &e))?)
}

/// `curvenet diff --json` as JSON text.
#[pyfunction]
fn diff(py: Python<'_>, old: PathBuf, new: PathBuf) -> PyResult<String> {
    let changes = py.detach(|| curvenet_diff::diff(&old, &new));
    json_text(&changes.map_err(|e| usd_error(py, &e))?)
}

/// The `curvenet` command line, in this process: `argv` as `sys.argv` (program name first).
#[pyfunction]
fn cli_main(py: Python<'_>, argv: Vec<OsString>) -> i32 {
    py.detach(|| curvenet_cli::run(argv))
}

/// An editing session on one layer (`curvenet_session::Session`): every operation goes through
/// `Session::apply`, as the CLI's verbs and the editor's do, so all three write the same bytes.
#[pyclass(unsendable, module = "curvenet._native")]
struct EditSession {
    session: curvenet_session::Session,
    /// The session's bound deformers, by what their bind reads: `evaluate` after an edit
    /// re-binds only the curvenets it changed.
    binds: BindCache,
    /// The evaluator of the pending layers it was opened on (`evaluate`), with its prims.
    pending: Option<PendingEval>,
}

/// An evaluator of a session's pending state, and the layer texts it was opened on.
struct PendingEval {
    layers: Vec<(PathBuf, String)>,
    evaluator: Evaluator,
    prims: Vec<String>,
}

#[pymethods]
impl EditSession {
    #[new]
    #[pyo3(signature = (stage, layer=None, anim_layer=None))]
    fn new(
        py: Python<'_>,
        stage: PathBuf,
        layer: Option<PathBuf>,
        anim_layer: Option<PathBuf>,
    ) -> PyResult<EditSession> {
        let mut session = curvenet_session::Session::open(&stage, layer.as_deref())
            .map_err(|e| edit_error(py, &e))?;
        if let Some(anim) = anim_layer {
            session = session
                .with_anim_layer(&anim)
                .map_err(|e| edit_error(py, &e))?;
        }
        Ok(EditSession {
            session,
            binds: BindCache::new(),
            pending: None,
        })
    }

    /// Applies one operation given in its JSON form (`{"op": "draw", "curvenet": ...}`, the
    /// editor page's: `curvenet_session::Op`, read through the library's parsers); returns the
    /// CLI's `--json` report of it as JSON text. Malformed arguments (a bad token, a non-finite
    /// position) raise `ValueError` before the session; a refused operation changes nothing.
    fn apply(&mut self, py: Python<'_>, op: &str) -> PyResult<String> {
        let op: curvenet_session::Op =
            serde_json::from_str(op).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let outcome = self.session.apply(&op).map_err(|e| edit_error(py, &e))?;
        json_text(&outcome.to_json())
    }

    /// Prim path → float32 (N, 3) points at stage time `time` on the pending (unsaved) state,
    /// as `Stage.evaluate` gives them for the stage saving would leave: the session's layers
    /// over the stage. The evaluator is kept for the next call while nothing is edited, and
    /// after an edit only the curvenets whose bind inputs changed are bound again.
    fn evaluate<'py>(&mut self, py: Python<'py>, time: f64) -> PyResult<Bound<'py, PyDict>> {
        if !time.is_finite() {
            return Err(PyValueError::new_err(format!(
                "time {time}: expected a finite time code"
            )));
        }
        let layers = self
            .session
            .pending_layers()
            .map_err(|e| edit_error(py, &e))?;
        let pending = match self.pending.take() {
            Some(p) if p.layers == layers => p,
            _ => {
                let evaluator =
                    Evaluator::open_cached(self.session.edit_stage(), &layers, &mut self.binds)
                        .map_err(|e| eval_error(py, &e))?;
                let prims = deformed_paths(&evaluator);
                PendingEval {
                    layers,
                    evaluator,
                    prims,
                }
            }
        };
        let p = self.pending.insert(pending);
        evaluate_to_dict(py, &mut p.evaluator, &p.prims, time)
    }

    /// The edit layer's pending change as a text diff (what `--dry-run` prints).
    fn pending_diff(&self, py: Python<'_>) -> PyResult<String> {
        self.session.pending_diff().map_err(|e| edit_error(py, &e))
    }

    /// The edit layer's text as it would be saved.
    fn layer_text(&self, py: Python<'_>) -> PyResult<String> {
        self.session.layer_text().map_err(|e| edit_error(py, &e))
    }

    /// Saves atomically; returns the files written.
    fn save(&mut self, py: Python<'_>) -> PyResult<Vec<PathBuf>> {
        match self.session.save() {
            Ok(written) => Ok(written),
            Err(e) => Err(edit_error(py, &e)),
        }
    }

    fn layer_path(&self) -> PathBuf {
        self.session.layer_path().to_path_buf()
    }

    /// The animation layer adjustments are keyed in, if the session has one.
    fn anim_layer_path(&self) -> Option<PathBuf> {
        self.session.anim_layer_path().map(Path::to_path_buf)
    }

    /// The animation layer's text as it would be saved (`None` without one).
    fn anim_layer_text(&self, py: Python<'_>) -> PyResult<Option<String>> {
        self.session
            .anim_layer_text()
            .map_err(|e| edit_error(py, &e))
    }

    fn take_warnings(&mut self) -> Vec<String> {
        self.session.take_warnings()
    }

    /// What a new curvenet on `mesh` defaults to (`Session::new_curvenet`), as JSON text:
    /// `path` (a free `Curvenet<N>` under the mesh's SkelRoot), `restPose`, `parent`,
    /// `skelRoot`, `skeleton`.
    fn new_curvenet(&self, py: Python<'_>, mesh: &str) -> PyResult<String> {
        let proposal = self
            .session
            .new_curvenet(mesh)
            .map_err(|e| edit_error(py, &e))?;
        json_text(&proposal.to_json())
    }

    /// The joints `curvenet` binds to that a search for `query` finds, best first (full paths;
    /// `Session::search_joints`), and the one binding `query` would take, or `None`.
    fn find_joints(
        &self,
        py: Python<'_>,
        curvenet: &str,
        query: &str,
    ) -> PyResult<(Vec<String>, Option<String>)> {
        let found = self
            .session
            .search_joints(curvenet, query)
            .map_err(|e| edit_error(py, &e))?;
        Ok((found.matches, found.resolved.ok()))
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Stage>()?;
    m.add_class::<EditSession>()?;
    m.add_function(wrap_pyfunction!(bake, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(diff, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    Ok(())
}
