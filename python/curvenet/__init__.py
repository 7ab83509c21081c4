"""curvenet: character articulation through profile curves, for USD pipelines.

A thin layer over the Rust library the ``curvenet`` command is built on: each call here does
what the CLI verb of the same name does, and returns what its ``--json`` prints.

>>> import curvenet
>>> stage = curvenet.open("examples/arm/shot.usda")
>>> points = stage.evaluate(24.0)["/Arm/Mesh"]          # float32, shape (N, 3)
>>> report = curvenet.bake("examples/arm/shot.usda", "arm_baked.usdc")
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

from . import _native

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt
from ._errors import DeformerError, EditError, Error, FileError, PrimError, PropertyError

__all__ = [
    "Change",
    "DeformerError",
    "EditError",
    "EditSession",
    "Error",
    "FileError",
    "Finding",
    "PrimError",
    "PropertyError",
    "Stage",
    "bake",
    "check",
    "diff",
    "open",
]



def _path(p: str | os.PathLike[str]) -> str:
    return os.fspath(p)


class Stage:
    """A composed stage, read and bound once; :meth:`evaluate` at any time code.

    The lists are what ``curvenet info --json`` reports, as dicts with its keys.
    Not thread-safe: use a Stage only on the thread that opened it (openusd's stage is not
    ``Send``; the native object refuses other threads).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = _path(path)
        self._native = _native.Stage(self.path)
        self.info: dict[str, Any] = json.loads(self._native.info_json())
        #: The frames a bake without ``frames`` evaluates (startTimeCode..endTimeCode).
        self.frames: list[float] = self._native.default_frames()
        self.meshes: list[dict[str, Any]] = self.info["meshes"]
        self.skeletons: list[dict[str, Any]] = self.info["skeletons"]
        self.animations: list[dict[str, Any]] = self.info["animations"]
        self.curvenets: list[dict[str, Any]] = self.info["curvenets"]
        self.adjustments: list[dict[str, Any]] = self.info["adjustments"]
        #: Binding warnings (``file: prim: message``), each once.
        self.warnings: list[str] = self._native.warnings()

    def evaluate(self, time: float) -> dict[str, npt.NDArray[np.float32]]:
        """Deformed points at stage time ``time``: prim path → ``numpy.ndarray`` float32 (N, 3).

        Every deformed mesh, and the posed control points of every bound or adjusted curvenet,
        in the prim's local space, as ``curvenet bake`` writes them. Holds the GIL.
        """
        return self._native.evaluate(float(time))

    def __repr__(self) -> str:
        return f"curvenet.Stage({self.path!r})"


def open(path: str | os.PathLike[str]) -> Stage:  # noqa: A001 (curvenet.open, as the issue asks)
    """Open and bind a stage (.usda, .usdc, .usd, .usdz). Raises :class:`Error` subclasses."""
    return Stage(path)


def bake(
    stage_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    frames: tuple[float, float] | None = None,
    step: float = 1.0,
    chunk: int | None = None,
    chunk_index: int | None = None,
    stitch: bool = False,
    velocities: bool = False,
    accelerations: bool = False,
) -> dict[str, Any]:
    """``curvenet bake``: write ``out`` and return the ``--json`` report.

    ``frames`` is an inclusive (start, end), as ``--frames START:END`` (default: the stage's
    range). ``step`` is ``--step``: time codes between samples (0.25 for four motion-blur
    samples per time code). ``chunk``,
    ``chunk_index`` and ``stitch`` are ``--chunk``, ``--chunk-index`` and ``--stitch``;
    ``velocities`` and ``accelerations`` are ``--velocities`` and ``--accelerations``.
    Releases the GIL. Ctrl-C (any exception a signal handler raises) stops the bake between
    frames and is raised here, with nothing written; the output is written atomically.
    """
    if frames is not None:
        start, end = frames
        frames = (float(start), float(end))
    return json.loads(
        _native.bake(_path(stage_path), _path(out), frames, float(step), chunk, chunk_index, stitch,
                     bool(velocities), bool(accelerations))
    )


@dataclass(frozen=True)
class Finding:
    """One ``curvenet check`` finding; ``code`` is the CLI's (``knot-off-surface``, ...)."""

    file: str
    prim: str | None
    property: str | None
    code: str
    message: str

    def __str__(self) -> str:
        site = f": {self.prim}" if self.prim else ""
        if self.prim and self.property:
            site += f".{self.property}"
        return f"{self.file}{site}: {self.message} [{self.code}]"


def check(path: str | os.PathLike[str]) -> list[Finding]:
    """``curvenet check``: rig problems beyond the schema (empty when clean). Releases the GIL.

    Raises :class:`FileError` only when the file cannot be opened as a stage at all.
    """
    report = json.loads(_native.check(_path(path)))
    return [Finding(file=report["file"], **f) for f in report["findings"]]


@dataclass(frozen=True)
class Change:
    """One ``curvenet diff`` change; ``kind`` is the CLI's (``knot-moved``, ``binding``, ...)."""

    curvenet: str
    kind: str
    detail: str

    def __str__(self) -> str:
        return f"{self.curvenet}: {self.detail} [{self.kind}]"


def diff(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> list[Change]:
    """``curvenet diff a b``: what changed, in rigging terms (empty when the same rig)."""
    return [Change(**c) for c in json.loads(_native.diff(_path(a), _path(b)))]


def _vec3(p: Iterable[float], what: str) -> list[float]:
    v = [float(c) for c in p]
    if len(v) != 3:
        raise ValueError(f"{what}: expected three numbers X, Y, Z, got {len(v)}")
    return v


class EditSession:
    """An editing session: a composed stage read, one layer written (``curvenet <verb> --layer``).

    ``layer`` defaults to the stage's root layer; a new layer is created and sublayered into the
    root layer on :meth:`save`. ``anim_layer`` is where :meth:`adjust` keys animators'
    adjustments (``curvenet adjust --anim-layer``); without one, :meth:`adjust` is refused. Each
    method is the CLI verb of the same name with the same arguments (positions world space, as
    sequences or numpy arrays) and returns its result dict. A refused operation raises
    :class:`EditError` with the CLI's message and changes nothing. Nothing is written before
    :meth:`save`. Use on the thread that made it.
    """

    def __init__(
        self,
        stage: str | os.PathLike[str],
        layer: str | os.PathLike[str] | None = None,
        anim_layer: str | os.PathLike[str] | None = None,
    ) -> None:
        self._native = _native.EditSession(
            _path(stage),
            None if layer is None else _path(layer),
            None if anim_layer is None else _path(anim_layer),
        )

    def _apply(self, op: str, curvenet: str, **args: Any) -> dict[str, Any]:
        body = {"op": op, "curvenet": curvenet}
        body.update({k: v for k, v in args.items() if v is not None})
        return json.loads(self._native.apply(json.dumps(body)))

    def new_curvenet(self, mesh: str) -> dict[str, Any]:
        """What a new curvenet on ``mesh`` defaults to, as the editor's create panel proposes
        it: ``path`` (a free ``Curvenet<N>`` under the mesh's nearest SkelRoot, else under its
        parent), ``restPose`` (``preceding`` when the mesh is skinned, else ``projection``),
        ``parent``, ``skelRoot``, ``skeleton``."""
        return json.loads(self._native.new_curvenet(mesh))

    def find_joints(self, curvenet: str, query: str = "") -> tuple[list[str], str | None]:
        """The joints of ``curvenet``'s skeleton a search for ``query`` finds, best first, as
        full paths (the editor's joint search), and the one :meth:`bind` would take for it
        (``None`` when it would refuse it)."""
        return self._native.find_joints(curvenet, query)

    def create(
        self,
        curvenet: str,
        mesh: str,
        basis: str = "bezier",
        deformer: str | None = None,
        rest_pose: str | None = None,
    ) -> dict[str, Any]:
        """Start a new curvenet on ``mesh`` (``basis`` bezier | catmullRom, ``deformer``
        profile | wire, ``rest_pose`` projection | preceding)."""
        return self._apply(
            "create", curvenet, mesh=mesh, basis=basis, deformer=deformer, restPose=rest_pose
        )

    def draw(
        self,
        curvenet: str,
        strokes: Sequence[Sequence[Iterable[float]]],
        merge: bool = True,
        sizing: str | float = "local",
        tolerance: float | None = None,
    ) -> dict[str, Any]:
        """Draw splines between world-space stroke ends ``[(from, to), ...]`` (or an (N, 2, 3)
        array), snapped to the surface. ``sizing``: ``local``, ``thesis`` or a length."""
        ends = [[_vec3(a, "strokes"), _vec3(b, "strokes")] for a, b in strokes]
        options = {"merge": merge, "sizing": sizing, "tolerance": tolerance}
        return self._apply("draw", curvenet, strokes=ends, options=options)

    def split(
        self,
        curvenet: str,
        spline: int,
        at: float | None = None,
        near: Iterable[float] | None = None,
    ) -> dict[str, Any]:
        """Split ``spline`` at parameter ``at`` or at the curve point nearest ``near``."""
        return self._apply(
            "split",
            curvenet,
            spline=int(spline),
            at=None if at is None else float(at),
            near=None if near is None else _vec3(near, "near"),
        )

    def delete_spline(self, curvenet: str, splines: int | Sequence[int]) -> dict[str, Any]:
        """Delete splines; control points no other spline uses go with them."""
        which = [int(splines)] if isinstance(splines, int) else [int(s) for s in splines]
        return self._apply("delete-spline", curvenet, splines=which)

    def merge(self, curvenet: str, knots: Sequence[int]) -> dict[str, Any]:
        """Merge knots into one (their mean, on the surface)."""
        return self._apply("merge", curvenet, knots=[int(k) for k in knots])

    def separate(self, curvenet: str, knot: int) -> dict[str, Any]:
        """Separate a shared knot into one copy per spline."""
        return self._apply("separate", curvenet, knot=int(knot))

    def slide(self, curvenet: str, knot: int, by: Iterable[float]) -> dict[str, Any]:
        """Slide a knot along the surface by a world-space offset; its tangents come along."""
        return self._apply("slide", curvenet, knot=int(knot), by=_vec3(by, "by"))

    def mirror(
        self,
        curvenet: str,
        splines: Sequence[int] | None = None,
        normal: Iterable[float] | None = None,
        point: Iterable[float] | None = None,
    ) -> dict[str, Any]:
        """Mirror splines (default: all) across a plane (default: the character's left/right
        plane), binding the copies to the mirrored joints."""
        return self._apply(
            "mirror",
            curvenet,
            splines=None if splines is None else [int(s) for s in splines],
            normal=None if normal is None else _vec3(normal, "normal"),
            point=None if point is None else _vec3(point, "point"),
        )

    def bind(
        self,
        curvenet: str,
        knots: Sequence[int],
        joints: str | Sequence[str] | dict[str, float],
    ) -> dict[str, Any]:
        """Bind knots to joints: a joint, a list of joints (weight 1 each, as repeated
        ``--joint``), or ``{joint: weight}`` (``--joint joint=w``). A joint is its path, its own
        name or any unique end of its path (whole components), as ``--joint`` takes it; the
        result's ``joints`` are full paths. An ambiguous or unknown name raises
        :class:`EditError` naming the candidates."""
        if isinstance(joints, str):
            joints = [joints]
        pairs = joints.items() if isinstance(joints, dict) else ((j, 1.0) for j in joints)
        weights = [{"joint": j, "weight": float(w)} for j, w in pairs]
        return self._apply("bind", curvenet, knots=[int(k) for k in knots], joints=weights)

    def bind_from_skin(self, curvenet: str, knots: Sequence[int] | None = None) -> dict[str, Any]:
        """Bind knots (default: every knot) by the skin under them (``curvenet bind
        --from-skin``): each takes the mesh's joint weights at its surface point, so it moves
        with the skinned surface it sits on. The result maps each knot to the joints it took."""
        return self._apply(
            "bind-skin", curvenet, knots=None if knots is None else [int(k) for k in knots]
        )

    def unbind(
        self, curvenet: str, knots: Sequence[int], joints: Sequence[str] | None = None
    ) -> dict[str, Any]:
        """Remove joints (default: all) from knots' bindings."""
        return self._apply(
            "unbind",
            curvenet,
            knots=[int(k) for k in knots],
            joints=None if joints is None else list(joints),
        )

    def set(self, curvenet: str, values: Mapping[str, Any]) -> dict[str, Any]:  # noqa: A003 (the CLI verb)
        """``curvenet set``: author settings by their schema names, e.g.
        ``{"curvenet:envelope": 0.5, "curvenet:deformer": "wire"}``, each as the schema declares
        it and checked as a stage's reader checks it (a value it would refuse raises, naming the
        property, and nothing changes); a later value of one setting wins."""
        return self._apply("set", curvenet, values=dict(values))

    def delete(self, curvenet: str) -> dict[str, Any]:
        """Remove the curvenet's spec from the edit layer."""
        return self._apply("delete", curvenet)

    def adjust(
        self,
        curvenet: str,
        knot: int,
        time: float,
        translate: Iterable[float] | None = None,
        rotate: Iterable[float] | None = None,
        scale: Iterable[float] | None = None,
    ) -> dict[str, Any]:
        """Key the animator's adjustment of ``knot`` at ``time`` in the animation layer
        (``curvenet adjust``): each given op gets a sample there. Values are in the knot's own
        frame, as the evaluator applies them (its position on the deformed surface, turned with
        the joints that carry it); ``rotate`` is XYZ Euler degrees. The knot's
        ``CurvenetAdjustment`` is the one the stage has, else a new ``<Curvenet>Knot<K>Adjust``
        beside the curvenet. Non-finite numbers raise ``ValueError``."""
        values = {}
        for name, v in (("translate", translate), ("rotate", rotate), ("scale", scale)):
            if v is not None:
                values[name] = _vec3(v, name)
                if not all(math.isfinite(c) for c in values[name]):
                    raise ValueError(f"{name}: expected three finite numbers")
        if not math.isfinite(float(time)):
            raise ValueError(f"time {time}: expected a finite time code")
        return self._apply("adjust", curvenet, knot=int(knot), time=float(time), **values)

    def evaluate(self, time: float) -> dict[str, npt.NDArray[np.float32]]:
        """Deformed points at stage time ``time`` on the pending (unsaved) state: prim path →
        ``numpy.ndarray`` float32 (N, 3), as :meth:`Stage.evaluate` gives them for the stage
        :meth:`save` would leave (what ``curvenet bake`` of it writes). Between edits the
        evaluator is kept; after one, only the curvenets whose bind inputs changed re-bind.
        A curvenet that cannot bind raises :class:`DeformerError`; holds the GIL."""
        return self._native.evaluate(float(time))

    def pending_diff(self) -> str:
        """The edit layer's pending change as a text diff (what ``--dry-run`` prints)."""
        return self._native.pending_diff()

    def layer_text(self) -> str:
        """The edit layer's text as :meth:`save` would write it."""
        return self._native.layer_text()

    @property
    def layer(self) -> str:
        """The layer this session writes."""
        return os.fspath(self._native.layer_path())

    @property
    def anim_layer(self) -> str | None:
        """The animation layer :meth:`adjust` keys in, if the session has one."""
        p = self._native.anim_layer_path()
        return None if p is None else os.fspath(p)

    def anim_layer_text(self) -> str | None:
        """The animation layer's text as :meth:`save` would write it."""
        return self._native.anim_layer_text()

    def take_warnings(self) -> list[str]:
        """Warnings gathered so far (``file: prim: message``), each once."""
        return self._native.take_warnings()

    def save(self) -> list[str]:
        """Save atomically; returns the files written: the layer (with an animation layer,
        only if a rig operation was applied), the animation layer once something was keyed,
        and the root layer when a new layer was sublayered into it."""
        return [os.fspath(p) for p in self._native.save()]
