"""What ``mitsuba-ir sequence`` writes: the cube as CF netCDF, the summary and check tables as CSV, an animated
GIF and an MP4 per band (the noisy frames through the display's AGC on one scale for the sequence; the GIF with a
colour bar in the frames' unit and the time stamp) and the peak temperature and hot-spot SNR against time."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis.sequence_geometry import FRAME_COORDS
from mitsuba_ir.camera.display import display_scale
from mitsuba_ir.config.scenario import BAND_DETECTOR
from mitsuba_ir.io.camera_exr import write_window_exr
from mitsuba_ir.io.files import atomic_output, write_csv
from mitsuba_ir.io.header import CameraHeader
from mitsuba_ir.io.optional import require
from mitsuba_ir.io.outputs import replace_folder
from mitsuba_ir.io.provenance import cf_attributes
from mitsuba_ir.physics.heating import MATERIALS
from mitsuba_ir.report.figures import save_png, subplots
from mitsuba_ir.report.preview import CUBEHELIX, cubehelix
from mitsuba_ir.report.video import write_mp4


def write_all(res, spec, out) -> list[Path]:
    """Every file of a sequence (a :class:`mitsuba_ir.analysis.sequence.SequenceResult`) into ``out``:
    sequence.nc, summary.csv, checks.csv, estimates.csv (with retrievals), frames/ (``spec.frame_exrs``),
    frames_<band>.gif and T_peak.png. Returns the paths written.

    Parameters
    ----------
    res : SequenceResult
        The sequence.
    spec : SequenceSpec
        Its spec.
    out : path-like
        The folder.

    Returns
    -------
    list of Path
    """
    times, peak_k, frames, bands = res.times_s, res.peak_temperature_k, res.frames, res.bands
    checks, estimates = res.checks, res.estimates
    out = Path(out)
    files = [write_netcdf(out / "sequence.nc", spec, res),
             _table(out / "summary.csv", *_summary(times, peak_k, frames, res.thesis)),
             _table(out / "checks.csv", list(checks[0]) if checks else ["frame"], [list(c.values()) for c in checks])]
    if estimates and estimates.frames:
        files.append(_table(out / "estimates.csv", *_estimate_rows(peak_k, estimates)))
    if getattr(spec, "frame_exrs", False):
        files.append(write_frame_exrs(out / "frames", spec, times, frames, bands, res))
    for band, f in frames.items():
        files.append(write_gif(out / f"frames_{band}.gif", f.frame, times, f"{band.upper()} camera frames [e-]",
                               spec.agc))
        files.append(write_mp4(out / f"frames_{band}.mp4", f.frame, mode=spec.agc))
    files.append(figure(out / "T_peak.png", res))
    return files


#: a registered retrieval's fitted line-of-sight offset [FPA px] (mitsuba_ir.analysis.sequence_estimates)
_LOS_KEYS = ("los_row_fpa_px", "los_col_fpa_px")


def _estimate_rows(peak_k, est):
    """estimates.csv: one row per estimated frame: the truth and each method's peak, 1-sigma, error / sigma, eps."""
    cols = ["frame", "time_s", "peak_temperature_k"]
    for m in est.methods:
        cols += [f"{m}_peak_k", f"{m}_peak_sigma_k", f"{m}_error_over_sigma", f"{m}_emissivity",
                 f"{m}_emissivity_sigma"]
        cols += ["inverse_smoothness_k"] if m == "inverse" else ["parametric_chi2_per_dof"]
        if m == "inverse" and "resolution_deficit_k" in est.method(m):
            cols += ["inverse_resolution_deficit_k"]
        cols += [f"{m}_{k}" for k in _LOS_KEYS if k in est.method(m)]
    rows = []
    for j, i in enumerate(est.frames):
        row = [int(i), float(est.time_s[j]), float(peak_k[i])]
        for m in est.methods:
            e = est.method(m)
            pk, sg = float(e["peak_temperature_k"][j]), float(e["peak_sigma_k"][j])
            row += [pk, sg, (pk - float(peak_k[i])) / sg if sg > 0 else "", float(e["emissivity"][j]),
                    float(e["emissivity_sigma"][j])]
            row += [float(e["smoothness_k"][j])] if m == "inverse" else [float(e["chi2_per_dof"][j])]
            if m == "inverse" and "resolution_deficit_k" in e:
                row += [float(e["resolution_deficit_k"][j])]
            row += [float(e[k][j]) for k in _LOS_KEYS if k in e]
        rows.append(row)
    return cols, rows


def _hot(f):
    """(row, col) of the brightest window pixel in the last frame's signal."""
    return np.unravel_index(np.argmax(f.signal[-1]), f.signal[-1].shape)


def _summary(times, peak_k, frames, th):
    cols = ["time_s", "peak_temperature_k"]
    for band in frames:
        cols += [f"{band}_hot_signal_e", f"{band}_hot_snr"]
    if th is not None:
        cols += ["thesis_t_eff_k", "thesis_eps"]
    rows = []
    for i, t in enumerate(times):
        row = [float(t), float(peak_k[i])]
        for f in frames.values():
            h = _hot(f)
            row += [float(f.signal[i][h]), float(f.signal[i][h] / f.noise[i][h])]
        if th is not None:
            row += [float(th.t_eff_k[i]), float(th.eps[i])]
        rows.append(row)
    return cols, rows


def write_frame_exrs(folder: Path, spec, times, frames: dict, bands: dict, res=None) -> Path:
    """``folder/<band>_<frame:04d>.exr`` for every frame: the camera EXR's channels on the sequence's FPA window
    (``signal_e``, ``frame`` [e-], ``noise.total`` [e-], ``snr``, ``saturated``) and its header (band, detector,
    integration time [s], the frame's time [s], the window's first FPA row and column, 0-based). Returns the folder.

    Parameters
    ----------
    folder : Path
        The frames' folder.
    spec : SequenceSpec
        The spec.
    times : ndarray
        The frames' times [s].
    frames : dict of str to ndarray
        Per band, the frames (n, h, w) [e-].
    bands : dict
        Per band, its :class:`~mitsuba_ir.analysis.sequence.BandFrames`.
    res : SequenceResult, optional
        A moving sequence's: each frame's engagement (range, elevation, aspect) and geometry block in its header.

    Returns
    -------
    Path
        ``folder``.
    """
    geo = {}
    if res is not None and res.geometry is not None:
        g = res.geometry
        geo = {i: {"range_m": float(g.range_m[i]), "elevation_deg": float(g.elevation_deg[i]),
                   "aspect_deg": float(g.aspect_deg[i]), "geometry_block": int(res.blocks.block[i])}
               for i in range(len(times))}

    def write(tmp):  # the frames as one set: an earlier run's frames (more of them, another band) do not stay
        _write_frames(tmp, spec, times, frames, bands, BAND_DETECTOR, write_window_exr, geo)

    return replace_folder(Path(folder), write)


def _write_frames(folder, spec, times, frames, bands, BAND_DETECTOR, write_window_exr, geo=None) -> None:
    for band, f in frames.items():
        r0, _, c0, _ = bands[band].op.window
        for i, t in enumerate(times):
            ch = {"signal_e": f.signal[i], "frame": f.frame[i], "noise.total": f.noise[i],
                  "snr": f.signal[i] / f.noise[i], "saturated": f.saturated[i].astype(np.float32)}
            hdr = CameraHeader(band=band, detector=BAND_DETECTOR[band], integration_time_s=float(spec.integration_time_s),
                               time_s=float(t), frame_index=i, window_row0=int(r0), window_col0=int(c0),
                               units="signal_e, frame, noise.total: electrons per FPA pixel; snr, saturated: 1",
                               **(geo or {}).get(i, {}))
            write_window_exr(folder / f"{band}_{i:04d}.exr", ch, hdr)


def _table(path: Path, cols, rows) -> Path:
    """A sequence table (floats to 9 significant digits, a non-finite value an empty cell, CRLF rows as the csv
    module writes them)."""
    return write_csv(path, cols, rows, float_format="{:.9g}", non_finite="blank", line_end="\r\n")


def write_netcdf(path: Path, spec, res) -> Path:
    """``sequence.nc`` (CF-1.10) of a :class:`mitsuba_ir.analysis.sequence.SequenceResult`: the peak temperature
    against time, each band's window cube (signal, noisy frame, SNR, saturation), the thesis' estimator, the
    line-of-sight shifts and the per-frame retrievals.

    Parameters
    ----------
    path : Path
        ``sequence.nc``.
    spec : SequenceSpec
        The spec.
    res : SequenceResult
        The sequence.

    Returns
    -------
    Path
    """
    times, peak_k, frames, bands = res.times_s, res.peak_temperature_k, res.frames, res.bands
    estimates, los_shift_px = res.estimates, res.los_shift_px

    from mitsuba_ir.io.files import write_netcdf  # lazy: loads NumPy only where it is used

    xr = require("xarray", "a sequence as netCDF")
    data = {"peak_temperature_k": ("time", np.asarray(peak_k, float), {"units": "K", "long_name": "peak skin temperature"})}

    solidus = MATERIALS[spec.material].solidus_k
    data["above_solidus"] = ("time", (np.asarray(peak_k, float) > solidus).astype(np.int8),
                             {"units": "1", "long_name": "peak skin temperature above the material's solidus (the "
                              "heating model, with no phase change, is not valid there)",
                              "flag_values": np.int8([0, 1]), "flag_meanings": "solid above_solidus",
                              "solidus_k": float(solidus)})
    coords = {"time": ("time", np.asarray(times, float), {"units": "s", "long_name": "time since the laser came on",
                                                          "axis": "T", "standard_name": "time"})}
    # the engagement's geometry per frame (still: the scenario's at every frame), coordinates on time
    for name, v in res.frame_geometry.items():
        units, long_name = FRAME_COORDS[name]
        coords[name] = ("time", v, {"units": units, "long_name": long_name})
    if res.blocks is not None:
        data["geometry_block"] = ("time", np.asarray(res.blocks.block, np.int32),
                                  {"units": "1", "long_name": "the geometry block whose render made the frame",
                                   "reference_frames": np.asarray(res.blocks.reference, np.int32)})
    th = res.thesis
    if th is not None:
        data["thesis_t_eff_k"] = ("time", th.t_eff_k, {"units": "K", "long_name": "the thesis' two-band estimate "
                                  f"(eq. 4.4, case 3) at FPA pixel ({th.row}, {th.col}), 0-based"})
    for band, f in frames.items():
        r0, r1, c0, c1 = bands[band].op.window
        rows, cols = f"row_{band}", f"col_{band}"
        coords[rows] = (rows, np.arange(r0, r1), {"long_name": f"FPA row of the {band} window (0-based)", "units": "1"})
        coords[cols] = (cols, np.arange(c0, c1), {"long_name": f"FPA column of the {band} window (0-based)",
                                                  "units": "1"})
        dims = ("time", rows, cols)
        data[f"signal_{band}"] = (dims, f.signal, {"units": "count", "long_name": f"{band} mean photo-electrons"})
        data[f"frame_{band}"] = (dims, f.frame, {"units": "count", "long_name": f"{band} noisy frame, electrons "
                                                    "(independent seeded noise per frame)"})
        data[f"snr_{band}"] = (dims, f.signal / f.noise, {"units": "1", "long_name": f"{band} signal-to-noise ratio"})
        data[f"saturated_{band}"] = (dims, f.saturated.astype(np.int8),
                                     {"units": "1", "long_name": f"{band}: the mean charge reaches the full well"})
    if los_shift_px is not None:  # the line of sight's offset per frame, in FPA pixels
        os_ = float(next(iter(bands.values())).img.header.oversampling)
        for j, ax in enumerate(("row", "col")):
            data[f"los_offset_{ax}_px"] = ("time", np.asarray(los_shift_px, float)[:, j] / os_,
                                           {"units": "1", "long_name": f"line-of-sight jitter: the image's offset "
                                            f"along FPA {ax}s [FPA pixels]"})
    if estimates and estimates.frames:  # per-frame retrievals on their own time axis (the estimated frames)
        coords["estimate_time"] = ("estimate_time", np.asarray(estimates.time_s, float),
                                   {"units": "s", "long_name": "times of the frames with per-frame retrievals"})
        data.update(_estimate_variables(estimates))
    ds = xr.Dataset(data, coords=coords, attrs=cf_attributes("mitsuba-ir sequence: a laser-heated target over time"))
    ds.attrs.update({f"spec_{k}": (v if isinstance(v, (int, float, str)) and not isinstance(v, bool) else str(v))
                     for k, v in dataclasses.asdict(spec).items() if v is not None})
    return write_netcdf(ds, path, "a sequence as netCDF")


#: the per-frame retrievals' variables of sequence.nc: (key of the estimates, variable suffix, units, long name)
_ESTIMATE_VARIABLES = (
    ("peak_temperature_k", "peak_temperature_k", "K", "{m} retrieval's peak temperature"),
    ("peak_sigma_k", "peak_temperature_sigma_k", "K", "{m} retrieval's 1-sigma"),
    ("emissivity", "emissivity", "1", "{m} retrieval's emissivity"),
    ("resolution_deficit_k", "resolution_deficit_k", "K", "bound on how far the {m} method's hottest texel lies below "
     "the point peak, for the spot the parametric fit found (texel_deficit)"),
    ("los_row_fpa_px", "los_offset_row_px", "1", "{m} retrieval's fitted line-of-sight offset along FPA rows "
     "[FPA pixels] (registered)"),
    ("los_col_fpa_px", "los_offset_col_px", "1", "{m} retrieval's fitted line-of-sight offset along FPA columns "
     "[FPA pixels] (registered)"),
)


def _estimate_variables(estimates) -> dict:
    """sequence.nc's variables of the per-frame retrievals, on the estimate_time axis (those the methods have)."""
    return {f"{m}_{suffix}": ("estimate_time", np.asarray(estimates.method(m)[key], float),
                              {"units": units, "long_name": name.format(m=m)})
            for m in estimates.methods for key, suffix, units, name in _ESTIMATE_VARIABLES if key in estimates.method(m)}


def write_gif(path: Path, cube, times, title: str, mode: str = "linear", scale: int = 6, ms: int = 80) -> Path:
    """An animated GIF of ``cube`` (n, h, w) through the display's AGC on one scale for the whole sequence
    (:func:`~mitsuba_ir.camera.display.display_scale`, as the MP4), a monotone colour map (cubehelix: its brightness
    rises with the display count), ``scale`` x nearest-neighbour, a colour bar whose ticks read the frames' values
    (the AGC's inverse) and ``t = ... s`` on every frame.

    Parameters
    ----------
    path : Path
        The GIF.
    cube : ndarray, shape (n, h, w)
        The frames [e- or DN].
    times : ndarray
        Their times [s].
    title : str
        The title (with the frames' unit).
    mode : str
        The AGC: ``linear`` (tail rejection) or ``plateau`` (plateau histogram equalisation).
    scale : int
        Magnification [1].
    ms : int
        Frame duration [ms].

    Returns
    -------
    Path
    """
    from PIL import Image, ImageDraw, ImageFont  # lazy: Pillow loads only where it is used

    a = np.asarray(cube, float)
    agc = display_scale(a, mode)
    lut = np.round(cubehelix(np.linspace(0.0, 1.0, 256), **CUBEHELIX) * 255).astype(np.uint8)
    font = ImageFont.load_default(size=12)
    h, w = a.shape[1] * scale, a.shape[2] * scale
    bar_w, label_w, pad, top = 14, 70, 10, 26
    bar = np.repeat(lut[np.linspace(255, 0, h).round().astype(np.intp)][:, None, :], bar_w, axis=1)
    ticks = [(lv, float(agc.value_at(lv))) for lv in (0, 64, 128, 191, 255)]
    imgs = []
    for i, fr in enumerate(a):
        big = np.repeat(np.repeat(lut[agc.apply(fr)], scale, 0), scale, 1)
        canvas = Image.new("RGB", (pad * 3 + w + bar_w + label_w, top + h + pad), (255, 255, 255))
        d = ImageDraw.Draw(canvas)
        d.text((pad, 6), f"{title}   t = {times[i]:.2f} s   ({mode} AGC)", fill=(0, 0, 0), font=font)
        canvas.paste(Image.fromarray(np.ascontiguousarray(big), "RGB"), (pad, top))
        bx = pad * 2 + w
        canvas.paste(Image.fromarray(np.ascontiguousarray(bar), "RGB"), (bx, top))
        for lv, value in ticks:
            y = top + round((1 - lv / 255) * (h - 1))
            d.line((bx + bar_w, y, bx + bar_w + 4, y), fill=(0, 0, 0))
            d.text((bx + bar_w + 6, y - 6), f"{value:.4g}", fill=(0, 0, 0), font=font)
        imgs.append(canvas.convert("P", palette=Image.ADAPTIVE, colors=255))
    with atomic_output(Path(path), ".gif") as tmp:
        imgs[0].save(tmp, format="GIF", save_all=True, append_images=imgs[1:], duration=ms, loop=0)
    return Path(path)


def figure(path: Path, res, fit=None) -> Path:
    """T_peak.png of a :class:`mitsuba_ir.analysis.sequence.SequenceResult`: the skin's peak temperature against time
    (truth; with ``fit``: the joint estimate +- 1-sigma; the per-frame retrievals +- 1-sigma; the thesis' estimator
    on every frame) and the hot-spot pixel's SNR per band.

    Parameters
    ----------
    path : Path
        The PNG.
    res : SequenceResult
        The sequence.
    fit : PowerFit, optional
        The joint power fit.

    Returns
    -------
    Path
    """
    times, peak_k, frames, estimates, th = res.times_s, res.peak_temperature_k, res.frames, res.estimates, res.thesis

    moving = getattr(res, "geometry", None) is not None
    fig, ax = subplots(1, 3 if moving else 2, figsize=(16.5 if moving else 11, 4))
    ax[0].plot(times, peak_k, "C3-", label="truth: the heating model's peak")
    if fit is not None:
        est, sig = np.asarray(fit.peak_temperature_k), np.asarray(fit.peak_temperature_sigma_k)
        ax[0].fill_between(times, est - sig, est + sig, color="C0", alpha=0.3)
        ax[0].plot(times, est, "C0--", label=f"joint estimate (power {fit.power_w:.0f} +- {fit.power_sigma_w:.1g} W)")
    for j, m in enumerate(estimates.methods if estimates else []):
        e = estimates.method(m)
        ax[0].errorbar(np.asarray(estimates.time_s) + 0.004 * (j - 0.5) * float(times[-1]), e["peak_temperature_k"],
                       yerr=e["peak_sigma_k"], fmt="os"[j], ms=4, capsize=2, color=f"C{j + 1}",
                       label=f"{m} retrieval per frame (+- 1 sigma)")
    if th is not None:
        ax[0].plot(times, th.t_eff_k, "k.", ms=3, label=f"thesis' estimator at pixel ({th.row},{th.col})")
    if th is not None or fit is not None or estimates:
        ax[0].legend(fontsize=8)
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("skin temperature [K]")
    for band, f in frames.items():
        h = _hot(f)
        ax[1].plot(times, f.signal[:, h[0], h[1]] / f.noise[:, h[0], h[1]], label=band.upper())
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("hot-spot pixel SNR")
    ax[1].legend()
    if moving:
        _engagement_panel(ax[2], times, res)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_png(fig, Path(path))


def _engagement_panel(ax, times, res) -> None:
    """A moving sequence's range [km] and elevation [deg] against time, the geometry blocks' first frames marked."""
    g = res.geometry
    ax.plot(times, np.asarray(g.range_m) * 1e-3, "C0-", label="range")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("range [km]", color="C0")
    el = ax.twinx()
    el.plot(times, g.elevation_deg, "C1-", label="elevation")
    el.set_ylabel("elevation [deg]", color="C1")
    block = np.asarray(res.blocks.block)
    starts = np.flatnonzero(np.r_[True, block[1:] != block[:-1]])
    for i in starts:
        ax.axvline(times[i], color="0.6", lw=0.6, ls=":")
    ax.set_title(f"engagement: {len(np.unique(block))} geometry blocks (dotted: a block's first frame)", fontsize=9)
