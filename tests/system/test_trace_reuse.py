"""Traced rays shared between renders of one geometry (render.core.reuse_traces, kernel.inspect.geometry_key): the
other band of the same scene takes the first band's rays and gets the closed-form layers it would have traced
itself; another film, another geometry or a render outside the block traces its own."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.render import core

SCENES = Path(__file__).resolve().parents[2] / "mitsuba_ir" / "scene" / "shipped"
OV = {"film_size": 256}


@pytest.fixture
def traces(monkeypatch):
    """The crops trace_crop was called for, in order."""
    calls, orig = [], core.trace_crop

    def counted(mi, scene, sensor, crop, size, *a, **k):
        calls.append((tuple(crop), size))
        return orig(mi, scene, sensor, crop, size, *a, **k)

    monkeypatch.setattr(core, "trace_crop", counted)
    return calls


def _render(band, xml=None, **ov):
    return core.render_scene(xml or SCENES / f"detec_{band}.xml", None, {**OV, **ov}, spp=2, bins=2,
                             closed_form_diffuse=True, closed_form_specular=True).image


def _zoomed(tmp_path, band="lwir") -> Path:
    """The shipped scene with the camera's field 10 % wider: another geometry, the same spectra."""
    text = (SCENES / f"detec_{band}.xml").read_text()
    assert 'scale x="8.42346667" y="8.42346667"' in text
    text = text.replace('scale x="8.42346667" y="8.42346667"', 'scale x="9.2658" y="9.2658"')
    text = text.replace('"data/missile.ply"', f'"{SCENES / "data" / "missile.ply"}"')
    p = tmp_path / f"zoomed_{band}.xml"
    p.write_text(text)
    return p


@pytest.mark.slow
def test_the_other_band_of_one_geometry_takes_the_rays_and_gets_the_same_layers(traces, tmp_path):
    alone = _render("lwir")
    assert len(traces) == 1
    with core.reuse_traces():
        _render("mwir")
        assert len(traces) == 2
        shared = _render("lwir")  # the same geometry, film and crop: no trace of its own
        _render("lwir")  # and again (a sequence's check renders: several seeds)
        assert len(traces) == 2
        _render("lwir", film_size=128)  # another film: traced
        _render("lwir", xml=_zoomed(tmp_path))  # another geometry: traced
        assert len(traces) == 4
    for name in ("diffuse", "specular"):
        np.testing.assert_array_equal(np.asarray(shared.layers[name]), np.asarray(alone.layers[name]), err_msg=name)
    _render("lwir")  # after the block: traced again
    assert len(traces) == 5


def test_the_geometry_key_sees_the_geometry_and_not_the_spectra(tmp_path):
    from mitsuba_ir.kernel.inspect import geometry_key
    from mitsuba_ir.kernel.runtime import default_variant
    from mitsuba_ir.kernel.runtime import mi as mi_

    mi = mi_()
    mi.set_variant(default_variant())

    def key(band, xml=None, **d):
        scene = mi.load_file(str(xml or SCENES / f"detec_{band}.xml"), parallel=False,
                             **{k: str(v) for k, v in d.items()})
        return geometry_key(mi, scene, scene.sensors()[0])

    k0 = key("mwir")
    assert key("lwir") == k0  # other emitter, BSDF and sky spectra
    assert key("mwir", rho_spec=0.5, peak_temperature=900) == k0
    assert key("mwir", xml=_zoomed(tmp_path, "mwir")) != k0  # the sensor's field
    assert key("mwir", hotspot_center="0,-0.4,0") == k0  # the spot is a texture, not geometry
    assert key("mwir", film_size=512) == k0  # the film is the render's own key
