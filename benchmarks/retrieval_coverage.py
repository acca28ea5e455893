"""Coverage of the retrievals' stated uncertainty on hot-spot cases (docs/retrieval.md, "Error bars that hold").

Renders each case (``-D peak_temperature``, ``sigma``; 4 spp, 4 bins, FILM^2) for each render seed, then retrieves
N seeded noisy frame pairs per render (``mitsuba_ir.analysis.inversion.coverage``) and prints one markdown row per
case: mean error / scatter, the mean stated sigma and its terms, mean |err| / sigma, 1- and 2-sigma coverage; and the
pooled row.

    python benchmarks/retrieval_coverage.py [--film 512] [--draws 10] [--renders 1] [--method parametric|inverse]
                                            PEAK_K:SIGMA_M:T_INT_S ...
"""
import argparse
import time
import warnings


def main(argv=None):
    from mitsuba_ir.analysis.inversion.coverage import coverage, pooled
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.shipped import HERE

    ap = argparse.ArgumentParser()
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--film", type=int, default=512)
    ap.add_argument("--draws", type=int, default=10)
    ap.add_argument("--renders", type=int, default=1)
    ap.add_argument("--method", default="parametric")
    a = ap.parse_args(argv)
    print(f"| peak, spot sigma | t_int | error (mean / scatter) [K] | stated sigma [K] (camera / misfit / render MC / "
          f"quadrature) | mean abs(err)/sigma | within 1 / 2 sigma | CPU s |  ({a.method}, {a.film}^2, 4 spp, 4 bins, "
          f"{a.renders} render(s) x {a.draws} draws)\n|---|---|---|---|---|---|---|")
    results = []
    for case in a.cases:
        peak, sigma, tint = (float(v) for v in case.split(":"))
        t0 = time.process_time()
        per = []
        for r in range(a.renders):
            imgs = [render_scene(HERE / f"detec_{b}.xml", None, {"film_size": a.film, "peak_temperature": peak,
                                                                "sigma": sigma}, spp=4, bins=4, seed=31 + 7 * r).image
                    for b in ("mwir", "lwir")]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                per.append(coverage(*imgs, a.draws, tint, a.method, seed=500 + 100 * r))
        c = pooled(per, f"{peak:g} K, {sigma:g} m")
        results.append(c)
        s = c.summary()
        t = s.get("mean_terms_k", {})
        terms = " / ".join(f"{t[k]:.3f}" for k in ("camera_noise", "model_misfit", "render_monte_carlo", "quadrature")) \
            if t else "posterior"
        print(f"| {peak:g} K, {sigma:g} m | {tint * 1e3:g} ms | {s['mean_error_k']:+.3f} / {s['scatter_k']:.3f} | "
              f"{s['mean_stated_sigma_k']:.3f} ({terms}) | {s['mean_abs_error_over_sigma']:.2f} | "
              f"{100 * s['within_1_sigma']:.0f} / {100 * s['within_2_sigma']:.0f} % | {time.process_time() - t0:.0f} |",
              flush=True)
    s = pooled(results).summary()
    print(f"| pooled ({s['draws']} draws) | | {s['mean_error_k']:+.3f} / {s['scatter_k']:.3f} | "
          f"{s['mean_stated_sigma_k']:.3f} | {s['mean_abs_error_over_sigma']:.2f} | {100 * s['within_1_sigma']:.0f} / "
          f"{100 * s['within_2_sigma']:.0f} % | |")


if __name__ == "__main__":
    main()
