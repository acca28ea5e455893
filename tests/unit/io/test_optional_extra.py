"""Without the analysis extra, what needs it says which extra to install (one line, a ValueError: exit 2)."""
import sys

import pytest

from mitsuba_ir.io.optional import MissingExtraError, require


def test_require_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)  # as if not installed: `import xarray` raises ImportError
    with pytest.raises(MissingExtraError, match=r"camera --format nc needs xarray, part of the analysis extra: "
                                                r"pip install 'mitsuba-ir\[analysis\]'"):
        require("xarray", "camera --format nc")
    assert issubclass(MissingExtraError, ValueError)


def test_camera_dataset_without_xarray_names_the_extra(monkeypatch):
    from _images import uniform_image

    from mitsuba_ir.camera.pipeline import run_camera

    res = run_camera(uniform_image(300.0, 0.9, "mwir"), "insb", 1e-4)
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(MissingExtraError, match="analysis extra"):
        res.to_xarray()


def test_present_modules_are_returned():
    import json

    assert require("json", "anything") is json
