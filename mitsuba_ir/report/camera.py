"""What ``mitsuba-ir camera`` and ``simulate`` write of a camera result: the camera EXR (with its irradiance side file)
or a CF netCDF, and the PNG preview."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.io.camera_exr import write_camera_exr
from mitsuba_ir.io.files import atomic_output
from mitsuba_ir.report.figures import save_png, subplots
from mitsuba_ir.report.preview import preview_png


def write_camera(res, out: Path, fmt: str = "exr", png: bool = True, title: str = "") -> list[Path]:
    """``res`` (a :class:`mitsuba_ir.camera.pipeline.CameraResult`) as ``out``: ``fmt`` ``exr`` (the camera EXR and
    ``<out>_irradiance.exr``) or ``nc`` (the netCDF of :meth:`CameraResult.to_xarray`, h5netcdf), and ``OUT.png``
    (signal, SNR, noisy frame) unless ``png`` is false. Returns the paths.

    Parameters
    ----------
    res : CameraResult
        The camera's result.
    out : Path
        The output.
    fmt : {"exr", "nc"}
        The format.
    png : bool
        Write the preview.
    title : str
        The preview's title.

    Returns
    -------
    list of Path
    """
    out = Path(out)
    if fmt == "exr":
        paths = write_camera_exr(res, out)
    else:
        with atomic_output(out, ".nc") as tmp:
            res.to_xarray().to_netcdf(tmp, engine="h5netcdf")
        paths = [out]
    if png:
        maps = {"signal [e-]": res.signal_e, "SNR": res.snr, "noisy frame [e-]": res.frame}
        if res.dn is not None:  # a real array: its raw codes, after the NUC, on the display
            maps = {"signal [e-]": res.signal_e, "raw frame [DN]": res.dn_raw,
                    ("after NUC [DN]" if res.nuc is not None else "frame [DN]"): res.dn,
                    "display (8-bit AGC)": res.display.astype(float)}
        paths.append(preview_png(maps, out.with_suffix(".png"), title))
    return paths



def motion_figure(results: dict, path: Path, window: int = 24, title: str = "") -> Path:
    """Frames of one scene through cameras whose line of sight moves differently, side by side round the hot spot
    (the still frame's brightest pixel), each on the still frame's signal scale.

    Parameters
    ----------
    results : dict of str to CameraResult
        The panels' titles and results (the first: the still camera).
    path : Path
        The PNG.
    window : int
        Half the window's side [FPA px].
    title : str
        The title.

    Returns
    -------
    Path
    """
    first = next(iter(results.values())).signal_e
    r, c = np.unravel_index(int(np.argmax(first)), first.shape)
    sl = (slice(max(r - window, 0), r + window), slice(max(c - window, 0), c + window))
    lo, hi = float(np.percentile(first[sl], 1)), float(first[sl].max())
    fig, axes = subplots(1, len(results), figsize=(3.6 * len(results), 3.8))
    for ax, (name, res) in zip(np.atleast_1d(axes), results.items()):
        im = ax.imshow(res.signal_e[sl], cmap="inferno", vmin=lo, vmax=hi, interpolation="nearest")
        ax.set_title(name, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=list(np.atleast_1d(axes)), fraction=0.02, label="signal [e-]")
    fig.suptitle(title)
    return save_png(fig, path)
