"""What a frame sequence costs against one full render + camera (CPU seconds, one process, one run):
``python benchmarks/sequence_cost.py [FRAMES]`` (default 100 frames of both bands, the SequenceSpec defaults)."""
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.config.scenario import BAND_DETECTOR
from mitsuba_ir.render.core import render_scene


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    spec = Q.SequenceSpec(frames=n, check_frames=())
    with tempfile.TemporaryDirectory() as d:
        Q.run_sequence(Q.SequenceSpec(frames=2, check_frames=()), Path(d) / "warm")  # the kernel cache warm
        res = Q.run_sequence(spec, Path(d))
        cpu = res.cpu_s
        # the baseline: one full render + camera of each band at the same settings, with a frame's texture
        work = Path(d) / "work"
        np.save(work / "skin_b.npy", np.load(work / "skin.npy"))
        t0 = time.process_time()
        for band in spec.bands:
            img = render_scene(work / f"detec_{band}.xml", None, {"temperature_map": "skin_b.npy"}, spp=spec.spp,
                               bins=spec.bins, seed=9).image
            run_camera(img, BAND_DETECTOR[band], spec.integration_time_s, seed=9)
        base = time.process_time() - t0
    seq = cpu["render"] + cpu["frames"]
    print(f"{n} frames x {len(spec.bands)} bands: heating {cpu['heat']:.2f} s, one render per band "
          f"{cpu['render']:.2f} s, all frames {cpu['frames']:.3f} s ({cpu['frames'] / n / len(spec.bands) * 1e3:.2f} "
          f"ms per frame and band)")
    print(f"one full render + camera of both bands: {base:.2f} s")
    print(f"sequence (renders + frames) / baseline = {seq / base:.2f}; with the heating model {(seq + cpu['heat']) / base:.2f}")


if __name__ == "__main__":
    main()
