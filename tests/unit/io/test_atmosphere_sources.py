"""The atmosphere-source registry (mitsuba_ir.config.atmospheres, mitsuba_ir.io.atmospheres): a new source is one
module and one registration, and the users of atmospheres -- the sweep's spec, its scenes, the renderer's reading of
a scene's tables -- take it from there."""
import sys
import textwrap

import numpy as np
import pytest
import scipy.constants as C

from mitsuba_ir.config import atmospheres as R
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.io.atmospheres import atmosphere_for
from mitsuba_ir.physics import atmosphere as am

#: a grey, isothermal test atmosphere: tau 0.7 everywhere, the air at 250 K (Kirchhoff: path radiance (1 - tau) B)
GREY = textwrap.dedent('''
    """A test source: a grey isothermal atmosphere (tau 0.7, air at 250 K), from closed forms."""
    import numpy as np

    from mitsuba_ir.physics.atmosphere import Atmosphere
    from mitsuba_ir.physics.radiometry import planck

    DESCRIPTION = "grey isothermal test atmosphere"


    def atmosphere(scenario, tau=0.7, air_k=250.0):
        lam = np.linspace(2e-6, 14e-6, 601)
        b = planck(lam, air_k)
        zen = (0.0, 28.4, 45.0, 90.0, 135.0, 180.0)
        return Atmosphere(lam, np.full(lam.size, tau), (1 - tau) * b, (1 - tau) * b, zen,
                          np.array([(1 - tau) * b] * len(zen)), 28.4, source=f"grey tau {tau} at {air_k} K")
''')


@pytest.fixture
def grey_registered(tmp_path, monkeypatch):
    (tmp_path / "grey_source_for_test.py").write_text(GREY)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(R.ATMOSPHERE_SOURCES, "grey", R.AtmosphereSource("grey", "grey_source_for_test", ("gray",)))
    yield
    sys.modules.pop("grey_source_for_test", None)


def _planck(lam, t):
    return 2 * C.h * C.c**2 / lam**5 / np.expm1(C.h * C.c / (lam * C.k * t))


def test_a_new_source_is_one_module_and_one_registration(grey_registered, tmp_path):
    """Registered, the grey source is found by name and alias, its atmosphere is the closed form, the sweep's spec
    accepts it, and a sweep task's scene carries its tables, which the renderer reads back as the same atmosphere."""
    from mitsuba_ir.analysis import sweep as S
    from mitsuba_ir.render.core import scene_atmosphere
    from mitsuba_ir.scene.info import scene_info

    a = atmosphere_for("Gray", DEFAULT)
    lam = np.array([4e-6, 10e-6])
    assert np.allclose(a.transmittance(lam), 0.7)
    np.testing.assert_allclose(a.path_radiance(lam), 0.3 * _planck(lam, 250.0), rtol=1e-4)
    assert "grey" in R.atmosphere_source_names() and R.canonical_atmosphere_source("gray") == "grey"
    spec = S.load_spec({"grid": {"target_distance_m": [15794.0]}, "atmosphere": "grey"})
    sc, atm = S._task_scene({"target_distance_m": 15794.0}, spec, tmp_path / "work")
    back = scene_atmosphere(scene_info(tmp_path / "work" / "detec_mwir.xml"))
    assert atm.source == a.source and back.source == a.source
    np.testing.assert_allclose(back.path_radiance(lam, "space"), a.path_radiance(lam, "space"), rtol=1e-9)
    np.testing.assert_allclose(back.incident, a.incident, rtol=1e-9)


def test_an_unknown_source_is_named_with_the_choices():
    from mitsuba_ir.analysis import sweep as S

    with pytest.raises(am.AtmosphereError, match="must be one of shipped, fixed, engagement"):
        atmosphere_for("modtran", DEFAULT)
    with pytest.raises(S.SweepError, match="atmosphere source must be one of"):
        S.load_spec({"grid": {"target_distance_m": [15794.0]}, "atmosphere": "modtran"})


def test_the_shipped_source_speaks_the_scenarios_aerosol_vocabulary():
    """The shipped tables are named by (aerosol, visibility in m), the Scenario's vocabulary: maritime at 23 km is
    the thesis' table, no aerosol the other, and anything else is refused, naming the source that computes it."""
    import dataclasses

    assert atmosphere_for("shipped", DEFAULT).source == am.default("maritime23").source
    none = dataclasses.replace(DEFAULT, aerosol="none")
    assert atmosphere_for("fixed", none).source == am.default("none").source
    assert atmosphere_for("shipped", table="none").source == am.default("none").source
    hazy = dataclasses.replace(DEFAULT, visibility_m=5e3)
    with pytest.raises(am.AtmosphereError, match="no shipped table for aerosol 'maritime' at visibility 5000 m.*"
                                                 "engagement"):
        atmosphere_for("shipped", hazy)
    for aerosol, _, _ in am.SHIPPED_TABLES.values():  # every table's aerosol is a LOWTRAN aerosol name
        assert aerosol in am.AEROSOLS


def test_every_registered_module_is_a_source():
    import importlib

    for s in R.ATMOSPHERE_SOURCES.values():
        m = importlib.import_module(s.module)
        assert callable(m.atmosphere) and isinstance(m.DESCRIPTION, str) and m.DESCRIPTION
