"""The specular layer in closed form against the rendered pass, end to end (issue "Fast where users wait", step 1):
the default route (9 spp, 16 bins, 1024^2, closed-form diffuse) with the specular pass rendered and with it from the
lobe table, for seeds 0-2, one process, one after the other: render CPU seconds and the bench's error at the three
named FPA pixels against its closed-form reference (mitsuba_ir.analysis.bench.reference: 32 bins, 8 and 16 x 32 rays
per render pixel, Richardson), signal at 1 ms.

    .venv/bin/python benchmarks/bench_specular.py [mwir|lwir ...]
"""
from __future__ import annotations

import sys
import time

import numpy as np

from mitsuba_ir.analysis import bench as B
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.camera.pixels import named_pixels
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.shipped import resolve


def _route(band, specular: bool, seed: int):
    t0 = B._cpu()
    res = render_scene(resolve(f"detec_{band}"), None, {"film_size": 1024}, spp=9, bins=16, seed=seed,
                       closed_form_diffuse=True, closed_form_specular=specular)
    t1 = B._cpu()
    return run_camera(res.image, B.DETECTOR[band], B.TAU_S).signal_e, t1 - t0


def main(bands):
    for band in bands:
        _route(band, True, 99)  # warm-up: kernels, the lobe table
        _route(band, False, 99)
        _, _, _, b_img = B.run_baseline(band, 16, 1024)
        named = {k: v.rc for k, v in named_pixels(b_img).items()}
        nz = np.nonzero(b_img.extra["A"] > 0)
        m = 8
        window = (int(max(nz[1].min() - m, 0)), int(max(nz[0].min() - m, 0)),
                  int(min(nz[1].max() + m + 1, 1024) - max(nz[1].min() - m, 0)),
                  int(min(nz[0].max() + m + 1, 1024) - max(nz[0].min() - m, 0)))
        ref, _ = B.reference(band, 32, 1024, window)
        print("| band | specular layer | seed | render CPU [s] | error hot spot | error body | error background |")
        for seed in (0, 1, 2):
            for spec in (False, True):
                sig, cpu = _route(band, spec, seed)
                e = B._errors(sig, ref, named)
                print(f"| {band} | {'closed form' if spec else 'rendered'} | {seed} | {cpu:.2f} | "
                      + " | ".join(f"{e[k]:.1e}" for k in B.CLASSES) + " |", flush=True)


if __name__ == "__main__":
    t = time.time()
    main(sys.argv[1:] or ["mwir", "lwir"])
    print(f"({time.time() - t:.0f} s wall)")
