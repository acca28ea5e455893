"""A camera's defect map: read from its CSV (comments skipped), the listed pixels dead or hot in the fixed pattern
on top of the rates, the NUC finding them bad and replacing them; a bad file, kind or pixel refused by name."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.camera.readout import fixed_pattern
from mitsuba_ir.config.readout import ReadoutSpec, preset
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.defect_map import read_defect_map
from tests._images import uniform_image


def test_listed_defects_are_read_and_set_in_the_fixed_pattern(tmp_path):
    p = tmp_path / "defects.csv"
    p.write_text("# bad-pixel table\nrow,col,kind\n3,4,dead\n10,2,HOT\n\n0,0,dead\n")
    listed = read_defect_map(p)
    assert listed == ((3, 4, "dead"), (10, 2, "hot"), (0, 0, "dead"))
    spec = ReadoutSpec(adc_bits=14, defects=listed)
    fp = fixed_pattern(spec, (16, 16))
    assert fp.dead[3, 4] and fp.dead[0, 0] and fp.hot[10, 2] and not fp.hot[3, 4]
    assert int(fp.dead.sum()) == 2 and int(fp.hot.sum()) == 1  # no rate: only the listed ones
    assert spec.as_attrs()["defects_listed"] == 3.0 and spec.has_fixed_pattern
    # on top of a preset's rates: its own draws unchanged elsewhere
    p14 = preset("mwir_insb_14bit").readout
    base, with_map = fixed_pattern(p14, (64, 64)), fixed_pattern(dataclasses.replace(p14, defects=listed), (64, 64))
    other = np.ones((64, 64), bool)
    other[[3, 10, 0], [4, 2, 0]] = False
    assert np.array_equal(base.dead[other], with_map.dead[other]) and np.array_equal(base.gain, with_map.gain)
    with pytest.raises(ValueError, match=r"pixel \(10, 2\) lies outside the 8 x 8 FPA"):
        fixed_pattern(spec, (8, 8))
    with pytest.raises(ValueError, match=r"pixel \(8, 0\) lies outside the 8 x 9 FPA"):  # the first row past it
        fixed_pattern(ReadoutSpec(adc_bits=14, defects=((8, 0, "dead"),)), (8, 9))


def test_the_nuc_finds_the_listed_pixels_bad_and_replaces_them():
    img = uniform_image(400.0, 1.0, "mwir", n=64)
    p = preset("mwir_insb_14bit")
    spec = dataclasses.replace(p.readout, dead_pixel_rate=0.0, hot_pixel_rate=0.0, defects=((5, 6, "dead"),
                                                                                            (20, 21, "hot")))
    res = run_camera(img, "insb", 1e-3, scenario=dataclasses.replace(DEFAULT, **p.scenario), readout=spec,
                     output_level="dn", seed=1)
    assert res.dn_raw[5, 6] == spec.adc_offset_dn and res.dn_raw[20, 21] == 2**14 - 1
    assert res.nuc.bad[5, 6] and res.nuc.bad[20, 21]
    good = ~res.nuc.bad
    for r, c in ((5, 6), (20, 21)):  # replaced by their good neighbours: within the flat field's spread
        assert abs(res.dn[r, c] - np.median(res.dn[good])) < 5 * np.std(res.dn[good])


@pytest.mark.parametrize("text, match", [(None, "does not exist"), ("r,c,k\n1,2,dead\n", "needs the columns"),
                                         ("row,col,kind\n1.5,2,dead\n", "line 2: row and col must be integers"),
                                         ("row,col,kind\n1,2,broken\n", "kind dead, hot, stuck"),
                                         ("row,col,kind\n-1,2,dead\n", "row, col >= 0")])
def test_a_bad_defect_map_is_refused_by_name(tmp_path, text, match):
    p = tmp_path / "d.csv"
    if text is not None:
        p.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_defect_map(p)
    with pytest.raises(ValueError, match="readout defects"):
        ReadoutSpec(adc_bits=14, defects=((1, 2, "broken"),))
