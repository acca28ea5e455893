"""Time versus error of the spectral render: wavelength strategy, spp, bins.

Run:  .venv/bin/python benchmarks/bench_render.py  [--quick]
Prints markdown tables (docs/benchmarks.md keeps the measured output).

Reference: the analytic at-aperture radiance of the uniform-temperature (300 K and
800 K) DETEC target with b = 0 (mitsuba_ir.physics.analytic): every fully covered side
pixel has the same expected radiance, so the pixel-to-pixel scatter is the noise
and the mean's offset is the bias.  Errors are relative, of FPA pixels
(oversampling^2 render pixels averaged).
"""
import argparse
import sys
import time

import numpy as np

sys.path.insert(0, ".")
from mitsuba_ir.physics import analytic as an
from mitsuba_ir.physics import atmosphere as am
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render import core as rd
from mitsuba_ir.render.core import render_scene

EL = 61.6501055


def side_reference(atm, T, rs, rdf, B):
    zen = atm.incident_zenith_deg

    def surf(l):
        prof = np.array([atm.incident_radiance(l, k) for k in range(len(zen))])
        E = an.irradiance(zen, prof, 90.0)
        Ls = an.profile_at(an.specular_zenith_deg(EL, 90.0), zen, prof)[0]
        return an.at_aperture_radiance(l, atm.transmittance(l), an.lambertian_surface_radiance(l, T, rs, rdf, E, Ls),
                                       atm.path_radiance(l, "target")) * 1e-9
    return B.mean(surf)


def side_pixels(img, os_):
    """FPA-pixel means of the fully covered side region: (K, n) array."""
    A = img.extra["A"]
    S = img.radiance
    n = A.shape[0] // os_
    Af = A[: n * os_, : n * os_].reshape(n, os_, n, os_).mean(axis=(1, 3))
    Sf = S[:, : n * os_, : n * os_].reshape(S.shape[0], n, os_, n, os_).mean(axis=(2, 4))
    ys, xs = np.nonzero(Af > 0.99999)
    # side: the upper rows of the covered region (the cap is at the bottom of the image)
    ymax = ys.min() + int(0.6 * (ys.max() - ys.min()))
    sel = ys <= ymax
    return Sf[:, ys[sel], xs[sel]]


def run(band, spp, K, os_, T=300.0, strategy="per-bin"):
    atm = am.default()
    ov = {"film_size": 256 * os_, "peak_temperature": T, "body_temperature": T}
    t = time.perf_counter()
    if strategy == "per-bin":
        r = render_scene(f"mitsuba_ir/scene/shipped/detec_{band}.xml", None, ov, spp=spp, bins=K)
        img = r.image
    else:
        img = single_pass(band, spp, K, ov)
    dt = time.perf_counter() - t
    B = Bins(img.attrs["mitsubaIR.bandLo_m"] and float(img.attrs["mitsubaIR.bandLo_m"]),
             float(img.attrs["mitsubaIR.bandHi_m"]), K)
    ref = side_reference(atm, T, 0.2, 0.3, B)
    px = side_pixels(img, os_)
    rel = px / ref[:, None] - 1
    band_px = (px * B.width_m).sum(0) / (ref * B.width_m).sum() - 1
    return dict(band=band, spp=spp, K=K, os=os_, T=T, strategy=strategy, seconds=dt,
                bin_noise=float(np.std(rel, axis=1).mean()), bin_bias=float(np.abs(rel.mean(1)).max()),
                band_noise=float(np.std(band_px)), band_bias=float(band_px.mean()), n=px.shape[1])


def single_pass(band, spp, K, ov):
    """All K bins as channels of one specfilm per pass (each path carries 4 wavelengths
    drawn from the whole band)."""
    import mitsuba as mi

    from mitsuba_ir.scene.info import scene_info

    xml = f"mitsuba_ir/scene/shipped/detec_{band}.xml"
    ov = {k: str(v) for k, v in ov.items()}
    info = scene_info(xml, ov)
    atm = am.default()
    B = Bins(info.lo_m, info.hi_m, K)
    mi.set_variant("llvm_ad_spectral")
    scene = mi.load_file(xml, parallel=False, **ov)
    base = rd._sensor_transform(mi, scene.sensors()[0])
    size = info.film_size
    g = B.grid_m * 1e9
    W = B.weights
    tau = atm.transmittance(B.grid_m)
    cov_int = mi.load_dict({"type": "target_path", "mode": "coverage"})
    probe = rd._make_sensor(mi, base, size, None, g, W[0], 1, 0.5, 1e4)
    crop = rd._crop_window(rd._render(mi, scene, probe, cov_int, 1, 0), 8, size)
    cs = rd._make_sensor(mi, base, size, crop, g, W[0], spp, 0.5, 1e4)
    alpha_c = rd._render(mi, scene, cs, cov_int, max(4 * spp, 64), 1) / np.trapezoid(W[0], g)
    film = {"type": "specfilm", "width": size, "height": size, "rfilter": {"type": "box"},
            "crop_offset_x": crop[0], "crop_offset_y": crop[1], "crop_width": crop[2], "crop_height": crop[3]}
    for k in range(K):
        film[f"b{k:02d}"] = {"type": "regular", "wavelength_min": g[0], "wavelength_max": g[-1],
                             "values": ", ".join(f"{v:.9g}" for v in W[k] * tau)}
    s = mi.load_dict({"type": "orthographic", "to_world": base, "near_clip": 0.5, "far_clip": 1e4,
                      "sampler": {"type": "independent", "sample_count": spp}, "film": film})
    tot = 0
    for i, props in enumerate(({"mode": "emission", "max_depth": 1}, {"mode": "reflection", "lobes": "diffuse"},
                               {"mode": "reflection", "lobes": "specular"})):
        img = np.array(mi.render(scene, sensor=s, integrator=mi.load_dict({"type": "target_path", **props}),
                                 spp=spp, seed=7 + i), dtype=float)
        tot = tot + np.moveaxis(img, -1, 0) / (B.width_m * 1e9)
    lp_t = B.mean(lambda l: am.per_nm(atm.path_radiance(l, "target")))
    lp_s = B.mean(lambda l: am.per_nm(atm.path_radiance(l, "space")))
    alpha = np.zeros((size, size))
    x0, y0, w, h = crop
    alpha[y0:y0 + h, x0:x0 + w] = alpha_c
    S = np.zeros((K, size, size))
    S[:, y0:y0 + h, x0:x0 + w] = tot
    S += alpha[None] * lp_t[:, None, None] + (1 - alpha[None]) * lp_s[:, None, None]
    from mitsuba_ir.io.spectral_exr import SpectralImage
    return SpectralImage(B.centers_m, {"": S}, {"A": alpha},
                         {"mitsubaIR.bandLo_m": f"{info.lo_m}", "mitsubaIR.bandHi_m": f"{info.hi_m}"})


def table(rows, title):
    print(f"\n#### {title}\n")
    print("| band | strategy | T [K] | K bins | spp | oversampling | time [s] | per-bin noise | per-bin bias (max) | band noise | band bias |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['band']} | {r['strategy']} | {r['T']:g} | {r['K']} | {r['spp']} | {r['os']} | {r['seconds']:.2f} | "
              f"{r['bin_noise']:.2e} | {r['bin_bias']:.1e} | {r['band_noise']:.2e} | {r['band_bias']:+.1e} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    run("mwir", 4, 4, 1)  # warm-up (kernel compiles)
    rows = []
    for band in ("mwir", "lwir"):
        for strat in ("single-pass", "per-bin"):
            rows.append(run(band, 16, 16, 4, strategy=strat))
    table(rows, "Wavelength strategy (16 bins, 16 spp, oversampling 4, 300 K body)")
    rows = []
    for band in ("mwir", "lwir"):
        for spp in ((4, 16) if a.quick else (4, 16, 64, 256)):
            rows.append(run(band, spp, 16, 4))
    table(rows, "Samples per pixel (per-bin passes, 16 bins, oversampling 4)")
    rows = []
    for band in ("mwir", "lwir"):
        for K in ((4, 16) if a.quick else (4, 8, 16, 32)):
            rows.append(run(band, 16, K, 4))
    table(rows, "Bins (per-bin passes, 16 spp, oversampling 4)")
    rows = []
    for os_ in ((1, 4) if a.quick else (1, 2, 4, 8)):
        rows.append(run("mwir", 16, 16, os_))
    table(rows, "Oversampling (MWIR, 16 bins, 16 spp): render cost; FPA-pixel noise")
