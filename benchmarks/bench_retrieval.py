"""Hot-spot retrieval: error against the truth (and the Cramer-Rao bound) for the parametric, inverse and thesis
estimators as noise (integration time), turbulence (r0), reflectivity and a 5 % error in the assumed tau_atm or
path radiance change.  Reduced scenario (film 512^2, oversampling 2, 4 bins, 4 spp) so that the
whole table takes minutes on 2 cores; one seeded noise draw per row.

    .venv/bin/python benchmarks/bench_retrieval.py [--out docs/retrieval_study.csv]

Prints a Markdown table (kept in docs/retrieval.md) and writes the CSV.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis import inversion as I
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.render.core import render_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def renders(tmp, rho_spec, rho_diff):
    out = []
    for band in ("mwir", "lwir"):
        r = render_scene(SCENES / f"detec_{band}.xml", Path(tmp) / f"{band}_{rho_spec}_{rho_diff}.exr",
                         {"film_size": 512, "rho_spec": rho_spec, "rho_diff": rho_diff}, spp=4, bins=4, seed=7)
        out.append(r.image)
    return out


def row(label, imgs, tau=1.25e-4, sc=DEFAULT, tau_scale=1.0, path_scale=1.0):
    rec = {"case": label}
    for method in ("parametric", "inverse"):
        t0 = time.process_time()
        res = I.run(*imgs, method=method, integration_time_s=tau, seed=0, scenario=sc, tau_scale=tau_scale,
                    path_scale=path_scale, crb=(method == "parametric"))
        s = res.summary
        rec[f"{method}_peak_k"] = s["peak_temperature_k"]
        rec[f"{method}_sigma_k"] = s["peak_temperature_uncertainty_k"]
        rec[f"{method}_rms_k"] = s["rms_error_along_axis_k"]
        rec[f"{method}_eps"] = s["emissivity"]
        rec[f"{method}_cpu_s"] = time.process_time() - t0
        rec["thesis_peak_k"] = s["thesis_peak_t_eff_k"]
        rec["thesis_rms_k"] = s["thesis_rms_error_along_axis_k"]
        if "crb_peak_temperature_k" in s:
            rec["crb_k"] = s["crb_peak_temperature_k"]
    print(" | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in rec.values()), flush=True)
    return rec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path("docs/retrieval_study.csv"))
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = renders(tmp, 0.2, 0.3)
        for tau in (3.125e-5, 6.25e-5, 1.25e-4, 2.5e-4, 5e-4):
            rows.append(row(f"tau_int {tau * 1e3:g} ms", base, tau=tau))
        for r0 in (0.05, 0.1, 0.5):
            rows.append(row(f"r0 {r0:g} m", base, sc=dataclasses.replace(DEFAULT, r0_m=r0)))
        for rs, rd in ((0.0, 0.0), (0.1, 0.1), (0.4, 0.4)):
            sc = dataclasses.replace(DEFAULT, rho_spec=rs, rho_diff=rd)
            rows.append(row(f"rho_spec {rs:g}, rho_diff {rd:g}", renders(tmp, rs, rd), sc=sc))
        for ts, ps in ((0.95, 1.0), (1.05, 1.0), (1.0, 0.95), (1.0, 1.05)):
            rows.append(row(f"assumed tau_atm x{ts:g}, path x{ps:g}", base, tau_scale=ts, path_scale=ps))
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        w.writerows(rows)
    print("\n| case | parametric peak [K] (1-sigma) | CRB [K] | parametric RMS [K] | inverse peak [K] (1-sigma) | "
          "inverse RMS [K] | thesis peak T_eff [K] | thesis RMS [K] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        crb = f"{r['crb_k']:.2f}" if "crb_k" in r else "-"
        print(f"| {r['case']} | {r['parametric_peak_k']:.1f} ({r['parametric_sigma_k']:.2f}) | {crb} | "
              f"{r['parametric_rms_k']:.1f} | {r['inverse_peak_k']:.1f} ({r['inverse_sigma_k']:.1f}) | "
              f"{r['inverse_rms_k']:.1f} | {r['thesis_peak_k']:.0f} | {r['thesis_rms_k']:.0f} |")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
