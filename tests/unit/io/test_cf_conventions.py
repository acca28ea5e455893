"""Results follow the CF conventions (1.10) as cf_xarray and UDUNITS read them: units that parse, coordinate
variables, long names, the global attributes; and every Scenario field has its unit from one table."""
import dataclasses

import numpy as np
import pytest

from tests._cf import cf_problems
from tests._images import uniform_image

pytest.importorskip("cf_xarray")


def test_every_numeric_scenario_field_has_a_parseable_unit_of_the_right_dimension():
    from cf_xarray.units import units as ureg

    from mitsuba_ir.config.scenario import FIELD_UNITS, Scenario

    numeric = {f.name for f in dataclasses.fields(Scenario) if f.type in ("float", "int", float, int)}
    assert set(FIELD_UNITS) == numeric
    ref = {"_m": "km", "_k": "degC", "_f": "pF"}  # the name's suffix says the dimension (any unit of it)
    for name, (u, long_name) in FIELD_UNITS.items():
        unit = ureg.Unit(u)
        assert long_name.strip()
        for suffix, other in ref.items():
            if name.endswith(suffix):
                assert unit.dimensionality == ureg.Unit(other).dimensionality, name
    # the names whose suffix is not a unit symbol: siemens, amperes per m^2, electrons
    assert ureg.Unit(FIELD_UNITS["transconductance_s"][0]).dimensionality == ureg.Unit("A V-1").dimensionality
    assert ureg.Unit(FIELD_UNITS["dark_current_fom_a_m2"][0]).dimensionality == ureg.Unit("A m-2").dimensionality
    assert ureg.Unit(FIELD_UNITS["full_well_e"][0]).dimensionless


def test_camera_and_spectral_datasets_are_cf(mi_spectral):
    from mitsuba_ir.camera.pipeline import run_camera

    img = uniform_image(700.0, 0.8, "mwir", os_=2, n=64)
    assert cf_problems(img.to_xarray(), history=False) == []
    cam = run_camera(img, "insb", 1e-3).to_xarray()
    assert cf_problems(cam) == []
    assert cam["y"].attrs["axis"] == "Y" and cam.cf["X"].name == "x" and cam["x"].size == 32
    assert cam["signal_e"].attrs["units"] == "count" and cam["photon_flux"].attrs["units"] == "count s-1"


def test_the_check_catches_what_cf_forbids():
    xr = pytest.importorskip("xarray")
    bad = xr.Dataset({"signal": (("y", "x"), np.ones((2, 2)), {"units": "electron", "long_name": "s"}),
                      "snr": (("y", "x"), np.ones((2, 2)), {"units": "1"})}, attrs={"conventions": "CF-1.10"})
    p = cf_problems(bad)
    assert any("'electron' do not parse" in x for x in p) and any(x.startswith("snr: no long_name") for x in p)
    assert any("Conventions" in x for x in p) and sum("has no coordinate variable" in x for x in p) == 2
