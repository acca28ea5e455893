"""Figures without pyplot: a matplotlib ``Figure`` on its own Agg canvas (no global state, no backend switch, no
``matplotlib.use``), written atomically as PNG."""
from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from mitsuba_ir.io.files import atomic_output


def subplots(*args, figsize=None, **kw):
    """(figure, axes) as ``pyplot.subplots(*args, figsize=..., **kw)`` gives them, on a private Agg canvas."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(*args, **kw)


def save_png(fig, path, dpi: int = 90) -> Path:
    """Write ``fig`` to ``path`` (PNG) atomically; returns the path."""
    path = Path(path)
    with atomic_output(path, ".png") as tmp:
        fig.savefig(tmp, dpi=dpi)
    return path
