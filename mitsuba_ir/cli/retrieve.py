"""``mitsuba-ir retrieve``: the hot spot's temperature from two bands."""
from __future__ import annotations

import math
from pathlib import Path

import typer

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    log,
    progress_bar,
)
from mitsuba_ir.cli.choices import RetrievalMethod, value
from mitsuba_ir.config.readout import real_camera
from mitsuba_ir.config.scenario import BAND_DETECTOR, RETRIEVAL_INTEGRATION_TIME_S


@app.command()
@contract(plans.retrieve)
def retrieve(mwir: Path = typer.Argument(..., help="MWIR spectral EXR from `mitsuba-ir render`"),
             lwir: Path = typer.Argument(..., help="LWIR spectral EXR of the same scene"),
             method: RetrievalMethod = typer.Option(RetrievalMethod.parametric, case_sensitive=False, help="parametric (Gaussian spot, 6 parameters), inverse "
                                        "(non-parametric texel field), deconvolve (Wiener per band, then eq. 4.4: a "
                                        "baseline) or thesis (two-band least squares per pixel, eq. 4.4)"),
             case: int = typer.Option(3, min=1, max=3, help="thesis method: atmosphere known to the estimator: 1 none, 2 tau_atm, "
                                      "3 tau_atm + path (the other methods use case 3)"),
             integration_time: float = typer.Option(RETRIEVAL_INTEGRATION_TIME_S, help="integration time [s]"),
             seed: int = typer.Option(0, help="seed of the simulated noisy frames"),
             frames: tuple[Path, Path] | None = typer.Option(None, help="MWIR and LWIR camera EXRs from `mitsuba-ir "
                                                                "camera` (their 'frame' channel) instead of simulated frames"),
             smoothness: float | None = typer.Option(None, help="inverse method: prior std of neighbouring texels' "
                                                     "temperature difference [K] (default: the value the data's "
                                                     "evidence chooses)"),
             texel: float | None = typer.Option(None, help="inverse method: texel size [m] (default: one FPA "
                                                   "pixel's footprint)"),
             scenes: tuple[Path, Path] | None = typer.Option(None, help="the renders' MWIR and LWIR scene files "
                                                                "(default: the shipped scenes their headers name)"),
             coverage: int | None = typer.Option(None, min=2, max=1000, help="check the stated uncertainty instead: "
                                                 "retrieve N seeded noisy frame pairs (from --seed) and write how "
                                                 "often the stated 1- and 2-sigma hold the error against the truth "
                                                 "(coverage.json, coverage.csv, coverage.png; parametric or inverse)"),
             presets: str | None = typer.Option(None, "--presets", help="MWIR,LWIR real cameras (presets of "
                                                 "`camera --preset`, e.g. mwir_insb_14bit,lwir_mct_14bit): their "
                                                 "frames in codes after the NUC, converted to electrons by the "
                                                 "array's radiometric calibration; the residual fixed pattern and "
                                                 "quantisation in the stated 1-sigma (default: the ideal arrays)"),
             out: Path = typer.Option(Path("out/retrieve"), "-o", "--output", help="output folder")) -> None:
    # size: a typer command: one parameter per command-line option, and its input cross-checks
    """Hot-spot temperature from two bands: simulate the camera (or read its frames), then retrieve the temperature
    and emissivity (maps.exr, profile.csv, summary.json, profile.png against the truth and the thesis' estimator)."""
    method = value(method)
    for name, v, unit in (("--integration-time", integration_time, "s"), ("--smoothness", smoothness, "K"),
                          ("--texel", texel, "m")):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise CliError(f"{name} must be finite and > 0 {unit}, got {v}")
    if out.exists() and not out.is_dir():
        raise CliError(f"output {out} exists and is not a folder")
    names = _presets(presets, method, frames)
    for f in (mwir, lwir, *(frames or ()), *(scenes or ())):
        if not f.is_file():
            raise CliError(f"{f}: no such file")
    imgs = _read_pair(mwir, lwir)
    for sc_path, band, render in zip(scenes or (), ("mwir", "lwir"), (mwir, lwir)):
        _check_scene(sc_path, band, render)
    if coverage is not None:
        _coverage(imgs, method, coverage, integration_time, seed, frames, scenes, out, names)
    elif method == "thesis":
        if frames:
            raise CliError("--frames: not supported with --method thesis (it simulates its frames)")
        _thesis(imgs, integration_time, case, seed, out, names)
    else:
        _inversion(imgs, method, integration_time, seed, frames, smoothness, texel, scenes, out, names)


def _presets(text: str | None, method: str, frames) -> tuple | None:
    """The (MWIR, LWIR) camera presets of ``--presets``, checked: two registered real cameras with a NUC, not with
    --frames (the real cameras' frames are simulated from their codes)."""
    if text is None:
        return None
    names = tuple(n.strip().lower() for n in str(text).split(","))
    if len(names) != 2 or not all(names):
        raise CliError(f"--presets must be two camera presets MWIR,LWIR, got {text!r}")
    for n in names:
        try:
            real_camera(n)
        except ValueError as exc:
            raise CliError(f"--presets: {exc}") from None
    if frames:
        raise CliError("--presets: not with --frames (it simulates the real cameras' frames)")
    return names


def _read_pair(mwir: Path, lwir: Path) -> list:
    """The two renders, read and their headers validated: an MWIR then an LWIR render of one scene through one
    camera (same film, oversampling, range and image-plane pixel)."""
    from mitsuba_ir.io.spectral_exr import read  # lazy: loads NumPy only where it is used

    imgs = [read(mwir), read(lwir)]
    hdrs = [i.header for i in imgs]  # validated: one line naming a bad attribute
    bands = [h.band for h in hdrs]
    if bands != ["mwir", "lwir"]:
        raise CliError(f"need an MWIR then an LWIR render, got bands {bands}")
    if imgs[0].radiance.shape[1:] != imgs[1].radiance.shape[1:]:
        raise CliError(f"the renders' films differ: {mwir} is {imgs[0].radiance.shape[2]}x{imgs[0].radiance.shape[1]}, "
                       f"{lwir} {imgs[1].radiance.shape[2]}x{imgs[1].radiance.shape[1]} pixels")
    for name in ("oversampling", "range_m", "image_plane_pixel_m"):
        a0, a1 = getattr(hdrs[0], name), getattr(hdrs[1], name)
        if not math.isclose(a0, a1, rel_tol=1e-6):
            raise CliError(f"the renders differ in {hdrs[0].attribute(name)}: {a0} ({mwir.name}) vs {a1} ({lwir.name})")
    return imgs


def _check_scene(sc_path: Path, band: str, render: Path) -> None:
    """A --scenes file must be its render's band's DETEC scene."""
    from mitsuba_ir.scene.info import read_defaults  # lazy: loaded when the command runs, not for --help

    sband = read_defaults(sc_path).get("band")
    if sband is None:
        raise CliError(f"--scenes {sc_path}: no <default name=\"band\"> (a DETEC scene of mitsuba-ir names its band)")
    if sband != band:
        raise CliError(f"--scenes {sc_path} is a {sband.upper()} scene, but {render} is the {band.upper()} render: "
                       "give the MWIR scene first, then the LWIR one")


def _thesis(imgs, integration_time: float, case: int, seed: int, out: Path, presets: tuple | None = None) -> None:
    """The thesis' estimator (on the ideal arrays or the real ``presets``): run, write, and say what its summary flags
    (saturation, the search's bounds)."""
    from mitsuba_ir.analysis.retrieval import retrieve as run_retrieve  # lazy: loads NumPy only where it is used
    from mitsuba_ir.report.retrieval import write_thesis  # lazy: loads matplotlib only where it is used

    res = run_retrieve(*imgs, integration_time_s=integration_time, case=case, seed=seed, presets=presets)
    paths = write_thesis(res, out)
    sm = res.summary
    if sm["saturated_pixels_dropped"]:
        log.warning("%d of %d axis pixels reach the full well (or are a real array's bad pixels) and were dropped "
                    "(summary.json: saturated_pixels_dropped)", sm["saturated_pixels_dropped"], sm["axis_pixels"])
    if sm["peak_at_search_bound"]:
        log.warning("the peak pixel's estimate %.1f K is a bound of the search (%g-%g K), not a measurement: the "
                    "signal is too weak or inconsistent with the model (summary.json: peak_at_search_bound)",
                    sm["peak_temperature_k"], *sm["search_bounds_k"])
    elif sm["pixels_at_search_bound"]:
        log.warning("%d axis pixel(s) sit at a bound of the search (%g-%g K) (summary.json: "
                    "pixels_at_search_bound)", sm["pixels_at_search_bound"], *sm["search_bounds_k"])
    rms = sm["rms_error_along_axis_k"]
    console.print(f"peak T_eff {sm['peak_temperature_k']:.1f} K (truth {sm['true_temperature_at_peak_pixel_k']:.1f} K), "
                  f"eps' {sm['emissivity_at_peak']:.3f}, RMS along the axis "
                  + (f"{rms:.1f} K" if rms is not None else "(no unsaturated pixel)"))
    console.print(f"wrote {', '.join(str(p) for p in paths)}")


def _inversion(imgs, method: str, integration_time: float, seed: int, frames, smoothness, texel, scenes,
               out: Path, presets: tuple | None = None) -> None:
    # size: the inversion's options, passed through from the command line
    """A physical retrieval (parametric, inverse, deconvolve) with a progress bar, written and summarised."""
    from mitsuba_ir.analysis import inversion  # lazy: loaded when the command runs, not for --help
    from mitsuba_ir.report.retrieval import write_inversion  # lazy: loads matplotlib only where it is used

    fr = [_read_frame(f, i, integration_time) for i, f in zip(imgs, frames)] if frames else None
    with progress_bar() as prog:
        task = prog.add_task(f"retrieve ({method})", total=None)
        try:
            res = inversion.run(*imgs, method=method, integration_time_s=integration_time, seed=seed, frames=fr,
                                smoothness_k=smoothness, texel_m=texel, scene_xmls=scenes, presets=presets,
                                progress=lambda n: prog.update(task, completed=n,
                                                               description=f"retrieve ({method}): iteration {n}"))
        except ValueError as exc:
            raise CliError(str(exc)) from None
        except KeyError as exc:
            raise CliError(f"spectral EXR lacks the header attribute {exc.args[0]!r}: render it with mitsuba-ir render") from None
    paths = write_inversion(res, out)
    console.print(result_line(res.summary, method))
    console.print(f"wrote {', '.join(str(p) for p in paths)}")


def _coverage(imgs, method: str, n: int, integration_time: float, seed: int, frames, scenes, out: Path,
              presets: tuple | None = None) -> None:
    # size: the coverage's options, passed through from the command line
    # lazy: loads NumPy only where it is used
    from mitsuba_ir.analysis.inversion.coverage import COVERAGE_METHODS, coverage
    from mitsuba_ir.report import coverage as report  # lazy: loaded when the command runs, not for --help

    if method not in COVERAGE_METHODS:
        raise CliError(f"--coverage: --method must be one of {', '.join(COVERAGE_METHODS)}, got {method}")
    if frames:
        raise CliError("--coverage: not with --frames (it simulates its own noisy frames)")
    with progress_bar() as prog:
        task = prog.add_task(f"coverage ({method})", total=n)
        try:
            cov = coverage(*imgs, n, integration_time, method, seed=seed, scene_xmls=scenes, presets=presets,
                           label=f"{imgs[0].header.scene or 'render'}, {integration_time * 1e3:g} ms",
                           progress=lambda i, m: prog.update(task, completed=i,
                                                             description=f"coverage ({method}): draw {i}/{m}"))
        except ValueError as exc:
            raise CliError(str(exc)) from None
    paths = report.write(cov, out)
    s = cov.summary()
    console.print(f"{method}, {n} draws: error {s['mean_error_k']:+.2f} K mean, {s['scatter_k']:.2f} K scatter; stated "
                  f"1-sigma {s['mean_stated_sigma_k']:.2f} K; mean |err|/sigma {s['mean_abs_error_over_sigma']:.2f} "
                  f"(0.80 if honest); within 1 sigma {100 * s['within_1_sigma']:.0f} % (68), 2 sigma "
                  f"{100 * s['within_2_sigma']:.0f} % (95)")
    console.print(f"wrote {', '.join(str(p) for p in paths)}")


def result_line(sm: dict, method: str) -> str:
    """The retrieval's one line: the estimate with its 1-sigma, what that 1-sigma is where it is not the data's
    (the inverse method's is the posterior with the smoothness prior), the truth and errors where the scene knows
    them; the Cramer-Rao bound only for the parametric method, whose model it bounds."""
    pm = lambda v, f: f" +- {v:{f}}" if v is not None else ""  # noqa: E731
    line = (f"peak {sm['peak_temperature_k']:.1f}{pm(sm['peak_temperature_uncertainty_k'], '.1f')} K, "
            f"eps {sm['emissivity']:.3f}{pm(sm['emissivity_uncertainty'], '.3f')}")
    if "uncertainty_terms_k" in sm:
        t = sm["uncertainty_terms_k"]
        mc = f"{t['render_monte_carlo']:.2f} K" if sm.get("render_monte_carlo_measured") else "not measured (old render)"
        line += (f" (1-sigma: camera noise {t['camera_noise']:.2f} K, model misfit {t['model_misfit']:.2f} K, render "
                 f"Monte Carlo {mc}, quadrature {t['quadrature']:.2f} K at n_sub {sm['n_sub']}"
                 + (f", calibration {t['calibration']:.2f} K" if sm.get("cameras") not in (None, "ideal") else "")
                 + ")")
    if method == "inverse" and sm.get("peak_temperature_uncertainty_k") is not None:
        how = "the evidence chose" if sm.get("smoothness_chosen_by", "").startswith("evidence") else "given"
        s = f" {sm['smoothness_k']:.3g} K" if "smoothness_k" in sm else ""
        line += f" (1-sigma: the posterior with the smoothness prior{s} {how}, not the data alone)"
    if "true_peak_temperature_k" in sm:
        crb = (f"; CRB of the parametric model {sm['crb_peak_temperature_k']:.2f} K"
               if method == "parametric" and "crb_peak_temperature_k" in sm else "")
        line += (f" (truth {sm['true_peak_temperature_k']:.1f} K; RMS along the axis {sm['rms_error_along_axis_k']:.1f} K, "
                 f"thesis' estimator {sm['thesis_rms_error_along_axis_k']:.1f} K{crb})")
    return line


def _read_frame(path: Path, image, tau: float):
    """The 'frame' channel [e-] of a camera EXR, checked against the render it is paired with: every header
    value the retrieval relies on is copied while the file is open (an OpenEXR header is empty after its
    ``with`` block, which once let a 1 ms frame be retrieved as 0.125 ms: 882 K for a true 800 K) and must be
    present and agree -- integration time, band, the band's detector, FPA size."""
    import numpy as np  # lazy: loads NumPy only where it is used

    from mitsuba_ir.io.camera_exr import CameraExrError, read_camera_exr  # lazy: loads NumPy only where it is used

    try:
        ch, hdr = read_camera_exr(path)
    except CameraExrError as exc:
        raise CliError(f"--frames {exc}") from None
    if "frame" not in ch:
        raise CliError(f"--frames {path}: no 'frame' channel (write it with `mitsuba-ir camera`)")
    fr = ch["frame"]
    n = int(round(image.radiance.shape[1] / image.header.oversampling))
    if fr.shape != (n, n):
        raise CliError(f"--frames {path}: frame is {fr.shape[1]}x{fr.shape[0]} pixels, the render's FPA {n}x{n}")
    t = hdr.integration_time_s
    if not abs(t - tau) <= 1e-6 * tau:  # (the header holds a float32)
        raise CliError(f"--frames {path}: integration time {t:g} s, not --integration-time {tau:g} s")
    band = image.header.band or ""
    if hdr.band != band:
        raise CliError(f"--frames {path}: a frame of band {hdr.band or '(none)'!r}, paired with a {band!r} render")
    if band in BAND_DETECTOR and hdr.detector != BAND_DETECTOR[band]:
        raise CliError(f"--frames {path}: detector {hdr.detector or '(none)'!r}, but the retrieval models the {band} "
                       f"band with {BAND_DETECTOR[band]!r}")
    if not np.all(np.isfinite(fr)):
        raise CliError(f"--frames {path}: frame holds non-finite values")
    return fr
