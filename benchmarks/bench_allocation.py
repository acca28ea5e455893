"""Per-pass sample allocation: FPA-pixel noise and render CPU time, uniform spp against the pilot's
Neyman allocation at the same nominal cost, default scene, both bands.

    .venv/bin/python benchmarks/bench_allocation.py [--spp 64] [--film 1024]

Noise is measured without a reference: two renders with different seeds per configuration; the relative noise of
an FPA pixel is std((S_a - S_b) / mean) / sqrt(2) over the covered FPA pixels (noise-free camera signal, 0.125 ms),
reported for all covered pixels, the spot (the brightest 2 % of them) and the body (the dimmest half).  Rows:
uniform at --spp, the allocation at the same nominal cost, and the allocation at a quarter of it; then the same
with the diffuse layer in closed form (`closed_form_diffuse`).
"""
import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.camera.pixels import fpa_coverage
from mitsuba_ir.render.core import render_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def one(band, spp, film, allocate, seed, closed=False):
    t0 = time.process_time()
    r = render_scene(SCENES / f"detec_{band}.xml", None, {"film_size": film}, spp=spp, bins=16, seed=seed,
                     allocate=allocate, closed_form_diffuse=closed)
    cpu = time.process_time() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = run_camera(r.image, "insb" if band == "mwir" else "hgcdte", 1.25e-4).signal_e
    return s, cpu, r.image.attrs.get("mitsubaIR.passSpp", ""), r.image


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--film", type=int, default=1024)
    ap.add_argument("--closed-only", action="store_true", help="only the uniform baseline and the closed-form rows")
    a = ap.parse_args()
    print("| band | allocation | pass spp | render CPU [s] | rel. noise, covered | spot (brightest 2 %) | body (dimmest 50 %) |")
    print("|---|---|---|---|---|---|---|")
    for band in ("mwir", "lwir"):
        for allocate, spp, closed in ((False, a.spp, False), (True, a.spp, False), (True, a.spp // 4, False),
                                      (False, a.spp, True), (True, a.spp, True), (True, a.spp // 4, True)):
            if a.closed_only and not closed and not (not allocate and spp == a.spp):
                continue
            sa, ca, ps, img = one(band, spp, a.film, allocate, 11, closed)
            sb, cb, _, _ = one(band, spp, a.film, allocate, 23, closed)
            cov = fpa_coverage(img) > 0.99
            m = 0.5 * (sa + sb)
            rel = (sa - sb) / m / np.sqrt(2)
            spot = cov & (m >= np.quantile(m[cov], 0.98))
            body = cov & (m <= np.quantile(m[cov], 0.5))
            how = ("pilot (Neyman), spp " if allocate else "uniform, spp ") + str(spp) + (", closed-form diffuse" if closed else "")
            print(f"| {band} | {how} | {ps} | {0.5 * (ca + cb):.1f} | "
                  f"{rel[cov].std():.2e} | {rel[spot].std():.2e} | {rel[body].std():.2e} |", flush=True)


if __name__ == "__main__":
    main()
