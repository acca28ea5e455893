"""``mitsuba-ir retrieve --method thesis`` on two rendered bands, end to end (it runs the command line)."""
import numpy as np
import pytest

from mitsuba_ir.analysis import retrieval as RT


@pytest.mark.slow
def test_retrieve_cli_on_rendered_bands(tmp_path):
    """Both bands rendered (reduced), then `mitsuba-ir retrieve`: profile along the axis, summary.json, figure;
    the truth peaks at the spot pixel (800 K), and the blackbody estimator without atmosphere (case 1, two
    bands) underestimates it, as in the thesis' fig. 4.14."""
    import json
    import subprocess

    from tests._cli import EXE as exe
    for band in ("mwir", "lwir"):
        p = subprocess.run([str(exe), "-q", "render", f"detec_{band}", "-o", str(tmp_path / f"{band}.exr"),
                            "-D", "film_size=512", "--spp", "2", "--bins", "4"], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
    out = tmp_path / "ret"
    p = subprocess.run([str(exe), "retrieve", str(tmp_path / "mwir.exr"), str(tmp_path / "lwir.exr"), "--method", "thesis",
                        "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["true_temperature_at_peak_pixel_k"] == pytest.approx(800.0, abs=5.0) and s["peak_pixel_rc"] == [128, 128]
    assert s["apparent_peak_k"]["case1_two-band"] < 0.8 * 800.0
    assert np.isfinite(s["peak_temperature_k"]) and (out / "profile.png").stat().st_size > 5000
    rows = (out / "profile.csv").read_text().splitlines()
    assert rows[0].startswith("z_m,row,col,truth_k,t_eff_k,eps") and len(rows) > 20
    # the diagnosis: without the blur the same estimator recovers the spot (the thesis blamed the optics)
    from mitsuba_ir.io.spectral_exr import read

    im, il = read(tmp_path / "mwir.exr"), read(tmp_path / "lwir.exr")
    m1, m2 = RT.BandModel.from_image(im, "insb", 1.25e-4), RT.BandModel.from_image(il, "hgcdte", 1.25e-4)
    T, e = RT.fit_thesis(RT.unblurred_signal(im, m1)[128, 128], RT.unblurred_signal(il, m2)[128, 128], m1, m2, 3)
    assert float(T) == pytest.approx(800.0, rel=0.05) and float(e) == pytest.approx(0.5, abs=0.05)
    assert s["peak_temperature_k"] > float(T) + 100.0  # with the blur it overshoots, as in the thesis' fig. 4.12
    p = subprocess.run([str(exe), "retrieve", str(tmp_path / "lwir.exr"), str(tmp_path / "mwir.exr"), "-o", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "need an MWIR then an LWIR render" in p.stderr
