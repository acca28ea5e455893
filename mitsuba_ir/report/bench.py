"""What ``mitsuba-ir bench`` writes (:mod:`mitsuba_ir.analysis.bench` computes it): bench.csv, bench.json,
bench_processes.csv and the run-time-vs-error figure bench.png."""
from __future__ import annotations

from pathlib import Path

from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from mitsuba_ir.analysis.bench import BEFORE, CLASSES, DEFAULT_CONFIG, Row, pareto, process_table
from mitsuba_ir.io.files import write_csv, write_json
from mitsuba_ir.io.provenance import provenance
from mitsuba_ir.report.figures import save_png, subplots


def write_outputs(rows_in: list[Row], meta: dict, out_dir) -> list:
    """bench.csv, bench.json and bench.png in ``out_dir`` (atomic writes); returns the paths.

    Parameters
    ----------
    rows_in : list of Row
        The benchmark's rows.
    meta : dict
        The run's settings.
    out_dir : path-like
        The folder.

    Returns
    -------
    list of Path
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = {b: next(r for r in rows_in if r.band == b and r.config is None) for b in {r.band for r in rows_in}}
    header = ["band", "configuration", "spp", "bins", "film", "closed_forms", "allocate", "sampler", "camera",
              "cpu_render_s", "cpu_camera_s", "cpu_total_s", "ratio_to_baseline",
              "err_hot_spot", "err_body", "err_background", "default"]
    rows = []
    for r in rows_in:
        c = r.config
        vals = [r.band, r.name] + ([c.spp, c.bins, c.film, int(c.closed_form), int(c.allocate), c.sampler, c.camera]
                                   if c else ["", "", "", "", "", "", "thesis"])
        vals += [f"{r.cpu_render_s:.3f}", f"{r.cpu_camera_s:.3f}", f"{r.cpu_s:.3f}", f"{r.cpu_s / base[r.band].cpu_s:.3f}"]
        vals += [f"{r.errors[k]:.3e}" for k in CLASSES] + [int(c == DEFAULT_CONFIG) if c else 0]
        rows.append(vals)
    paths = [write_csv(out_dir / "bench.csv", header, rows)]
    paths.append(write_json(out_dir / "bench.json", {**meta, "provenance": provenance()}, indent=2))
    paths.append(plot(rows_in, base, out_dir / "bench.png"))
    if meta.get("processes"):
        paths.append(write_csv(out_dir / "bench_processes.csv", ["band", "route", "cpu_s", "ratio_to_thesis_method_process",
                                                                 "ratio_to_independent_script"],
                               process_table(meta, digits=3)))
    return paths


def plot(rows: list[Row], base: dict, path) -> Path:
    """bench.png: per band and pixel class, the RMS error against CPU seconds of every configuration, the thesis' method
    (``base``: its row per band), the default and the Pareto front; written atomically as ``path``.

    Parameters
    ----------
    rows : list of Row
        The rows.
    base : dict
        The thesis method's row per band.
    path : path-like
        The PNG.

    Returns
    -------
    Path
    """
    bands = sorted({r.band for r in rows})
    height = 3.6 * len(bands) + 0.8
    fig, axes = subplots(len(bands), len(CLASSES), figsize=(4.4 * len(CLASSES), height), squeeze=False)
    for i, band in enumerate(bands):
        rs = [r for r in rows if r.band == band]
        for j, cls in enumerate(CLASSES):
            ax = axes[i][j]
            pts = [(r.cpu_s, max(r.errors[cls], 1e-9)) for r in rs]
            for r, (x, y) in zip(rs, pts):
                if r.config is None:
                    ax.plot(x, y, "*", ms=13, color="tab:red", label="thesis method (NumPy)", zorder=4)
                elif r.config == DEFAULT_CONFIG:
                    ax.plot(x, y, "D", ms=8, color="tab:green", label="default", zorder=4)
                elif r.config == BEFORE:
                    ax.plot(x, y, "s", ms=7, color="tab:gray", label="before (64 spp, all passes)", zorder=3)
                else:
                    ax.plot(x, y, "o", ms=5, color="tab:blue", alpha=0.7, zorder=2)
            front = pareto(pts)
            ax.plot([pts[k][0] for k in front], [pts[k][1] for k in front], "-", color="tab:blue", lw=1, zorder=1,
                    label="Pareto front")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel("CPU seconds (render + camera)")
            ax.set_ylabel("RMS relative error")
            ax.set_title(f"{band.upper()}: {cls} (5 x 5 FPA px)")
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                h, lab = ax.get_legend_handles_labels()
                keep = dict(zip(lab, h))
                ax.legend(keep.values(), keep.keys(), fontsize=7, loc="best")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.55 / height, top=1 - 0.35 / height, wspace=0.3,
                        hspace=0.9 / 3.6)
    return save_png(fig, path, dpi=90)
