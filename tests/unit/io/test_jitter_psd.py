"""The jitter PSD's CSV reader: nodes read as written (comments skipped), and a missing file, a missing column or a
value that is not a number refused naming the file."""
from __future__ import annotations

import pytest

from mitsuba_ir.camera.temporal import psd_variance
from mitsuba_ir.io.jitter_psd import read_jitter_psd


def test_reads_the_nodes_and_their_variance(tmp_path):
    p = tmp_path / "psd.csv"
    p.write_text("# a platform PSD\nfrequency_hz,psd_rad2_per_hz\n0,2e-12\n\n100,2e-12\n300,0\n")
    f, s = read_jitter_psd(p)
    assert f == (0.0, 100.0, 300.0) and s == (2e-12, 2e-12, 0.0)
    assert psd_variance(f, s) == pytest.approx(2e-12 * 100 + 0.5 * 2e-12 * 200, rel=1e-12)


@pytest.mark.parametrize("text, match", [(None, "does not exist"), ("f,psd\n0,1\n", "needs the columns"),
                                         ("frequency_hz,psd_rad2_per_hz\n0,x\n", "row 2"),
                                         (b"\x00\xff\xfe garbage", "needs the columns")])
def test_refuses_what_it_cannot_read(tmp_path, text, match):
    p = tmp_path / "psd.csv"
    if isinstance(text, bytes):
        p.write_bytes(text)
    elif text is not None:
        p.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_jitter_psd(p)
