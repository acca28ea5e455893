"""Coverage of the per-frame parametric retrieval's stated 1-sigma on a moving sequence (docs/moving.md).

Runs a small moving sequence (10 frames over 3 s, a target climbing at constant range and the range opening, the
shipped atmosphere, 2 spp, 2 bins, oversampling 1; per-frame retrievals on frames 5 and 10) for each seed (the
renders' and the frames' noise), and prints each estimate's (est - truth) / sigma and the pooled 1- and 2-sigma
coverage (68 % and 95 % if the sigma holds).

    python benchmarks/sequence_coverage.py [--seeds 12] [--lag-s 0.001] [--bias-urad 4 -3] [--still]
"""
import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

SPEC = dict(frames=10, dwell_s=3.0, dt_s=0.1, spacing_m=0.02, length_m=0.6, spp=2, bins=2, oversampling=1,
            check_frames=(-1,), estimate_every=5, estimate_methods=("parametric",), atmosphere="shipped",
            trajectory={"range_m": [15794.27, 16300.0], "target_altitude_m": [13900.0, 14400.0]})


def main(argv=None):
    from mitsuba_ir.analysis import sequence as Q

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=12)
    ap.add_argument("--lag-s", type=float, default=0.0)
    ap.add_argument("--bias-urad", type=float, nargs=2, default=(0.0, 0.0))
    ap.add_argument("--still", action="store_true", help="no trajectory: the scenario's engagement")
    a = ap.parse_args(argv)
    z, t0 = [], time.process_time()
    print("| seed | frame | truth [K] | estimate [K] | sigma [K] | (est - truth) / sigma | chi^2/dof |\n|---|---|---|---|---|---|---|")
    for seed in range(a.seeds):
        base = {k: v for k, v in SPEC.items() if not (a.still and k in ("trajectory", "atmosphere"))}
        spec = Q.load_spec({**base, "seed": seed, "tracking_lag_s": a.lag_s, "tracking_bias_urad": list(a.bias_urad)})
        with tempfile.TemporaryDirectory() as d, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = Q.run_sequence(spec, Path(d))
        p = res.estimates.parametric
        for j, i in enumerate(res.estimates.frames):
            truth = float(res.peak_temperature_k[i])
            est, sig = float(p["peak_temperature_k"][j]), float(p["peak_sigma_k"][j])
            z.append((est - truth) / sig)
            print(f"| {seed} | {i} | {truth:.1f} | {est:.1f} | {sig:.2f} | {z[-1]:+.2f} | {p['chi2_per_dof'][j]:.3f} |")
    z = np.abs(np.array(z))
    print(f"\n{len(z)} estimates: within 1 sigma {np.mean(z <= 1):.0%}, within 2 sigma {np.mean(z <= 2):.0%}, "
          f"mean |z| {z.mean():.2f} (Gaussian: 68 %, 95 %, 0.80); {time.process_time() - t0:.0f} CPU s")


if __name__ == "__main__":
    main()
