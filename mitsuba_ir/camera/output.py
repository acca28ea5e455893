"""PNG previews of camera results, with colour bars (the camera EXR itself: :mod:`mitsuba_ir.io.camera_exr`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output


def preview_png(images: dict, path: Path, title: str = "", log: bool = True) -> Path:
    """Side-by-side maps with colour bars (matplotlib, Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure  # not pyplot: no global state, 0.4 s less to import

    n = len(images)
    fig = Figure(figsize=(4.6 * n, 4.2))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, n, squeeze=False)
    for ax, (name, img) in zip(axes[0], images.items()):
        data = np.asarray(img, float)
        pos = data[data > 0]
        norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-4), vmax=pos.max()) if (log and pos.size) else None
        im = ax.imshow(np.where(data > 0, data, np.nan) if norm else data, cmap="inferno", norm=norm,
                       origin="upper", interpolation="nearest")
        ax.set_title(name)
        ax.set_xlabel("FPA column")
        ax.set_ylabel("FPA row")
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    if title:
        fig.suptitle(title)
    fig.subplots_adjust(left=0.06, right=0.96, bottom=0.12, top=0.84 if title else 0.9, wspace=0.35)  # fixed:
    # tight_layout measured every label and cost 0.45 s of a 1 s camera stage
    path = Path(path)
    with atomic_output(path, ".png") as tmp:
        fig.savefig(tmp, dpi=90)
    return path
