"""Is the diffuse pass computable in closed form?  (a convex target under an environment that depends
only on the zenith angle.)  For the Sandford-Robertson diffuse lobe at b = 0 (f_d = rho_d / pi) the diffuse layer
of pixel p in bin k is

    L_d,k(p) = <(rho_d / pi) (tau E)_k(theta_n(x_s))>_s ,  E(lambda, theta_n) = int L_sky(lambda, z) cos+ dw

with E from `analytic.irradiance` (exact for the banded_sky profiles, interpolated in zenith) at the hit normals'
zenith angles, tau inside each bin's film response as the render does.  This compares it with the render's
Monte Carlo diffuse layer (the traced hits of `forward.TargetGeometry`).

    .venv/bin/python benchmarks/check_analytic_diffuse.py [--film 512] [--spp 64] [--bins 4]
"""
import argparse
import time
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis.forward import TargetGeometry, crop_of
from mitsuba_ir.physics.analytic import irradiance
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render.core import render_scene, scene_atmosphere
from mitsuba_ir.scene.builder import sky_profiles
from mitsuba_ir.scene.info import scene_info

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--film", type=int, default=512)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--bins", type=int, default=4)
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    for band in ("mwir", "lwir"):
        xml = SCENES / f"detec_{band}.xml"
        t0 = time.process_time()
        r = render_scene(xml, None, {"film_size": a.film}, spp=a.spp, bins=a.bins, seed=5)
        t_render = time.process_time() - t0
        img = r.image
        info = scene_info(xml, {"film_size": str(a.film)})
        atm = scene_atmosphere(info)
        t0 = time.process_time()
        g = TargetGeometry.from_image(img, n_sub=4)
        zen, lam_nm, rows = sky_profiles(atm, info.lo_m, info.hi_m)
        thetas = np.linspace(0.0, 180.0, 361)
        E = np.stack([irradiance(zen, np.asarray(rows), t) for t in thetas])  # (n_theta, n_lambda) per nm
        B = Bins(info.lo_m, info.hi_m, a.bins)
        fine, q = B.quadrature(atm.transmittance(B.grid_m))  # (K, n_fine)
        Ef = np.stack([np.interp(fine * 1e9, lam_nm, e) for e in E])  # (n_theta, n_fine)
        tauE = Ef @ q.T  # (n_theta, K)
        th_hit = np.degrees(np.arccos(np.clip(g.n[:, 2], -1, 1)))
        per_hit = np.stack([np.interp(th_hit, thetas, tauE[:, k]) for k in range(a.bins)])
        rho_d = float(info_rho(xml))
        model = g.pixel_mean(rho_d / np.pi * per_hit)
        t_model = time.process_time() - t0
        layer = crop_of(img, img.layers["diffuse"]).astype(float)
        cov = g.coverage()
        side_frac = g.pixel_mean(np.abs(g.n[:, 2]) < 0.05) / np.maximum(cov, 1e-12)
        cap_frac = g.pixel_mean(g.n[:, 2] < -0.95) / np.maximum(cov, 1e-12)
        for label, sel in (("all covered", cov > 0.999), ("side only", (cov > 0.999) & (side_frac > 0.999)),
                           ("bottom cap only", (cov > 0.999) & (cap_frac > 0.999))):
            if sel.sum() < 10:
                continue
            # ratio of the means (a mean of per-pixel ratios is biased by var/mean^2 of the noisy layer: +2 % here)
            mm, ml = model[:, sel].mean(axis=1), layer[:, sel].mean(axis=1)
            se = (model[:, sel] - layer[:, sel]).std(axis=1) / np.sqrt(sel.sum()) / ml
            scatter = (layer[:, sel] / model[:, sel]).std(axis=1)
            print(f"{band}, {label} ({int(sel.sum())} px): analytic / rendered diffuse - 1 per bin: "
                  f"{np.round(mm / ml - 1, 4)} (standard errors {np.round(se, 4)}; per-pixel scatter of the render "
                  f"{np.round(scatter, 3)})")
        print(f"{band}: render (all passes) {t_render:.1f} CPU s, analytic diffuse layer {t_model:.1f} CPU s "
              f"(ray tracing of the hits included)")


def info_rho(xml):
    from mitsuba_ir.scene.info import read_defaults

    return float(read_defaults(xml)["rho_diff"])


if __name__ == "__main__":
    main()
