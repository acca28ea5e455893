"""The band-Planck table's build: BandPlanck (the prefactor folded into the weights, exp of an outer product in place)
against the same table through physics.radiometry.planck (its checks and broadcasts), CPU seconds in one run,
alternating, and the largest relative difference of the two tables.

Run: ``.venv/bin/python benchmarks/bench_band_planck.py``"""
import time

import numpy as np

from mitsuba_ir.physics.band_planck import _BLOCK, BandPlanck
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.physics.radiometry import planck


def via_planck(lo, hi, k, n_table=20000, t_range=(20.0, 6000.0)):
    fine, q = Bins(lo, hi, k).quadrature(None)
    u = np.linspace(1.0 / t_range[1], 1.0 / t_range[0], n_table)
    tb = np.empty((len(q), len(u)))
    for j in range(0, len(u), _BLOCK):
        tb[:, j:j + _BLOCK] = q @ planck(fine[:, None], 1.0 / u[None, j:j + _BLOCK]) * 1e-9
    return tb


def main():
    for band in ((3.4e-6, 4.2e-6, 16), (8e-6, 12e-6, 16)):
        times = {"planck()": [], "BandPlanck": []}
        for _ in range(2):
            t = time.process_time()
            ref = via_planck(*band)
            times["planck()"].append(time.process_time() - t)
            t = time.process_time()
            bp = BandPlanck(*band)
            times["BandPlanck"].append(time.process_time() - t)
        diff = float(np.max(np.abs(np.exp(bp.lnb) / np.maximum(ref, 1e-300) - 1)))
        print(f"{band[0] * 1e6:.1f}-{band[1] * 1e6:.1f} um, {band[2]} bins: "
              + ", ".join(f"{k} {min(v):.2f} CPU s" for k, v in times.items())
              + f", ratio {min(times['planck()']) / min(times['BandPlanck']):.2f}, max rel diff {diff:.1e}")


if __name__ == "__main__":
    main()
