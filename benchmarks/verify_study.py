"""The study's linear reuse against independent full simulations at the default resolution (64 spp,
16 bins, oversampling 4): render each configuration, run the camera, compare every FPA pixel's SNR.

Run from the repository root:  .venv/bin/python benchmarks/verify_study.py   (about 25 s per configuration)
Uses (and fills) the render cache of out/bench_study (benchmarks/bench_study.py).
"""
from mitsuba_ir.analysis.study import Study, verify

CONFIGS = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.5, 0.5), (0.3, 0.0), (0.2, 0.3)]


def main() -> None:
    st = Study("out/bench_study/cache")
    worst = 0.0
    for band, det in (("mwir", "insb"), ("lwir", "hgcdte")):
        for r in verify(st, CONFIGS, bands=((band, det),)):
            worst = max(worst, r["max_rel_snr_diff"])
            print(f"{band} rho_s {r['rho_spec']:.1f} rho_d {r['rho_diff']:.1f} tau {r['integration_time_s']:g} s: "
                  f"max |SNR_study / SNR_full - 1| over {r['pixels']} pixels = {r['max_rel_snr_diff']:.2e}")
    print(f"worst: {worst:.2e}")


if __name__ == "__main__":
    main()
