"""The thesis fit's bounded fallback: retrieval.fit_bounded (all pixels at once) against the per-pixel scipy
least_squares it replaced, on the same noisy two-band pixels.

    python benchmarks/bench_fit_thesis.py [-n 400]

Prints CPU seconds of each, the ratio, and how the two optima compare (cost, temperature).
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _images import uniform_image  # noqa: E402

from mitsuba_ir.analysis import retrieval as RT


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=400, help="pixels")
    n = ap.parse_args(argv).n
    m1 = RT.BandModel.from_image(uniform_image(567.0, 0.74, "mwir"), "insb", 1e-3)
    m2 = RT.BandModel.from_image(uniform_image(567.0, 0.74, "lwir"), "hgcdte", 1e-3)
    rng = np.random.default_rng(1)
    T0, e0 = rng.uniform(250, 1500, n), rng.uniform(0.05, 1, n)
    s1 = m1.signal(T0, e0) * rng.lognormal(0, 0.3, n)
    s2 = m2.signal(T0, e0) * rng.lognormal(0, 0.3, n)
    t = time.process_time()
    Tb, Eb = RT.fit_bounded(s1, s2, m1, m2, 3)
    tb = time.process_time() - t

    def one(a, b):  # the code before: scipy's bounded least squares from (500 K, 0.5)
        sol = least_squares(lambda p: [m1.signal(p[0], p[1], 3) / a - 1, m2.signal(p[0], p[1], 3) / b - 1],
                            x0=[500.0, 0.5], bounds=([RT.T_RANGE_K[0], 0.0], [RT.T_RANGE_K[1], 1.0]),
                            x_scale=[100.0, 0.1], xtol=1e-12, ftol=1e-12)
        return sol.x

    t = time.process_time()
    X = np.array([one(a, b) for a, b in zip(s1, s2)])
    tl = time.process_time() - t

    def cost(T, E):
        return (m1.signal(T, E, 3) / s1 - 1) ** 2 + (m2.signal(T, E, 3) / s2 - 1) ** 2

    cb, cl = cost(Tb, Eb), cost(X[:, 0], X[:, 1])
    print(f"{n} pixels: fit_bounded {tb:.2f} CPU s, per-pixel least_squares {tl:.2f} CPU s, ratio {tb / tl:.3f}")
    print(f"cost higher than least_squares': {int(np.sum(cb > cl + 1e-12))} pixels; lower by > 1e-9: "
          f"{int(np.sum(cb < cl - 1e-9))}; max |T ratio - 1| {np.max(np.abs(Tb / X[:, 0] - 1)):.2e}")


if __name__ == "__main__":
    main()
