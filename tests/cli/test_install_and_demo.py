"""Package set-up: libLLVM discovery, variant registration, wheel layout, CLI."""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from mitsuba_ir.kernel import llvm as _llvm

ROOT = Path(__file__).resolve().parents[2]


def test_finder_picks_newest_supported(tmp_path, monkeypatch):
    for name in ("libLLVM-14.so.1", "libLLVM-15.so", "libLLVM.so.17.0", "libLLVM-16.so", "libfoo.so"):
        (tmp_path / name).write_bytes(b"")
    monkeypatch.setattr(_llvm, "_SEARCH_DIRS", (str(tmp_path),))
    monkeypatch.setenv("LD_LIBRARY_PATH", "")
    majors = [m for m, _ in _llvm.candidates()]
    assert majors == sorted(majors, reverse=True) and set(majors) == {14, 15, 16, 17}
    assert _llvm.find_libllvm().endswith("libLLVM.so.17.0")


def test_finder_error_names_package(tmp_path, monkeypatch):
    (tmp_path / "libLLVM-15.so").write_bytes(b"")
    monkeypatch.setattr(_llvm, "_SEARCH_DIRS", (str(tmp_path),))
    monkeypatch.setenv("LD_LIBRARY_PATH", "")
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.delenv("MITSUBA_IR_SKIP_LLVM_CHECK", raising=False)
    with pytest.raises(_llvm.LibLLVMNotFoundError, match="libllvm19"):
        _llvm.ensure_libllvm()


def test_user_setting_is_respected(monkeypatch):
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", "/somewhere/libLLVM.so")
    assert _llvm.ensure_libllvm() == "/somewhere/libLLVM.so"


def test_import_sets_path_and_llvm_variant_runs_without_env():
    env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
    code = ("import mitsuba_ir, mitsuba as mi, os, drjit as dr; mitsuba_ir.register(); mi.set_variant('llvm_ad_spectral'); "
            "x = dr.arange(mi.Float, 5); print(os.environ['DRJIT_LIBLLVM_PATH'], dr.sum(x * x)[0])")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    path, total = out.stdout.split()
    assert float(total) == 30.0
    assert _llvm._major(os.path.basename(path)) >= 16


@pytest.mark.slow
def test_wheel_ships_plugins_inside_package(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(tmp_path)],
                   check=True, capture_output=True, timeout=300)
    (whl,) = tmp_path.glob("mitsuba_ir-*.whl")
    names = zipfile.ZipFile(whl).namelist()
    assert "mitsuba_ir/kernel/plugins/__init__.py" in names
    assert not any(n.startswith(("plugins/", "scenes/")) for n in names)
    plugin_files = {p.name for p in (ROOT / "mitsuba_ir" / "kernel" / "plugins").glob("*.py")}
    assert plugin_files <= {Path(n).name for n in names if n.startswith("mitsuba_ir/kernel/plugins/")}
    shipped = {p.relative_to(ROOT).as_posix() for p in (ROOT / "mitsuba_ir" / "scene" / "shipped").rglob("*")
               if p.is_file() and "__pycache__" not in p.parts}
    assert {"mitsuba_ir/scene/shipped/detec_mwir.xml", "mitsuba_ir/analysis/data/thesis_tables.json",
            "mitsuba_ir/physics/data/atmosphere/obs_to_target_ihaze4_vis23.csv",
            "mitsuba_ir/physics/data/atmosphere/ATMOSPHERE_README.md", "mitsuba_ir/examples/chain.py",
            "mitsuba_ir/examples/user_mesh.py", "mitsuba_ir/examples/sweep_range_temperature.yaml"} <= set(names)
    assert shipped <= set(names)  # every shipped scene file and its data
    # packaging metadata: SPDX licence expression (PEP 639), the licence file, classifiers
    z = zipfile.ZipFile(whl)
    meta = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: BSD-3-Clause" in meta and "Classifier: Topic :: Scientific/Engineering" in meta
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)


@pytest.mark.slow
def test_cli_demo_prints_band_radiances(tmp_path):
    from tests._cli import EXE as exe
    out = subprocess.run([str(exe), "demo", "--quick", "--out-dir", str(tmp_path)], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    for f in ("detec_mwir.exr", "detec_lwir.exr", "snr_maps.png", "camera_mwir_insb_1ms.exr",
              "camera_lwir_hgcdte_0.125ms.png"):
        assert (tmp_path / f).is_file(), f
    assert "hot spot" in out.stdout and "background" in out.stdout
    assert "1059.3" in out.stdout and "808.162" in out.stdout and "0.424593" in out.stdout and "33.8351" in out.stdout


def test_cli_bad_command_exits_2():
    from tests._cli import EXE as exe
    out = subprocess.run([str(exe), "no-such-command"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2


@pytest.mark.slow
def test_plugins_registered_in_every_spectral_variant():
    """Registration follows mi.set_variant (variant callback), including scalar_spectral."""
    code = """
import mitsuba_ir, mitsuba as mi
mitsuba_ir.register()
for v in ("scalar_spectral", "llvm_ad_spectral", "scalar_spectral"):
    mi.set_variant(v)
    for name in mitsuba_ir.registered_plugins():
        d = {"type": name}
        if name == "banded_sky":
            d.update({f"band_{k}": {"type": "uniform", "value": 1.0} for k in range(5)})
        if name == "temperature_map":
            import numpy as np
            d["data"] = mi.TensorXf(np.full((2, 2), 300.0, dtype=np.float32))
        mi.load_dict(d)
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    # (Mitsuba warns that Python integrators are slow in scalar_* variants; that is expected)
    import re

    last = re.sub(r"\x1b\[[0-9;]*m", "", out.stdout).strip().splitlines()[-1]
    assert out.returncode == 0 and last == "ok", out.stderr[-2000:]


@pytest.mark.slow
def test_make_test_fast_has_a_budget_that_the_readme_states_and_pytest_enforces(tmp_path):
    """`make test-fast` runs the unit and plugin tiers with --budget-s 90 (README states it); the budget option fails a run that
    exceeds it (exit 1, one line saying so) and passes one within it."""
    import re
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    mk = (root / "Makefile").read_text()
    recipe = mk.split("\ntest-fast:", 1)[1].split("\n\n", 1)[0]
    assert '-m "not slow"' in recipe and "tests/unit tests/plugins" in recipe
    budget = float(re.search(r"--budget-s[ =](\d+(?:\.\d+)?)", recipe).group(1))
    assert budget <= 90
    readme = (root / "README.md").read_text()
    assert "make test-fast" in readme and re.search(rf"test-fast[^\n]*\n?[^\n]*{budget:g} s", readme)
    (tmp_path / "conftest.py").write_text((root / "tests" / "conftest.py").read_text())
    (tmp_path / "test_t.py").write_text("import time\ndef test_sleeps():\n    time.sleep(1.5)\n")
    run = lambda b: subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",  # noqa: E731
                                    f"--budget-s={b}", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path)
    p = run(0.5)
    assert p.returncode == 1 and "test budget exceeded" in p.stdout, p.stdout
    p = run(60)
    assert p.returncode == 0 and "within the test budget" in p.stdout, p.stdout


@pytest.mark.slow
def test_make_test_survives_a_crashing_test_and_reaches_its_summary(tmp_path):
    """`make test` runs pytest-xdist with the Makefile's own options: a test whose process dies (SIGSEGV) fails by
    name, once, and the other tests still run (--dist loadfile re-ran the crashed test on every replacement worker
    until the restarts ran out, never running the rest of its file: measured with xdist 3.9)."""
    import re
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    recipe = (root / "Makefile").read_text().split("\ntest:", 1)[1].split("\n\n", 1)[0]
    opts = re.search(r"pytest (.*?) --durations", recipe).group(1).split()
    assert "-n" in opts and "--dist" in opts
    (tmp_path / "test_c.py").write_text("import os, signal\ndef test_dies():\n    os.kill(os.getpid(), signal.SIGSEGV)\n"
                                        "def test_after_in_same_file():\n    assert True\n")
    (tmp_path / "test_e.py").write_text("def test_other_file():\n    assert True\n")
    p = subprocess.run([sys.executable, "-m", "pytest", *opts, "-p", "no:cacheprovider", str(tmp_path)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 1, p.stdout
    assert "1 failed, 2 passed" in p.stdout and "crashed while running 'test_c.py::test_dies'" in p.stdout, p.stdout
