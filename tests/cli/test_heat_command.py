"""``mitsuba-ir heat`` end to end: the netCDF, the figure, the texture and its options (moved from the unit tier:
it runs the command line)."""
import numpy as np
import pytest


@pytest.mark.slow
def test_heat_command_writes_cf_netcdf_a_figure_and_a_texture(tmp_path):
    """``mitsuba-ir heat``: a CF-1.10 netCDF with a time coordinate in s, temperature (time, y, x) in K,
    peak_temperature_k(time) rising from the start temperature, the per-step energy ledger balancing (1e-6); the
    explicit properties override the material's (a 4x conductivity lowers the peak); bad input is one line, exit 2,
    and no file."""
    import subprocess

    import xarray as xr

    from tests._cf import cf_problems
    from tests._cli import EXE as exe
    base = ["-q", "heat", "--dwell-s", "1", "--dt-s", "0.1", "--spacing-m", "0.02", "--length-m", "0.6"]
    p = subprocess.run([str(exe), *base, "-o", str(tmp_path / "h.nc"), "--texture", str(tmp_path / "t.npy")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    ds = xr.open_dataset(tmp_path / "h.nc")
    assert cf_problems(ds) == [] and ds["time"].attrs["units"] == "s" and ds["temperature"].attrs["units"] == "K"
    pk = ds["peak_temperature_k"].values
    assert pk[0] == pytest.approx(300.0) and np.all(np.diff(pk) > 0) and ds.attrs["max_energy_residual"] < 1e-6
    led = ds["absorbed_energy"] - ds["stored_energy"] - ds["lost_energy"] - ds["conducted_out_energy"]
    assert float(abs(led).max()) < 1e-6 * float(ds["absorbed_energy"].max())
    assert "ASM" in ds.attrs["input_material_citation"] and (tmp_path / "h.png").stat().st_size > 10_000
    assert np.load(tmp_path / "t.npy").max() == pytest.approx(pk[-1], abs=5.0)
    p = subprocess.run([str(exe), *base, "-o", str(tmp_path / "k.nc"), "--conductivity-w-m-k", "484"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert xr.open_dataset(tmp_path / "k.nc")["peak_temperature_k"].values[-1] < pk[-1]
    for bad in (["--texture", str(tmp_path / "t.png")], ["--power-w", "-5"], ["--material", "wood"],
                ["--spacing-m", "0.0002"]):
        p = subprocess.run([str(exe), *base, "-o", str(tmp_path / "bad.nc"), *bad], capture_output=True, text=True,
                           timeout=120)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (bad, p.stderr)
    assert not (tmp_path / "bad.nc").exists()
