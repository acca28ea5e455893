"""The figures of docs/engagement.md from a run of docs/engagement.yaml:

    mitsuba-ir sequence docs/engagement.yaml -o out/engagement
    python tools/docs_engagement.py out/engagement

copies its T_peak.png to docs/engagement_T_peak.png and draws five MWIR and LWIR frames (noisy, electrons; each band
on one scale) with their time, range and elevation to docs/engagement_frames.png."""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from mitsuba_ir.report.figures import save_png, subplots

DOCS = Path(__file__).resolve().parents[1] / "docs"


def main(run: Path) -> None:
    shutil.copyfile(run / "T_peak.png", DOCS / "engagement_T_peak.png")
    ds = xr.open_dataset(run / "sequence.nc")
    n = ds.sizes["time"]
    picks = np.linspace(0, n - 1, 5).round().astype(int)
    fig, axes = subplots(2, len(picks), figsize=(2.2 * len(picks), 7.5), squeeze=False)
    for r, band in enumerate(("mwir", "lwir")):
        cube = ds[f"frame_{band}"].values
        lo, hi = np.percentile(cube, 1), cube.max()
        for c, i in enumerate(picks):
            ax = axes[r, c]
            ax.imshow(cube[i], cmap="inferno", vmin=lo, vmax=hi, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            t = float(ds.time[i])
            ax.set_title(f"{band.upper()} t {t:g} s\n{float(ds.range_m[i]) / 1e3:.1f} km, "
                         f"el {float(ds.elevation_deg[i]):.1f} deg", fontsize=8)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.92, wspace=0.1, hspace=0.25)
    save_png(fig, DOCS / "engagement_frames.png")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
