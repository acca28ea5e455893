"""Camera stage: the default crop path, the full-frame NumPy path and the differentiable Dr.Jit path on the same
render (not a test; see docs/benchmarks.md).

Run:  .venv/bin/mitsuba-ir -q render detec_mwir -o /tmp/m.exr --spp 4
      .venv/bin/python benchmarks/bench_camera.py /tmp/m.exr
Prints CPU and wall seconds and the peak memory above the loaded EXR (tracemalloc) of run_camera for each path
(alternating, twice), and the largest relative difference of signal, photon flux and SNR over all FPA pixels
against the Dr.Jit path and against a float64 full-frame blur with 2x and 4x zero padding.
"""
import sys
import time
import tracemalloc

import numpy as np

import mitsuba_ir  # noqa: E402
from mitsuba_ir.analysis.baseline import thesis_camera_signal
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.io.spectral_exr import read

mitsuba_ir.register()  # the plugins, before any scene is loaded through Mitsuba

PATHS = {"crop": dict(), "full frame": dict(full_frame=True), "Dr.Jit": dict(fast=False)}


def reference(img, det_name, tau, pad_factor):
    """float64 full-frame blur with closed-form 2-D MTFs on a pad_factor x zero-padded frame (the thesis' route,
    :func:`mitsuba_ir.analysis.baseline.thesis_camera_signal`)."""
    return thesis_camera_signal(img, det_name, tau, pad_factor=pad_factor)


def main(path):
    img = read(path)
    img.radiance  # noqa: B018  (stack the layer before timing)
    det = "insb" if img.attrs.get("mitsubaIR.band") == "mwir" else "hgcdte"
    res = {}
    print("| path | CPU [s] | wall [s] | peak memory above the EXR [MB] |")
    print("|---|---|---|---|")
    for _ in range(2):
        for name, kw in PATHS.items():
            tracemalloc.start()
            t, w = time.process_time(), time.perf_counter()
            res[name] = run_camera(img, det, 1e-3, **kw)
            c, wall = time.process_time() - t, time.perf_counter() - w
            peak = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
            print(f"| {name} | {c:.2f} | {wall:.2f} | {peak:.0f} |", flush=True)
    for other in ("full frame", "Dr.Jit"):
        for k in ("signal_e", "photon_flux", "snr"):
            d = np.max(np.abs(getattr(res["crop"], k) / getattr(res[other], k) - 1))
            print(f"crop vs {other}: max relative difference {k}: {d:.2e}")
    r2, r4 = reference(img, det, 1e-3, 2), reference(img, det, 1e-3, 4)
    for name in PATHS:
        print(f"{name} vs float64 2x padding: {np.max(np.abs(res[name].signal_e / r2 - 1)):.2e}; "
              f"vs 4x padding: {np.max(np.abs(res[name].signal_e / r4 - 1)):.2e}")
    print(f"2x vs 4x padding (float64): {np.max(np.abs(r2 / r4 - 1)):.2e}")


if __name__ == "__main__":
    main(sys.argv[1])
