"""Writing camera results: a multi-layer EXR (Table 4.2 outputs) and PNG previews with colour bars.

EXR layers (float32, FPA grid unless noted): ``signal_e`` [e-], ``photon_flux`` [photons/s],
``noise.<term>`` [e-] for the seven terms and ``noise.total``, ``snr``, ``frame`` [e-]
(noisy frame); the render-grid band irradiance goes to a second file
``<out>_irradiance.exr`` [W/m^2] because it has another size.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def write_exr(res, out: Path) -> list[Path]:
    import OpenEXR

    out = Path(out)
    ch = {"signal_e": res.signal_e, "photon_flux": res.photon_flux, "snr": res.snr, "frame": res.frame}
    ch.update({f"noise.{k}": v for k, v in res.noise.items()})
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
           **{f"mitsubaIR.{k}": (v if isinstance(v, str) else float(v)) for k, v in res.meta.items()
              if isinstance(v, (str, int, float, bool))}}
    hdr = {k: (str(v) if isinstance(v, bool) else v) for k, v in hdr.items()}
    written = []
    for path, chans in ((out, ch), (out.with_name(out.stem + "_irradiance.exr"), {"irradiance_W_m-2": res.irradiance_w_m2})):
        tmp = path.with_name(path.name + ".part.exr")
        try:
            OpenEXR.File(dict(hdr), {k: np.ascontiguousarray(v, np.float32) for k, v in chans.items()}).write(str(tmp))
            tmp.replace(path)
        finally:
            if tmp.exists():
                tmp.unlink()
        written.append(path)
    return written


def preview_png(images: dict, path: Path, title: str = "", log: bool = True) -> Path:
    """Side-by-side maps with colour bars (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    n = len(images)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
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
    fig.tight_layout()
    path = Path(path)
    tmp = path.with_name(path.stem + ".part.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    tmp.replace(path)
    return path


def named_pixels(res, image) -> dict:
    """FPA (row, col) of the hot spot (max signal), the body (target far from the spot) and the
    background (a corner), from the render's coverage."""
    S = res.signal_e
    hot = np.unravel_index(np.argmax(S), S.shape)
    A = image.extra.get("A")
    os_ = int(round(float(image.attrs.get("mitsubaIR.oversampling", 1))))
    nh, nw = S.shape
    Af = A[: nh * os_, : nw * os_].reshape(nh, os_, nw, os_).mean(axis=(1, 3)) if A is not None else np.ones_like(S)
    ys, xs = np.nonzero(Af > 0.999)
    if len(ys):
        d = (ys - hot[0]) ** 2 + (xs - hot[1]) ** 2
        body = (int(ys[np.argmax(d)]), int(xs[np.argmax(d)]))
    else:
        body = hot
    return {"hot spot": (int(hot[0]), int(hot[1])), "body": body, "background": (2, 2)}
