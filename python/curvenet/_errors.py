"""The exceptions curvenet raises; the native module instantiates these."""

from __future__ import annotations


class Error(Exception):
    """Anything curvenet refuses. ``str(e)`` is the CLI's one line, ``file: prim.property: message``.

    ``file``, ``prim`` and ``property`` name the culprit where the library does (else ``None``).
    """

    def __init__(
        self,
        message: str,
        file: str | None = None,
        prim: str | None = None,
        property: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.prim = prim
        self.property = property


class FileError(Error):
    """The file itself: missing, unreadable, not USD, or bad layer metadata (``property`` names it)."""


class PrimError(Error):
    """A prim that does not read (a dangling relationship, a wrong type, ...)."""


class PropertyError(PrimError):
    """One property of a prim that does not read (``prim`` and ``property`` are set)."""


class DeformerError(PrimError):
    """A curvenet's deformer refused it (``prim`` is the curvenet; ``property`` its setting to blame)."""


class EditError(Error):
    """An editing session refused an operation; nothing changed. ``prim`` is the curvenet edited."""
