"""A sequence's line-of-sight jitter from a PSD, and its real cameras: the frames' offsets are the exposure averages
of one record, with the variance of the PSD's between-frame part (camera/temporal.jitter_split) and the
frame-to-frame correlation of its closed form, int S sinc^2(f tau) cos(2 pi f dt) df / int S sinc^2(f tau) df; the
spec refuses a PSD beside a white rms, names a bad file, and refuses a camera preset it cannot use."""
from __future__ import annotations

import types

import numpy as np
import pytest

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.camera.temporal import jitter_split


@pytest.fixture
def psd(tmp_path):
    p = tmp_path / "psd.csv"
    p.write_text("frequency_hz,psd_rad2_per_hz\n0,1e-13\n150,1e-13\n250,0\n")
    return p


def test_frame_offsets_have_the_between_frame_variance_and_correlation(psd):
    tau, n, dwell = 1e-3, 4000, 8.0  # frames 2 ms apart
    spec = Q.SequenceSpec(frames=n, dwell_s=dwell, integration_time_s=tau, los_jitter_psd=str(psd))
    image = types.SimpleNamespace(header=types.SimpleNamespace(range_m=10e3, object_plane_pixel_m=0.02))
    px_per_rad = 10e3 / 0.02
    sh = np.concatenate([Q.los_shifts(Q.SequenceSpec(**{**spec.__dict__, "seed": k}), None, image) for k in range(6)])
    f, s = [0.0, 150.0, 250.0], [1e-13, 1e-13, 0.0]
    _, between = jitter_split(f, s, tau)
    assert np.var(sh) == pytest.approx(between * px_per_rad**2, rel=0.06)
    g = np.linspace(0, 250, 200001)
    w = np.interp(g, f, s) * np.sinc(g * tau) ** 2
    rho = np.trapezoid(w * np.cos(2 * np.pi * g * dwell / n), g) / np.trapezoid(w, g)
    for part in np.split(sh, 6):
        for axis in (0, 1):
            x = part[:, axis] - part[:, axis].mean()
            assert np.dot(x[1:], x[:-1]) / np.dot(x, x) == pytest.approx(rho, abs=0.03)
    # the two axes independent; the same seed the same record
    assert abs(np.corrcoef(sh[:, 0], sh[:, 1])[0, 1]) < 0.05
    np.testing.assert_array_equal(Q.los_shifts(spec, None, image), Q.los_shifts(spec, None, image))


def test_the_spec_refuses_a_psd_beside_a_white_rms_and_names_a_bad_file(psd, tmp_path):
    with pytest.raises(ValueError, match="give one of them"):
        Q.SequenceSpec(los_jitter_psd=str(psd), los_jitter_urad=2.0).validate()
    with pytest.raises(ValueError, match="los_jitter_psd: jitter PSD file .* does not exist"):
        Q.SequenceSpec(los_jitter_psd=str(tmp_path / "nope.csv")).validate()
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,psd_rad2_per_hz\n10,1\n5,1\n")
    with pytest.raises(ValueError, match="strictly increasing"):
        Q.SequenceSpec(los_jitter_psd=str(bad)).validate()
    # a spec file's PSD path is relative to the spec's folder
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "psd.csv").write_text(psd.read_text())
    (tmp_path / "sub" / "seq.yaml").write_text("los_jitter_psd: psd.csv\nframes: 10\n")
    spec = Q.load_spec(tmp_path / "sub" / "seq.yaml")
    assert spec.motion().jitter_psd_hz == (0.0, 150.0, 250.0)


@pytest.mark.parametrize("presets, match", [({"mwir": "nosuch"}, "unknown camera preset"),
                                            ({"mwir": "ideal"}, "no ADC and NUC"),
                                            ({"lwir": "lwir_mct_14bit"}, "not among the bands")])
def test_the_spec_refuses_a_preset_it_cannot_use(presets, match):
    with pytest.raises(ValueError, match=match):
        Q.load_spec({"bands": ["mwir"], "estimate_every": 0, "presets": presets})
