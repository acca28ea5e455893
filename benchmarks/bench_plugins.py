"""Accuracy and time of the plugin render checks (not a test; see docs/benchmarks.md).

Run:  .venv/bin/python benchmarks/bench_plugins.py
Prints, for the cold Lambertian cylinder under banded_sky (llvm_ad_spectral, 3x3 pixels),
the centre-pixel relative error against the exact projected-solid-angle sum and the render
time per spp setting, and the error of the blackbody cylinder against band_radiance.
"""
import math
import sys
import time
from pathlib import Path

import numpy as np

import mitsuba_ir
from mitsuba_ir.physics import radiometry as R

mitsuba_ir.register()  # libLLVM and the plugins, before Mitsuba is used
import mitsuba as mi  # noqa: E402

mi.set_variant("llvm_ad_spectral")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "plugins"))
import test_thermal_and_sky as T  # noqa: E402

vals = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
exp = np.sum(vals * T.vertical_projected_solid_angles(T.Z_EDGES)) / math.pi
print("| spp | centre-pixel rel. error | render time [s] |")
print("|---|---|---|")
for spp in (4096, 65536, 262144, 1048576):
    sc = T._scene(mi, 3400, 4200, vals, spp=spp)
    mi.render(sc)  # compile
    t0 = time.perf_counter()
    img = np.array(mi.render(sc, seed=1))
    dt = time.perf_counter() - t0
    print(f"| {spp} | {img[1, 1, 0] / 800 / exp - 1:+.2e} | {dt:.3f} |")

print()
print("| band | T [K] | GL nodes x 1 nm bins, 256 spp: rel. error vs band_radiance |")
print("|---|---|---|")
for (lo, hi), t in (((3400.0, 4200.0), 300.0), ((3400.0, 4200.0), 800.0), ((8500.0, 12000.0), 300.0), ((8500.0, 12000.0), 800.0)):
    x, w = np.polynomial.legendre.leggauss(8)
    lam = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
    w = 0.5 * (hi - lo) * w
    tot = sum(wi * np.array(mi.render(T._scene(mi, li - 0.5, li + 0.5, None, T=t, eps=1.0, rho_d=0.0, spp=256)))[1, 1, 0]
              for li, wi in zip(lam, w))
    print(f"| {lo:g}-{hi:g} nm | {t:g} | {tot / R.band_radiance(t, lo * 1e-9, hi * 1e-9) - 1:+.2e} |")
