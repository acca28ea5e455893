"""The Sandford-Robertson lobe tables from the on-disk cache (kernel.drutil.sr_lobe_table): the table the physics
computes at the plugins' float32 (b, e), stored once and read back bit for bit, one entry for the BSDF's and the
thermal emitter's (b, e), another for another (b, e) or cut-off."""
import numpy as np
import pytest

pytest.importorskip("drjit")

from mitsuba_ir.kernel import drutil  # noqa: E402
from mitsuba_ir.physics import sandford_robertson as sr  # noqa: E402


def test_the_table_is_the_physics_one_and_is_read_back_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MITSUBA_IR_CACHE", str(tmp_path))
    b, e = 0.1, sr.BARE_AL_LOBE_WIDTH
    t = drutil.sr_lobe_table(b, e, True)
    ref = sr.lobe_tables(float(np.float32(b)), float(np.float32(e))).packed(True)
    assert t.dtype == np.float32 and t.shape == (sr.NX, 4)
    np.testing.assert_array_equal(t, ref)
    assert len(list((tmp_path / drutil.SR_TABLE_CACHE).iterdir())) == 1

    def no_compute(*a):
        raise AssertionError("computed again")

    monkeypatch.setattr(sr, "lobe_tables", no_compute)
    np.testing.assert_array_equal(drutil.sr_lobe_table(b, float(np.float32(e)), True), ref)  # the float32 (b, e)
    with pytest.raises(AssertionError, match="computed again"):
        drutil.sr_lobe_table(b, e, False)  # the cut-off is part of the key
    with pytest.raises(AssertionError, match="computed again"):
        drutil.sr_lobe_table(0.2, e, True)
