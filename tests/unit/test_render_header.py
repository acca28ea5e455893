"""The render header: the typed contract between stages (io.header.RenderHeader)."""
import math

import numpy as np
import pytest

from mitsuba_ir.io.header import HeaderError, RenderHeader

REQ = {"mitsubaIR.oversampling": 4.0, "mitsubaIR.imagePlanePixel_m": 6.25e-6, "mitsubaIR.range_m": 15794.0,
       "mitsubaIR.binEdges_nm": [3400.0, 3800.0, 4200.0]}


def test_round_trip_keeps_every_field_and_its_type():
    h = RenderHeader(oversampling=4.0, image_plane_pixel_m=6.25e-6, range_m=15794.0,
                     bin_edges_nm=(3400.0, 3800.0, 4200.0), band="mwir", bins=2, tau_atm=(0.6, 0.7),
                     path_radiance_target=(1e-6, 2e-6), path_radiance_space=(3e-6, 4e-6), crop=(1, 2, 30, 40),
                     hotspot_film_px=(512.5, 511.25), defines="film_size=1024;rho_spec=0.2", fpa_pixels=256)
    a = h.to_attrs()
    assert a["mitsubaIR.crop"] == [1, 2, 30, 40] and a["mitsubaIR.headerVersion"] == 1
    assert all(k.startswith("mitsubaIR.") for k in a)
    back = RenderHeader.from_attrs(a)
    assert back == h and isinstance(back.crop[0], int) and isinstance(back.fpa_pixels, int)
    assert back.defines_dict == {"film_size": "1024", "rho_spec": "0.2"}
    np.testing.assert_allclose(back.bin_widths_nm, [400.0, 400.0])


def test_files_without_a_version_read_as_version_1():
    assert RenderHeader.from_attrs(REQ).version == 1
    assert RenderHeader.from_attrs(REQ).band is None  # optional fields stay unset


@pytest.mark.parametrize("key", list(REQ))
def test_a_missing_required_attribute_is_named(key):
    with pytest.raises(HeaderError, match=f"lacks the header attributes.*{key}"):
        RenderHeader.from_attrs({k: v for k, v in REQ.items() if k != key})


@pytest.mark.parametrize("key,bad", [("mitsubaIR.range_m", math.nan), ("mitsubaIR.oversampling", 0.0),
                                     ("mitsubaIR.imagePlanePixel_m", -1e-6), ("mitsubaIR.range_m", math.inf)])
def test_impossible_required_values_are_named(key, bad):
    with pytest.raises(HeaderError, match=f"{key} = .* must be finite and > 0"):
        RenderHeader.from_attrs({**REQ, key: bad})


def test_bin_edges_bins_and_per_bin_vectors_must_agree():
    with pytest.raises(HeaderError, match="binEdges_nm must increase"):
        RenderHeader.from_attrs({**REQ, "mitsubaIR.binEdges_nm": [3400.0, 3300.0, 4200.0]})
    with pytest.raises(HeaderError, match="bins = 3 but"):
        RenderHeader.from_attrs({**REQ, "mitsubaIR.bins": 3})
    with pytest.raises(HeaderError, match="tauAtm must hold 2 finite values"):
        RenderHeader.from_attrs({**REQ, "mitsubaIR.tauAtm": [0.5, 0.6, 0.7]})
    with pytest.raises(HeaderError, match="pathRadianceSpace_W_m-2_sr-1_nm-1 must hold 2 finite values"):
        RenderHeader.from_attrs({**REQ, "mitsubaIR.pathRadianceSpace_W_m-2_sr-1_nm-1": [1e-6, math.nan]})


def test_header_error_is_a_value_error_so_the_cli_prints_one_line():
    assert issubclass(HeaderError, ValueError)
