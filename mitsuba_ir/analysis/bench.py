"""Accuracy against time, in one run (`mitsuba-ir bench`): the render + camera route over spp, bins, film
oversampling, the render's pass options and the camera path, against the thesis' own method in NumPy
(:mod:`mitsuba_ir.analysis.baseline`).

Error reference: the same scene in closed form (:func:`mitsuba_ir.analysis.baseline.thesis_radiance` with 8 and 16 x 32
stratified rays per render pixel over the target's box and Richardson's step between them, twice the bins of the
defaults) through the camera; at the
three named FPA pixels (hot spot, body, background; :mod:`mitsuba_ir.camera.pixels`) the error is the RMS relative error
of the signal over the 5 x 5 FPA pixels around each. Time: CPU seconds of this process (user + system, all
threads: ``time.process_time``) for the render and for the camera, measured one after the other in one run.
The defaults are marked; the ratio to the baseline is CPU(route) / CPU(baseline) in the same run.

Outputs in ``-o DIR``: ``bench.csv`` (one row per configuration), ``bench.png`` (the Pareto plot: error at each
named pixel against CPU seconds, the front joined, defaults and baseline marked), ``bench.json`` (machine, command,
reference), all written atomically.
"""
from __future__ import annotations

import csv
import dataclasses
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis.baseline import thesis_radiance
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.camera.pixels import named_pixels
from mitsuba_ir.config.scenario import BAND_DETECTOR as DETECTOR
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S
from mitsuba_ir.render import core as render_mod
from mitsuba_ir.scene.shipped import resolve

CLASSES = ("hot spot", "body", "background")
TAU_S = CAMERA_INTEGRATION_TIME_S


@dataclass(frozen=True)
class Config:
    """One route configuration. ``closed_form``: the diffuse and specular layers in closed form where they hold;
    ``camera``: "crop" (default path) or "full" (full-frame NumPy path)."""

    spp: int = 16
    bins: int = 16
    film: int = 1024
    allocate: bool = True
    closed_form: bool = True
    camera: str = "crop"
    sampler: str = "multijitter"

    @property
    def label(self) -> str:
        how = "+".join([x for x, on in (("closed-form layers", self.closed_form), ("allocate", self.allocate)) if on]) \
            or "uniform"
        return (f"spp {self.spp}, {self.bins} bins, film {self.film}, {how}"
                + (", full-frame camera" if self.camera == "full" else "")
                + (f", {self.sampler} sampler" if self.sampler != "multijitter" else ""))


#: the defaults the commands use (render: the closed-form diffuse and specular layers where they hold, no pilot
#: allocation, the multi-jittered sampler at 9 spp (3 x 3 strata); camera: crop path), chosen from this bench's front
#: (docs/benchmarks.md)
DEFAULT_CONFIG = Config(spp=9, bins=16, film=1024, allocate=False, closed_form=True)
#: the earlier default route (scene default 64 spp, every pass rendered uniformly, independent sampler)
BEFORE = Config(spp=64, bins=16, film=1024, allocate=False, closed_form=False, sampler="independent")


@dataclass
class Row:
    band: str
    name: str
    cpu_render_s: float
    cpu_camera_s: float
    errors: dict
    config: Config | None = None
    notes: dict = field(default_factory=dict)

    @property
    def cpu_s(self) -> float:
        return self.cpu_render_s + self.cpu_camera_s


def grid(quick: bool) -> list[Config]:
    """The configurations measured (quick: 3 small ones, for the tests).

    Parameters
    ----------
    quick : bool
        The small grid.

    Returns
    -------
    list of Config
    """
    if quick:
        return [Config(spp=4, bins=4, film=256, allocate=False, closed_form=False),
                Config(spp=4, bins=4, film=256, allocate=True, closed_form=True)]
    out = [BEFORE, Config(spp=16, allocate=False, closed_form=False, sampler="independent"),
           Config(spp=16, sampler="independent")]
    for spp in (4, 9, 16, 64):
        for cf, al in ((False, False), (True, False), (True, True)):
            out.append(Config(spp=spp, allocate=al, closed_form=cf))
    d = DEFAULT_CONFIG
    out += [Config(spp=d.spp, bins=8, allocate=False), Config(spp=d.spp, bins=32, allocate=False),
            Config(spp=4 * d.spp, film=512, allocate=False), Config(spp=d.spp, allocate=False, camera="full")]
    return out


def _cpu():
    return time.process_time()


def block_error(signal: np.ndarray, ref: np.ndarray, rc: tuple, half: int = 2) -> float:
    """RMS of signal/ref - 1 over the (2 half + 1)^2 FPA pixels around ``rc`` (clipped at the frame).

    Parameters
    ----------
    signal, ref : ndarray
        FPA signals [e-].
    rc : tuple of int
        The block's centre (row, col).
    half : int
        The block's half side [FPA px].

    Returns
    -------
    float
        RMS relative error [1].
    """
    r, c = rc
    sl = (slice(max(r - half, 0), r + half + 1), slice(max(c - half, 0), c + half + 1))
    return float(np.sqrt(np.mean((signal[sl] / ref[sl] - 1.0) ** 2)))


def _errors(signal, ref, named) -> dict:
    return {k: block_error(signal, ref, named[k]) for k in CLASSES}


def reference(band: str, bins: int, film: int, window, n_sub=(8, 32), limb_columns: int = 256):
    """(reference signal per FPA pixel [e-], the reference image): the closed-form scene through the camera, with
    Richardson's step over the rows (n_sub and 2 n_sub sub-rows, (4 L_2n - L_n) / 3: the midpoint rule's h^2 error
    in the spot's curvature cancels; measured at 1024^2: 2.6e-4 (8 sub-rows), 6.3e-5 (16), 4e-6 (both, combined)
    against 64 sub-rows at the spot). The limbs of the vertical missile are vertical lines, so their pixels'
    coverage is a step in x that no extrapolation helps: the columns holding a limb (fractional coverage along the
    body) are traced again with ``limb_columns`` sub-columns (32 sub-columns put 0.406 for the true 0.391: 3.8 %
    of the limb sliver; 256: within 0.5 %).

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    bins : int
        Wavelength bins [1].
    film : int
        Film side [px].
    window : tuple of int
        The crop computed [px].
    n_sub : tuple of int
        Sub-rows of the two Richardson levels [1].
    limb_columns : int
        Sub-columns at the limb [1].

    Returns
    -------
    signal : ndarray
        [e-] per FPA pixel.
    image : SpectralImage
    """

    ny, nx = n_sub
    x0, y0, w, h = window

    def richardson(win, cols):
        a = thesis_radiance(band, film_size=film, bins=bins, n_sub=(ny, cols), window=win)
        b = thesis_radiance(band, film_size=film, bins=bins, n_sub=(2 * ny, cols), window=win)
        return b, {k: (4 * b.layers[k].astype(np.float64) - a.layers[k]) / 3 for k in b.layers}, b.extra["A"]

    img, layers, alpha = richardson(window, nx)
    mid = alpha[y0 + h // 4:y0 + 3 * h // 4]
    limb = [int(c) for c in np.flatnonzero(((mid > 0) & (mid < 1)).mean(axis=0) > 0.5)]
    for c in limb:
        _, fine, a_fine = richardson((c, y0, 1, h), limb_columns)
        for k in layers:
            layers[k][:, :, c] = fine[k][:, :, c]
        alpha[:, c] = a_fine[:, c]
    img = dataclasses.replace(img, layers={k: v.astype(np.float32) for k, v in layers.items()}, extra={"A": alpha})
    return run_camera(img, DETECTOR[band], TAU_S).signal_e, img


def run_baseline(band: str, bins: int, film: int):
    """(signal [e-], CPU seconds radiance, CPU seconds camera) of the thesis' method in NumPy.

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    bins : int
        [1].
    film : int
        [px].

    Returns
    -------
    tuple
        (signal [e-], CPU radiance [s], CPU camera [s], image).
    """
    # lazy: loads NumPy only where it is used
    from mitsuba_ir.analysis.baseline import thesis_camera_signal, thesis_radiance

    t0 = _cpu()
    img = thesis_radiance(band, film_size=film, bins=bins, n_sub=1)
    t1 = _cpu()
    sig = thesis_camera_signal(img, DETECTOR[band], TAU_S)
    return sig, t1 - t0, _cpu() - t1, img


def run_route(band: str, cfg: Config, seed: int = 0):
    """(signal [e-], CPU render, CPU camera, render result) of the Mitsuba route for one configuration.

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    cfg : Config
        The configuration.
    seed : int
        The render's seed.

    Returns
    -------
    tuple
        (signal [e-], CPU render [s], CPU camera [s], render result).
    """
    xml = resolve(f"detec_{band}")
    t0 = _cpu()
    res = render_mod.render_scene(xml, None, {"film_size": cfg.film}, spp=cfg.spp, bins=cfg.bins, seed=seed,
                                  allocate=cfg.allocate, closed_form_diffuse=cfg.closed_form,
                                  closed_form_specular=cfg.closed_form, sampler=cfg.sampler)
    t1 = _cpu()
    cam = run_camera(res.image, DETECTOR[band], TAU_S, full_frame=cfg.camera == "full")
    return cam.signal_e, t1 - t0, _cpu() - t1, res


def pareto(points) -> list[int]:
    """Indices of the non-dominated (time, error) points, by increasing time.

    Parameters
    ----------
    points : sequence of tuple
        (time [s], error [1]).

    Returns
    -------
    list of int
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], np.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


#: the commands a user runs, timed as whole processes by :func:`processes` (CPU s of the child: user + system)
PROCESS_ROUTES = ("render + camera", "simulate", "simulate --no-png", "thesis method (python -m)")
#: the route of the independent script of the thesis' method (timed when it is there: :func:`independent_script`)
INDEPENDENT_ROUTE = "independent thesis-method script"


def independent_script() -> tuple | None:
    """(script, atmosphere folder) of the independent NumPy script of the thesis' method that users compare with
    (``$MITSUBA_IR_THESIS_SCRIPT``, else ``../shared/benchmarks/thesis_numpy.py`` beside the checkout, its LOWTRAN7
    tables in ``../atmosphere`` beside it), or None where it is not there (it is not part of the package).

    Returns
    -------
    tuple of Path, or None
    """
    env = os.environ.get("MITSUBA_IR_THESIS_SCRIPT")
    script = Path(env) if env else Path(__file__).resolve().parents[2].parent / "shared" / "benchmarks" / \
        "thesis_numpy.py"
    atm = script.parent.parent / "atmosphere"
    return (script, atm) if script.is_file() and atm.is_dir() else None


def _child_cpu(cmd: list, cwd) -> float:
    """CPU seconds (user + system, all threads) of one child process; raises if it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"bench: {' '.join(map(str, cmd))} failed ({p.returncode}): {p.stderr.strip()[-300:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def processes(band: str, film: int, bins: int, repeat: int = 2) -> dict:
    """{route: best-of-``repeat`` CPU seconds as whole processes}: ``mitsuba-ir render`` then ``camera`` (the
    defaults, tau 1 ms), ``simulate`` with and without its PNG, and the thesis' method in NumPy as its own process
    (``python -m mitsuba_ir.analysis.baseline``), and the independent script of the same method where it is there
    (:func:`independent_script`), one after the other on this machine, warm kernel cache (a first, untimed render
    fills it).

    Parameters
    ----------
    band : {"mwir", "lwir"}
        The band.
    film : int
        [px].
    bins : int
        [1].
    repeat : int
        Runs per route [1].

    Returns
    -------
    dict of str to float
        CPU seconds per route [s].
    """
    exe = [sys.executable, "-c", "import mitsuba_ir_launch as m; m.main()", "-q"]
    scene = f"detec_{band}"
    film_d = ["-D", f"film_size={film}", "--bins", str(bins)]
    with tempfile.TemporaryDirectory() as tmp:
        _child_cpu(exe + ["render", scene, "-o", "w.exr", *film_d], tmp)  # warm-up: the kernel cache
        best: dict = {}
        for _ in range(repeat):
            t = {"render + camera": _child_cpu(exe + ["render", scene, "-o", "m.exr", *film_d], tmp)
                 + _child_cpu(exe + ["camera", "m.exr", "--integration-time", str(TAU_S), "-o", "c.exr"], tmp),
                 "simulate": _child_cpu(exe + ["simulate", scene, "-o", "s.exr", *film_d], tmp),
                 "simulate --no-png": _child_cpu(exe + ["simulate", scene, "-o", "n.exr", "--no-png", *film_d], tmp),
                 "thesis method (python -m)": _child_cpu([sys.executable, "-m", "mitsuba_ir.analysis.baseline",
                                                          band, str(film), str(bins)], tmp)}
            ind = independent_script()
            if ind is not None:
                t[INDEPENDENT_ROUTE] = _child_cpu([sys.executable, str(ind[0]), str(ind[1]), band, str(bins),
                                                   str(film)], tmp)
            best = {k: min(v, best.get(k, v)) for k, v in t.items()}
    return best


def run_bench(quick: bool = False, bands=None, progress=None, whole_process: bool = True) -> tuple[list[Row], dict]:
    """Measure every configuration of :func:`grid` and the baseline for each band, and (``whole_process``) the
    commands as processes (:func:`processes`, in ``meta["processes"]``); returns (rows, meta).

    Parameters
    ----------
    quick : bool
        The small grid.
    bands : sequence of str, optional
        The bands.
    progress : callable, optional
        ``progress(advance, description)``.
    whole_process : bool
        Also time the commands as processes.

    Returns
    -------
    rows : list of Row
    meta : dict
    """
    bands = list(bands or (("mwir",) if quick else ("mwir", "lwir")))
    configs = grid(quick)
    ref_bins = 4 if quick else 32
    film = configs[0].film
    rows: list[Row] = []
    meta = {"machine": f"{platform.node()}: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}",
            "python": platform.python_version(), "date": time.strftime("%Y-%m-%d %H:%M"),
            "reference": f"closed-form scene (mitsuba_ir.analysis.baseline, 8 and 16 x 32 rays per render pixel, Richardson, "
                         f"{ref_bins} bins) "
                         f"through the camera, tau = {TAU_S} s", "quick": quick}
    tick = progress or (lambda desc: None)
    for band in bands:
        tick(f"{band}: warm-up (kernel compilation, not timed)")
        run_route(band, Config(spp=1, bins=min(4, configs[0].bins), film=film, allocate=False, closed_form=True))
        tick(f"{band}: baseline (thesis method, NumPy)")
        b_sig, b_rad, b_cam, b_img = run_baseline(band, configs[0].bins if quick else 16, film)
        named = {k: v.rc for k, v in named_pixels(b_img).items()}
        nz = np.nonzero(b_img.extra["A"] > 0)
        margin = 8
        window = (int(max(nz[1].min() - margin, 0)), int(max(nz[0].min() - margin, 0)),
                  int(min(nz[1].max() + margin + 1, film) - max(nz[1].min() - margin, 0)),
                  int(min(nz[0].max() + margin + 1, film) - max(nz[0].min() - margin, 0)))
        tick(f"{band}: reference (closed form, 8 and 16 x 32 rays per pixel)")
        ref, _ = reference(band, ref_bins, film, window, n_sub=(2, 8) if quick else (8, 32))
        rows.append(Row(band, "baseline: thesis method (NumPy)", b_rad, b_cam, _errors(b_sig, ref, named)))
        for cfg in configs:
            tick(f"{band}: {cfg.label}")
            sig, tr, tc, _ = run_route(band, cfg)  # film 512: the same FPA pixels on a coarser render grid
            rows.append(Row(band, cfg.label, tr, tc, _errors(sig, ref, named), cfg))
        if whole_process:
            tick(f"{band}: whole processes (render + camera, simulate, the thesis method)")
            meta.setdefault("processes", {})[band] = processes(band, film, configs[0].bins if quick else 16,
                                                               repeat=1 if quick else 2)
    return rows, meta


def process_table(meta: dict, digits: int = 2) -> list[list[str]]:
    """Rows of the whole-process timings: band, route, CPU s, ratio to the thesis' method as the project's own
    process, ratio to the independent script (empty where it was not timed).

    Parameters
    ----------
    meta : dict
        :func:`run_bench`'s meta.
    digits : int
        Decimals [1].

    Returns
    -------
    list of list of str
    """
    return [[b, k, f"{v:.{digits}f}", f"{v / t[PROCESS_ROUTES[-1]]:.{digits}f}",
             f"{v / t[INDEPENDENT_ROUTE]:.{digits}f}" if INDEPENDENT_ROUTE in t else ""]
            for b, t in meta.get("processes", {}).items() for k, v in t.items()]


def rows_from_csv(path) -> list[Row]:
    """The rows of a ``bench.csv`` (to re-plot a run: :func:`mitsuba_ir.report.bench.plot`).

    Parameters
    ----------
    path : path-like
        A ``bench.csv``.

    Returns
    -------
    list of Row
    """
    out = []
    for r in csv.DictReader(open(path)):
        cfg = None if r["camera"] == "thesis" else Config(
            spp=int(r["spp"]), bins=int(r["bins"]), film=int(r["film"]), allocate=bool(int(r["allocate"])),
            closed_form=bool(int(r["closed_forms"])), camera=r["camera"], sampler=r["sampler"])
        out.append(Row(r["band"], r["configuration"], float(r["cpu_render_s"]), float(r["cpu_camera_s"]),
                       {"hot spot": float(r["err_hot_spot"]), "body": float(r["err_body"]),
                        "background": float(r["err_background"])}, cfg))
    return out


def table(rows: list[Row]) -> list[list[str]]:
    """Rows for the console table.

    Parameters
    ----------
    rows : list of Row
        The rows.

    Returns
    -------
    list of list of str
    """
    base = {b: next(r for r in rows if r.band == b and r.config is None) for b in {r.band for r in rows}}
    out = []
    for r in rows:
        out.append([r.band, r.name + (" [default]" if r.config == DEFAULT_CONFIG else ""), f"{r.cpu_render_s:.2f}",
                    f"{r.cpu_camera_s:.2f}", f"{r.cpu_s / base[r.band].cpu_s:.2f}"]
                   + [f"{r.errors[k]:.1e}" for k in CLASSES])
    return out


__all__ = ["Config", "DEFAULT_CONFIG", "BEFORE", "run_bench", "pareto", "block_error", "table",
           "rows_from_csv", "processes", "process_table", "PROCESS_ROUTES"]
