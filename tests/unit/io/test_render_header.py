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


def test_an_images_header_is_parsed_once(monkeypatch):
    """The render header is a typed field of the image, parsed on first use and then kept: a whole camera run (the
    input checks, the per-bin gains, the background, the named pixels) parses it once; a bad attribute is an error
    on every use, not a cached half-header."""
    from mitsuba_ir.camera.pipeline import run_camera
    from tests._images import uniform_image

    calls = []
    parse = RenderHeader.from_attrs.__func__

    def counted(cls, attrs):
        calls.append(1)
        return parse(cls, attrs)

    monkeypatch.setattr(RenderHeader, "from_attrs", classmethod(counted))
    img = uniform_image(400.0, 0.5, "mwir", n=32)
    run_camera(img, "insb", 1e-3, seed=0)
    assert len(calls) == 1 and img.header is img.header
    bad = uniform_image(400.0, 0.5, "mwir", n=32)
    bad.attrs["mitsubaIR.range_m"] = float("nan")
    for _ in range(2):
        with pytest.raises(HeaderError, match="range_m"):
            _ = bad.header


def test_the_camera_header_is_typed_and_round_trips_through_the_exr(tmp_path):
    """A camera EXR's header comes back as the CameraHeader written (the EXR holds float32 numbers, strings,
    "True"/"False"); a missing required attribute or a non-finite number is named."""
    from mitsuba_ir.io.camera_exr import CameraExrError, read_camera_exr, write_window_exr
    from mitsuba_ir.io.header import CameraHeader

    h = CameraHeader(band="mwir", detector="insb", integration_time_s=1.25e-4, alignment="edge_center",
                     dark_current_e_s=2.5e6, thesis_pixel_mtf=False, saturated_pixels=3, time_s=0.5, frame_index=7)
    p = write_window_exr(tmp_path / "f.exr", {"frame": np.ones((2, 3))}, h)
    ch, back = read_camera_exr(p)
    assert back.band == "mwir" and back.detector == "insb" and back.frame_index == 7 and back.saturated_pixels == 3
    assert back.thesis_pixel_mtf is False and back.table_cutoffs is None and back.alignment == "edge_center"
    assert back.integration_time_s == pytest.approx(1.25e-4, rel=1e-7) and back.time_s == 0.5
    assert np.array_equal(ch["frame"], np.ones((2, 3)))
    attrs = h.to_attrs()
    with pytest.raises(HeaderError, match="mitsubaIR.detector"):
        CameraHeader.from_attrs({k: v for k, v in attrs.items() if k != "mitsubaIR.detector"})
    with pytest.raises(HeaderError, match="dark_current_e_s = nan must be finite"):
        CameraHeader.from_attrs({**attrs, "mitsubaIR.dark_current_e_s": float("nan")})
    with pytest.raises(HeaderError, match="must be > 0 s"):
        CameraHeader.from_attrs({**attrs, "mitsubaIR.integration_time_s": 0.0})
    bad = write_window_exr(tmp_path / "g.exr", {"frame": np.ones((2, 2))},
                           CameraHeader(band="mwir", detector="insb", integration_time_s=1e-3))
    import OpenEXR

    with OpenEXR.File(str(bad)) as f:
        hdr = {k: v for k, v in f.header().items() if k != "mitsubaIR.integration_time_s"}
        chans = {k: np.asarray(v.pixels) for k, v in f.channels().items()}
    OpenEXR.File(hdr, chans).write(str(bad))
    with pytest.raises(CameraExrError, match="g.exr: no mitsubaIR.integration_time_s"):
        read_camera_exr(bad)
