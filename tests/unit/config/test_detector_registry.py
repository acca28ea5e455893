"""The detector registry (mitsuba_ir.config.detectors): a new material is one module and one registration, and
every user of detectors -- the camera model, the command line's choices -- takes it from there."""
import math
import sys
import textwrap

import numpy as np
import pytest

from mitsuba_ir.camera import detectors as D
from mitsuba_ir.config import detectors as R

GE = textwrap.dedent('''
    """A test material: a constant gap and a step absorption (not a real germanium model)."""
    import numpy as np

    from mitsuba_ir.camera.constants import HC_EV_M

    DATA = {"n": 4.0, "ra_ohm_m2": 2.0, "gap_ev": 0.66}  # made-up values, for the registry test only


    def bandgap_ev(detector, temperature_k):
        return DATA["gap_ev"] + 0.0 * np.asarray(temperature_k, float)


    def absorption_per_m(detector, lam_m):
        return np.where(HC_EV_M / np.asarray(lam_m, float) > DATA["gap_ev"], 1e6, 0.0)
''')


@pytest.fixture
def ge_registered(tmp_path, monkeypatch):
    (tmp_path / "ge_material_for_test.py").write_text(GE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(R.DETECTOR_MATERIALS, "ge", R.DetectorMaterial("ge", "ge_material_for_test", ("germanium",)))
    yield
    sys.modules.pop("ge_material_for_test", None)


def test_a_new_material_is_one_module_and_one_registration(ge_registered):
    from mitsuba_ir.camera.model import CameraModel
    from mitsuba_ir.config.scenario import DEFAULT

    d = D.detector("Germanium")  # an alias, any case
    assert d.name == "ge"
    assert d.cutoff_m() == pytest.approx(D.HC_EV_M / 0.66)
    # the slab's QE: (1 - R)(1 - exp(-alpha l)), R = ((n - 1)/(n + 1))^2 = 0.36 -> 0.64 where it absorbs
    qe = d.quantum_efficiency(np.array([1.0e-6, 3.0e-6]))
    assert qe[0] == pytest.approx(0.64 * (1 - math.exp(-1e6 * 10e-6))) and qe[1] == 0.0
    cam = CameraModel(DEFAULT.optics(), D.detector("ge"), DEFAULT, 15794.0, 1e-3)
    assert cam.noise(1e4)["johnson"] > 0  # the material's RA reaches the noise model
    assert "ge" in R.detector_names() and "germanium" in R.detector_names()


def test_the_command_lines_choices_are_the_registry():
    from mitsuba_ir.cli.choices import Detector

    assert [c.value for c in Detector] == R.detector_names() == ["insb", "hgcdte", "mct"]
    assert set(D.MATERIALS) == set(R.DETECTOR_MATERIALS)
    for name in R.DETECTOR_MATERIALS:  # every material module has what a Detector needs
        mod = D.material(name)
        assert {"n", "ra_ohm_m2"} <= set(mod.DATA) and callable(mod.bandgap_ev) and callable(mod.absorption_per_m)


def test_an_unknown_detector_names_the_registered_ones():
    with pytest.raises(ValueError, match="insb, hgcdte, mct"):
        D.detector("germanium")
