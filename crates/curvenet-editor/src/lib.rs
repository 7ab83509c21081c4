//! `curvenet edit`: a local web editor over one editing session.
//!
//! [`Server::start`] opens the session (through `curvenet-session`, the library the CLI's
//! authoring verbs call) and binds the loopback interface; [`Server::run`] serves the embedded
//! page and its JSON API on the calling thread. The server is single-threaded and owns the
//! session: openusd's stage is not `Send`, and one request at a time keeps edits ordered.
//!
//! API v1 (every call needs the `X-Curvenet-Token` header; errors are `{"error": "..."}`):
//!
//! | call | what |
//! |---|---|
//! | `GET /api/scene` | meshes (topology, rest points; left out with `?meshes=0`), curvenets (with this session's edits; `error`: the bind error blaming one), skeletons, frame range |
//! | `GET /api/frame?t=T` | points evaluated at `T` on the pending state (nothing saved), binary (layout in [`view`]), cached until the next edit; `&pose=skinning`: skinning alone, before the curvenets |
//! | `GET /api/profile-frames?t=T&curvenet=P` | the profile deformer's per-side frames at the samples of curvenet `P` at `T`, world space (404: it has no bound profile deformer) |
//! | `GET /api/merge-radii?curvenet=P` | `{knots, radii}`: per knot of `P`, the distance (in `P`'s local space) within which a drawn end reuses it, as `draw` decides |
//! | `GET /api/reach?curvenet=P&distance=D` | the region inside profile curvenet `P`'s reach on its mesh at rest, for `curvenet:profile:dropoffDistance` = `D` (`0` derived, `inf` no limit; left out: `P`'s own setting), as the deformer pins what is outside: `mesh`, `reach` (`derived`, `distance`, `unlimited`), `radius` (the largest part's, null without a limit), `count` of `points`, and `inside` as runs `[start, length, ...]` of vertex indices; 422 for a value a reader refuses or a curvenet without a profile deformer on a mesh |
//! | `GET /api/joints?curvenet=P&q=NAME` | the bind panel's search: `matches` (full joint paths of `P`'s skeleton that a search for `NAME` finds, best first; `count` in all), `resolved` (the joint binding `NAME` binds: a path, a joint's own name or a unique suffix of its path) or `error` (why binding it would be refused: unknown, or ambiguous with the candidates) |
//! | `GET /api/new-curvenet?mesh=M` | what the create panel proposes for a curvenet on `M`: `path` (a free `Curvenet<N>` under `M`'s nearest SkelRoot, else under its parent), `restPose` (`preceding` when `M` is skinned, else `projection`), `parent`, `skelRoot`, `skeleton` |
//! | `POST /api/op` | one operation ([`ops::Request`]: the session's `Op` in its JSON form), as the CLI verb of the same name; 422 with its one-line message when refused; the deformers then re-bind (a bind error is in the answer's `status`, and the edit stays). `adjust-drag` (the animator's gizmo: a world-space drag at a time) is converted into the `adjust` it keys, in the knot's frame on the pending state, and recorded as that |
//! | `POST /api/undo`, `POST /api/redo` | step through the history; undo returns to the byte-identical layer text |
//! | `GET /api/diff` | the pending edit as `curvenet diff` changes, and the layer's text diff |
//! | `GET /api/check` | `curvenet check` findings for the stage as saving would leave it |
//! | `GET /api/layer` | the edit layer's text as it would be saved |
//! | `POST /api/save` | atomic save; 409 if a file it writes changed on disk since it was read |
//! | `GET /api/status` | dirty, can undo/redo, history, `evalError`/`evalErrorPrim`: the evaluator's one-line error on the pending state |
//!
//! Nothing is written before `POST /api/save`.

mod assets;
mod editor;
pub mod ops;
mod server;
pub mod view;

pub use editor::{ApiError, Editor};
pub use server::{Server, MAX_BODY, TOKEN_HEADER};
use std::path::PathBuf;

/// What `curvenet edit` was asked to serve.
#[derive(Clone, Debug)]
pub struct Config {
    pub stage: PathBuf,
    /// The layer edits go to (default: the stage's root layer), as the CLI's `--layer`.
    pub layer: Option<PathBuf>,
    /// The layer animator adjustments are keyed in (`--anim-layer`); without one the animator
    /// mode is off and an adjust is refused.
    pub anim_layer: Option<PathBuf>,
    /// 0 picks a free port.
    pub port: u16,
}

#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The stage or layer could not be opened (the session's one-line message).
    #[error("{0}")]
    Open(String),
    #[error("cannot listen on {0}")]
    Bind(String),
}
