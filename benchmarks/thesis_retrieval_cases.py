"""The thesis' retrieval figures on our data (figs. 4.12-4.16, section 4.3): the two-band T_eff and total
reflectance 1 - eps' at the spot for several reflectivities, and the apparent temperatures of cases 1-3 for the
blackbody target (rho_spec = rho_diff = 0) that figs. 4.14-4.16 use.  The default geometry (the 3-D missile) and
the thesis' flat target plane (its section 3.1.2; the other --thesis switches off), 1024^2 renders, 16 bins,
16 spp, 0.125 ms, one seeded noise draw.

    .venv/bin/python benchmarks/thesis_retrieval_cases.py
"""
import tempfile
import warnings
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis.retrieval import retrieve
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.scene.builder import write_flat_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"
THESIS = {"case1_two-band": 405, "case2_two-band": 505, "case2_mwir": 665, "case2_lwir": 475,
          "case3_two-band": 490, "case3_mwir": 660, "case3_lwir": 455}


def main():
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("3-D missile", rs, rd) for rs, rd in ((0.0, 0.0), (0.2, 0.3), (0.4, 0.4))]
        cases += [("flat target plane", rs, rd) for rs, rd in ((0.0, 0.0), (0.2, 0.3), (0.4, 0.4))]
        for geo, rs, rd in cases:
            xml = {b: (write_flat_scene(Path(tmp) / "flat", b) if geo.startswith("flat") else SCENES / f"detec_{b}.xml")
                   for b in ("mwir", "lwir")}
            imgs = [render_scene(xml[b], Path(tmp) / f"{b}.exr",
                                 {"rho_spec": rs, "rho_diff": rd}, spp=16, bins=16, seed=3).image for b in ("mwir", "lwir")]
            res = retrieve(*imgs, integration_time_s=1.25e-4, case=3)
            s = res.summary
            i0 = int(np.argmin(np.abs(res.z_m)))
            body = np.abs(res.z_m) > 1.0
            print(f"{geo}, rho_spec {rs}, rho_diff {rd}: T_eff at the spot {s['peak_temperature_k']:.0f} K, max along the axis "
                  f"{np.nanmax(res.t_eff_k):.0f} K (truth {s['true_temperature_at_peak_pixel_k']:.0f} K); "
                  f"total reflectance 1 - eps' at the spot {1 - res.eps[i0]:.2f} (truth {rs + rd:.2f}); "
                  f"body T_eff {np.nanmedian(res.t_eff_k[body]):.0f} K")
            if rs == 0 and rd == 0:
                for k, v in s["apparent_peak_k"].items():
                    print(f"   apparent peak {k}: {v:.0f} K" + (f"   (thesis {THESIS[k]} K)" if k in THESIS else ""))


if __name__ == "__main__":
    main()
