"""``mitsuba-ir camera --full-well`` reaches the camera model (a planted fault's check; it runs the command line)."""
import subprocess

import numpy as np
import pytest

from tests._cli import EXE


@pytest.mark.slow
def test_camera_full_well_option_is_used(tmp_path, small_mwir_render):
    """`camera --full-well W` with W below the brightest pixel's charge: that pixel flagged and clipped in the EXR,
    the header's count equal to the channel's, one warning line (the option once fell back to the default well)."""
    import OpenEXR

    from mitsuba_ir.camera.pipeline import run_camera

    r = small_mwir_render
    sig = run_camera(r.image, "insb", 1e-4).signal_e
    fw = float(sig.max()) / 1.5
    p = subprocess.run([str(EXE), "-q", "camera", str(r.path), "--integration-time", "1e-4",
                        "--full-well", repr(fw), "-o", str(tmp_path / "c.exr")], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert "saturate" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    with OpenEXR.File(str(tmp_path / "c.exr")) as f:
        n_sat = int(f.header()["mitsubaIR.saturated_pixels"])
        sat = np.asarray(f.channels()["saturated"].pixels)
        frame = np.asarray(f.channels()["frame"].pixels)
    assert n_sat == int(np.count_nonzero(sat)) >= 1
    assert sat[np.unravel_index(int(np.argmax(sig)), sig.shape)] > 0
    assert frame.max() <= fw * (1 + 1e-6)
