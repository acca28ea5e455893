"""The moving line of sight's cost: ``run_camera`` on the default MWIR render, still against a smear, a jitter PSD
and a rolling shutter (a rate along the rows; down the columns), in one process, CPU seconds best of ``REPEAT``.

Run from the repository root:  .venv/bin/python benchmarks/bench_motion.py
"""
import time

from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.render.core import render_scene

REPEAT = 3
CASES = {"still": None, "smear 40 mrad/s": Motion((0.04, 0.0)),
         "jitter PSD (flat to 500 Hz)": Motion(jitter_psd_hz=(0.0, 500.0, 2000.0), jitter_psd_rad2_hz=(1e-14, 1e-14, 0.0)),
         "rolling shutter, rate along the rows": Motion((0.01, 0.0), row_time_s=2e-5),
         "rolling shutter, rate down the columns": Motion((0.0, 0.01), row_time_s=2e-5)}


def main() -> None:
    img = render_scene("mitsuba_ir/scene/shipped/detec_mwir.xml").image
    run_camera(img, "insb", 1e-3)  # warm
    base = None
    for name, m in CASES.items():
        best = float("inf")
        for _ in range(REPEAT):
            t0 = time.process_time()
            run_camera(img, "insb", 1e-3, motion=m)
            best = min(best, time.process_time() - t0)
        base = base or best
        print(f"{name}: {best:.3f} CPU s, {best / base:.2f}x")


if __name__ == "__main__":
    main()
