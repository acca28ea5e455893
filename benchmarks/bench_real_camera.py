"""The real camera's cost: ``run_camera`` on the default MWIR render, the thesis' ideal array against a real one
with everything on (the ``mwir_insb_14bit`` preset: fixed pattern, 14-bit ADC, two-point NUC from 2 x 16 blackbody
frames, bad-pixel replacement, AGC), in one process, CPU seconds best of ``REPEAT``: a calibrated camera (its NUC
table kept, as a camera keeps it) and its first frame (which calibrates it).

Run from the repository root:  .venv/bin/python benchmarks/bench_real_camera.py
"""
import dataclasses
import os
import tempfile
import time

from mitsuba_ir.camera import nuc
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.config.readout import preset
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.render.core import render_scene

REPEAT = 3


def best_cpu(fn) -> float:
    out = []
    for _ in range(REPEAT):
        t0 = time.process_time()
        fn()
        out.append(time.process_time() - t0)
    return min(out)


def main() -> None:
    img = render_scene("mitsuba_ir/scene/shipped/detec_mwir.xml").image
    p = preset("mwir_insb_14bit")
    sc = dataclasses.replace(DEFAULT, **p.scenario)
    ideal = best_cpu(lambda: run_camera(img, "insb", 1e-3, scenario=sc))
    real = best_cpu(lambda: run_camera(img, "insb", 1e-3, scenario=sc, readout=p.readout, output_level="dn"))

    def first_frame():  # the first frame of a camera calibrates it: a fresh cache, in the process and on disk
        os.environ["MITSUBA_IR_CACHE"] = tempfile.mkdtemp()
        nuc._CALIBRATED.clear()
        run_camera(img, "insb", 1e-3, scenario=sc, readout=p.readout, output_level="dn")

    first = best_cpu(first_frame)
    # the calibration's two views alone: drawn from their moments, and as 2 x n frames drawn one by one
    cam = CameraModel.for_image(img, "insb", 1e-3, sc, readout=p.readout)
    band, shape, n = img.header.band_m, (256, 256), p.readout.nuc_frames
    fp = cam.fixed_pattern(shape)
    views = {exact: best_cpu(lambda exact=exact: [nuc.averaged_frames(cam, nuc.flat_field_signal_e(cam, band, t), shape,
                                                                     n, 0, fp, exact=exact)
                                                 for t in p.readout.nuc_temperatures_k])
             for exact in (False, True)}
    print(f"ideal array: {ideal:.3f} CPU s; real array (everything on), calibrated: {real:.3f} CPU s, ratio "
          f"{real / ideal:.3f}; its first frame (the NUC's calibration): {first:.3f} CPU s, ratio {first / ideal:.3f}; "
          f"the two views alone: from their moments {views[False]:.3f} CPU s, {2 * n} frames drawn "
          f"{views[True]:.3f} CPU s")

if __name__ == "__main__":
    main()
