"""The thesis' own method in NumPy, for comparison only (the benchmark's baseline; `mitsuba_ir.analysis.baseline`).

Run:  .venv/bin/python benchmarks/bench_thesis_numpy.py [mwir|lwir]
Prints the CPU seconds of the radiance step (analytic cylinder, closed-form emission, diffuse and mirror-specular
radiance, one ray per render pixel on the 1024^2 grid, 16 bins) and of the camera step (every bin blurred on the
2x padded full frame in float64 with the 2-D closed-form MTF, QE, FPA sums), and the signal at the named pixels.
`mitsuba-ir bench` runs the same baseline beside the render + camera route and reports both errors.
"""
import sys
import time

import mitsuba_ir  # noqa: E402
from mitsuba_ir.analysis.baseline import thesis_camera_signal, thesis_radiance
from mitsuba_ir.analysis.bench import DETECTOR, TAU_S
from mitsuba_ir.camera.pixels import named_pixels

mitsuba_ir.register()  # the plugins, before any scene is loaded through Mitsuba


def main(band="mwir"):
    t0 = time.process_time()
    img = thesis_radiance(band)
    t1 = time.process_time()
    sig = thesis_camera_signal(img, DETECTOR[band], TAU_S)
    t2 = time.process_time()
    print(f"{band}: radiance {t1 - t0:.2f} CPU s, camera {t2 - t1:.2f} CPU s, total {t2 - t0:.2f} CPU s")
    for name, px in named_pixels(img).items():
        print(f"  {name:10s} {px.rc}: {sig[px.rc]:.6g} e- at {TAU_S:g} s")


if __name__ == "__main__":
    main(*sys.argv[1:2])
