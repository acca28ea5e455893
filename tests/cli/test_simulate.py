"""`mitsuba-ir simulate`: render + camera in one process gives what `render` then `camera` give; --no-png; the
first run on an empty kernel cache says that it compiles, once."""
import json
import os
import subprocess

import pytest

from tests._cli import EXE

SMALL = ["-D", "film_size=256", "--spp", "1", "--bins", "2"]


def _run(*args, env=None, cwd=None):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True, timeout=600, env=env, cwd=cwd)


@pytest.mark.slow
def test_simulate_equals_render_then_camera(tmp_path):
    p = _run("-q", "simulate", "detec_mwir", "-o", tmp_path / "s.exr", "--save-render", tmp_path / "r.exr", *SMALL)
    assert p.returncode == 0, p.stderr
    p = _run("-q", "camera", tmp_path / "r.exr", "-o", tmp_path / "c.exr")  # the same render, from its EXR
    assert p.returncode == 0, p.stderr
    a = json.loads((tmp_path / "s_pixels.json").read_text())["rows"]
    b = json.loads((tmp_path / "c_pixels.json").read_text())["rows"]
    assert [r["pixel"] for r in a] == ["hot spot", "body", "background"] == [r["pixel"] for r in b]
    for x, y in zip(a, b):
        assert (x["row"], x["col"]) == (y["row"], y["col"])
        for k in ("signal_e", "noise_total_e", "snr"):  # the EXR holds float32: 1e-6 of each value
            assert x[k] == pytest.approx(y[k], rel=1e-6), (x["pixel"], k)
    assert (tmp_path / "s.png").is_file() and (tmp_path / "s_irradiance.exr").is_file()
    p = _run("-q", "simulate", "detec_mwir", "-o", tmp_path / "n.exr", "--no-png", *SMALL)
    assert p.returncode == 0 and (tmp_path / "n.exr").is_file() and not (tmp_path / "n.png").exists(), p.stderr
    # the camera's checks come before the render: a bad integration time costs nothing and writes nothing
    p = _run("simulate", "detec_mwir", "-o", tmp_path / "bad.exr", "--integration-time", "0", *SMALL)
    assert p.returncode == 2 and "integration-time" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("bad*"))


@pytest.mark.slow
def test_a_cold_kernel_cache_is_announced_once(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    env = {**os.environ, "HOME": str(home), "MPLCONFIGDIR": str(tmp_path / "mpl")}
    args = ("render", "detec_mwir", "-o", tmp_path / "r.exr", "-D", "film_size=128", "--spp", "1", "--bins", "1")
    p = _run(*args, env=env)
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("first run on this machine") == 1 and "Dr.Jit compiles" in p.stderr
    assert "compiled " in p.stderr and "kernel(s) in" in p.stderr
    assert any((home / ".drjit").glob("*.bin"))  # where the notice says they are kept
    p = _run(*args, env=env)  # warm: the kernels load from the cache, nothing to announce
    assert p.returncode == 0 and "first run" not in p.stderr and "compiled " not in p.stderr, p.stderr
