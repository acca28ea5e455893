"""Writing camera results: a multi-layer EXR (Table 4.2 outputs) and PNG previews with colour bars.

EXR layers (float32, FPA grid unless noted): ``signal_e`` [e-], ``photon_flux`` [photons/s],
``noise.<term>`` [e-] for the seven terms and ``noise.total``, ``snr``, ``frame`` [e-]
(noisy frame, clipped at the full well), ``saturated`` (1 where the mean charge reaches the full
well, else 0); the render-grid band irradiance goes to a second file
``<out>_irradiance.exr`` [W/m^2] because it has another size.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output, require_finite


def write_exr(res, out: Path) -> list[Path]:
    import OpenEXR

    out = Path(out)
    ch = {"signal_e": res.signal_e, "photon_flux": res.photon_flux, "snr": res.snr, "frame": res.frame}
    if res.saturated is not None:
        ch["saturated"] = res.saturated.astype(np.float32)  # 1 where the mean charge reaches the full well
    ch.update({f"noise.{k}": v for k, v in res.noise.items()})
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
           **{f"mitsubaIR.{k}": (v if isinstance(v, str) else float(v)) for k, v in res.meta.items()
              if isinstance(v, (str, int, float, bool))}}
    hdr = {k: (str(v) if isinstance(v, bool) else v) for k, v in hdr.items()}
    written = []
    for path, chans in ((out, ch), (irradiance_path(out), {"irradiance_W_m-2": res.irradiance_w_m2})):
        data = {k: np.ascontiguousarray(v, np.float32) for k, v in chans.items()}
        for k, v in data.items():
            require_finite(f"{path}: channel {k}", v)
        with atomic_output(path, ".exr") as tmp:
            OpenEXR.File(dict(hdr), data).write(str(tmp))
        written.append(path)
    return written


def irradiance_path(out: Path) -> Path:
    """The side output ``<out>_irradiance.exr`` of :func:`write_exr`."""
    out = Path(out)
    return out.with_name(out.stem + "_irradiance.exr")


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
