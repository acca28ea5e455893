"""An :class:`mitsuba_ir.physics.atmosphere.Atmosphere` as a CF-1.10 netCDF (``mitsuba-ir atmosphere``): the
``wavelength`` coordinate in metres, ``transmittance``, ``path_radiance_target`` and ``path_radiance_space``
[W m-2 sr-1 m-1], ``sky_radiance`` (zenith x wavelength) [W m-2 sr-1 m-1] arriving at the target."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def to_dataset(atm, **inputs):
    """xarray Dataset of ``atm``; ``inputs`` (the engagement's values) become attributes ``input_<name>``."""
    from mitsuba_ir.io.optional import require
    from mitsuba_ir.io.provenance import cf_attributes

    xr = require("xarray", "the atmosphere as netCDF")
    rad = "W m-2 sr-1 m-1"
    ds = xr.Dataset(
        {"transmittance": ("wavelength", np.asarray(atm.tau, float),
                           {"units": "1", "long_name": "observer -> target transmittance"}),
         "path_radiance_target": ("wavelength", np.asarray(atm.path_target, float),
                                  {"units": rad, "long_name": "path radiance, observer -> target"}),
         "path_radiance_space": ("wavelength", np.asarray(atm.path_space, float),
                                 {"units": rad, "long_name": "path radiance, observer -> space behind the target"}),
         "sky_radiance": (("zenith", "wavelength"), np.asarray(atm.incident, float),
                          {"units": rad, "long_name": "radiance arriving at the target from each zenith angle "
                                                      "(sky above 90 deg, atmosphere and ground below)"})},
        coords={"wavelength": ("wavelength", np.asarray(atm.wavelength_m, float),
                               {"units": "m", "long_name": "wavelength", "standard_name": "radiation_wavelength",
                                "axis": "X"}),
                "zenith": ("zenith", np.asarray(atm.incident_zenith_deg, float),
                           {"units": "degree", "long_name": "zenith angle of the direction the radiance comes from"})},
        attrs=cf_attributes("mitsuba-ir atmosphere: LOWTRAN7 for an engagement"))
    ds.attrs["atmosphere_source"] = atm.source
    ds.attrs["atmosphere_notes"] = "; ".join(atm.notes)
    ds.attrs.update({f"input_{k}": (v if isinstance(v, (int, float, str)) else str(v)) for k, v in inputs.items()})
    return ds


def write(atm, path: Path, **inputs) -> Path:
    """Write :func:`to_dataset` atomically as netCDF (h5netcdf); every value finite (checked)."""
    from mitsuba_ir.io.files import atomic_output, require_finite
    from mitsuba_ir.io.optional import require

    require("h5netcdf", "the atmosphere as netCDF")
    ds = to_dataset(atm, **inputs)
    for name, var in ds.data_vars.items():
        require_finite(name, var.values)
    path = Path(path)
    with atomic_output(path, ".nc") as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return path
