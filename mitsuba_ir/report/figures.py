"""Figures without pyplot: a matplotlib ``Figure`` on its own Agg canvas (no global state, no backend switch, no
``matplotlib.use``), written atomically as PNG. matplotlib is imported when the first figure is made, not with
this module: a command that writes no figure (``camera --no-png``) does not pay its ~0.9 CPU s of import."""
from __future__ import annotations

from pathlib import Path

from mitsuba_ir.io.files import atomic_output


def subplots(*args, figsize=None, **kw):
    """(figure, axes) as ``pyplot.subplots(*args, figsize=..., **kw)`` gives them, on a private Agg canvas.

    Parameters
    ----------
    *args
        ``pyplot.subplots``' positional arguments (rows, columns).
    figsize : tuple of float, optional
        [inch].
    **kw
        Its keywords.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : Axes or array of Axes
    """
    fig = figure(figsize)
    return fig, fig.subplots(*args, **kw)


def figure(figsize=None):
    """An empty matplotlib ``Figure`` on a private Agg canvas (for a layout of one's own: ``fig.add_gridspec``).

    Parameters
    ----------
    figsize : tuple of float, optional
        [inch].

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: matplotlib only where a figure is made
    from matplotlib.figure import Figure  # lazy: matplotlib only where a figure is made

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig, path, dpi: int = 90) -> Path:
    """Write ``fig`` to ``path`` (PNG) atomically; returns the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : path-like
        The PNG.
    dpi : int
        Resolution [dots per inch].

    Returns
    -------
    Path
    """
    path = Path(path)
    with atomic_output(path, ".png") as tmp:
        fig.savefig(tmp, dpi=dpi)
    return path
