"""The shipped examples: copied out by `mitsuba-ir examples --copy-to`, each run as a user would run it."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests._cli import EXE


@pytest.fixture(scope="module")
def copied(tmp_path_factory):
    d = tmp_path_factory.mktemp("examples")
    p = subprocess.run([str(EXE), "examples", "--copy-to", str(d)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    names = {f.name for f in d.iterdir()}
    assert {"chain.py", "user_mesh.py", "sweep_range_temperature.yaml", "sweep_range_atmosphere.yaml",
            "mitsuba_ir_chain.ipynb"} <= names
    p = subprocess.run([str(EXE), "examples", "--copy-to", str(d)], capture_output=True, text=True, timeout=120)
    assert f"kept {len(names)} existing" in p.stdout and "copied 0 file(s)" in p.stdout  # nothing is overwritten
    return d


def _py(script: Path, out: str):
    return subprocess.run([sys.executable, script.name, out], cwd=script.parent, capture_output=True, text=True,
                          timeout=600)


@pytest.mark.slow
def test_chain_example_runs_and_its_hot_spot_outshines_the_sky(copied):
    import xarray as xr

    p = _py(copied / "chain.py", "out_chain")
    assert p.returncode == 0, p.stderr
    out = copied / "out_chain"
    assert (out / "chain.png").stat().st_size > 10_000 and (out / "mwir.exr").is_file()
    snr = {ln.split()[0] + ("" if ln.split()[0] != "hot" else " spot"): float(ln.rsplit("SNR ", 1)[1])
           for ln in p.stdout.splitlines() if "SNR" in ln}
    assert snr["hot spot"] > snr["body"] > snr["background"] > 0
    with xr.open_dataset(out / "camera.nc") as ds:
        assert ds.attrs["Conventions"] == "CF-1.10" and np.isfinite(ds["snr"].values).all()
        from tests._cf import cf_problems

        assert cf_problems(ds) == []


@pytest.mark.slow
def test_user_mesh_example_renders_its_own_mesh_and_temperature_map(copied):
    p = _py(copied / "user_mesh.py", "out_mesh")
    assert p.returncode == 0, p.stderr
    out = copied / "out_mesh"
    for f in ("body.ply", "skin_k.npy", "scene.xml", "body.exr"):
        assert (out / f).is_file(), f
    assert "temperature_map" in (out / "scene.xml").read_text()
    line = next(ln for ln in p.stdout.splitlines() if ln.startswith("brightest"))
    peak, bg = float(line.split("SNR ")[1].split(";")[0]), float(line.rsplit("SNR ", 1)[1])
    assert peak > 5 * bg  # the 700 K band stands out of the sky


@pytest.mark.slow
@pytest.mark.skipif(not __import__("mitsuba_ir.io.lowtran7", fromlist=["available"]).available()[0],
                    reason="the example's atmosphere is LOWTRAN7's for each engagement: LOWTRAN7 is not built here")
def test_sweep_example_runs_and_hotter_means_a_higher_snr(copied):
    import xarray as xr

    out = copied / "out" / "sweep.nc"  # the command makes the folder
    p = subprocess.run([str(EXE), "sweep", "sweep_range_temperature.yaml", "-o", str(out), "--workers", "1"],
                       cwd=copied, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    with xr.open_dataset(out) as ds:
        snr = ds["snr"].sel(pixel="hot spot")
        assert np.isfinite(snr.values).all()
        assert (snr.sel(peak_temperature_k=1100.0) > snr.sel(peak_temperature_k=500.0)).all()


@pytest.mark.slow
def test_notebook_example_executes(copied):
    """The notebook runs top to bottom in a fresh kernel (nbclient), its assertion cell included."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(copied / "mitsuba_ir_chain.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(copied)}}).execute()
    outs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outs if o.get("output_type") == "error"]
    assert any("image/png" in o.get("data", {}) for o in outs)  # the figure
