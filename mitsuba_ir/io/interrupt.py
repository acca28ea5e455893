"""Ctrl-C that cannot be lost.

A SIGINT may arrive while C++ code (Dr.Jit, Mitsuba, an HDF5 or EXR writer) runs; the
KeyboardInterrupt Python raises afterwards can be swallowed by such code.  The CLI's handler
(:func:`handler`) therefore also records the signal, and the points that make a result
permanent -- the rename of every output file (:func:`mitsuba_ir.io.files.atomic_output`) and the end
of each render launch -- call :func:`check`, which raises KeyboardInterrupt once for a recorded
signal.  So an interrupted command never leaves a file behind, whenever the signal came.
"""
from __future__ import annotations

_requested = False


def request() -> None:
    """Record a SIGINT (called from signal handlers)."""
    global _requested
    _requested = True


def handler(signum, frame) -> None:
    """SIGINT handler of the CLI: record the signal and raise KeyboardInterrupt."""
    request()
    raise KeyboardInterrupt


def check() -> None:
    """Raise KeyboardInterrupt if a SIGINT was recorded since the last check (and forget it)."""
    global _requested
    if _requested:
        _requested = False
        raise KeyboardInterrupt
