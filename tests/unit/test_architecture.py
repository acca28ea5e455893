"""The package's architecture holds: the layer contract, the lint configuration, imports without side effects,
no private names across modules, no work-item numbers in the code (docs/architecture.md)."""
from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
PACKAGE = ROOT / "mitsuba_ir"
LAYERS = ["physics", "config", "io", "kernel", "scene", "render", "camera", "analysis", "report", "cli"]


def _sources():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_layer_contract_is_kept():
    """import-linter's contracts (pyproject.toml): no layer imports a higher one, the camera no scene or renderer,
    nothing but the kernel imports Mitsuba or Dr.Jit."""
    p = subprocess.run([str(BIN / "lint-imports"), "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]
    assert p.stdout.count("KEPT") == 3 and "BROKEN" not in p.stdout


def test_contract_catches_an_upward_import(tmp_path):
    """The contract can fail: a copy of the package with physics importing the camera is reported broken."""
    import shutil

    dst = tmp_path / "mitsuba_ir"
    shutil.copytree(PACKAGE, dst, ignore=shutil.ignore_patterns("__pycache__", "*.json", "*.ply", "*.csv", "*.xml"))
    f = dst / "physics" / "radiometry.py"
    f.write_text(f.read_text() + "\n\ndef _upward():\n    from mitsuba_ir.camera import noise  # noqa: F401\n")
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    p = subprocess.run([str(BIN / "lint-imports"), "--no-cache"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120, env=env)
    assert p.returncode != 0
    assert "mitsuba_ir.physics.radiometry -> mitsuba_ir.camera.noise" in p.stdout


def test_ruff_is_clean():
    """``ruff check`` with the committed configuration ([tool.ruff] in pyproject.toml) finds nothing."""
    p = subprocess.run([str(BIN / "ruff"), "check", "--no-cache", "mitsuba_ir", "tests", "benchmarks", "tools", "docs",
                        "mitsuba_ir_launch.py"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout[-4000:]


def test_every_module_sits_in_a_layer():
    """Every module of the package is inside one of the layer packages (or is the package's own __init__)."""
    stray = [p.relative_to(ROOT).as_posix() for p in _sources()
             if p.parent == PACKAGE and p.name != "__init__.py"]
    assert stray == []
    assert sorted(d.name for d in PACKAGE.iterdir() if (d / "__init__.py").is_file()) == sorted(LAYERS)


def test_no_private_name_is_imported_across_modules():
    """``from mitsuba_ir.x import _name`` (a name private to its module) appears nowhere in the package."""
    bad = []
    for p in _sources():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mitsuba_ir"):
                bad += [f"{p.relative_to(ROOT)}:{node.lineno} {a.name}" for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__")]
    assert bad == []


def test_no_work_item_numbers_in_code():
    """Code, docstrings, comments and test names say what they do, not which work item added them."""
    pat = re.compile(r"\bissues? ?#?[0-9]+", re.IGNORECASE)
    files = _sources() + [p for d in ("tests", "benchmarks", "tools", "docs") for p in sorted((ROOT / d).rglob("*.py"))]
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in files for i, line in enumerate(p.read_text().splitlines(), 1)
            if pat.search(line) and p.name != "test_architecture.py"]
    assert hits == []


def _fresh_python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, **env})


def test_import_has_no_heavy_side_effects():
    """``import mitsuba_ir`` imports no Mitsuba, Dr.Jit or SciPy and registers nothing."""
    p = _fresh_python("import sys, mitsuba_ir; print(sorted(m for m in ('mitsuba', 'drjit', 'scipy', 'matplotlib') "
                      "if m in sys.modules))")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"


def test_radiometry_works_without_libllvm(tmp_path):
    """NumPy-only radiometry needs no libLLVM: with the discovery pointed at an empty folder, the physics layer
    imports and computes (a blackbody's exitance, sigma T^4), while the kernel's first use names the missing
    package."""
    code = ("from mitsuba_ir.physics import radiometry as R; import numpy as np, scipy.constants as C; "
            "lam = np.linspace(0.1e-6, 400e-6, 400001); m = np.trapezoid(np.pi * R.planck(lam, 1000.0), lam); "
            "print(m / (C.sigma * 1000.0 ** 4))")
    env = {"MITSUBA_IR_LLVM_SEARCH_DIRS": str(tmp_path), "DRJIT_LIBLLVM_PATH": ""}
    p = _fresh_python(code, **env)
    assert p.returncode == 0, p.stderr
    assert float(p.stdout) == pytest.approx(1.0, abs=2e-3)
    p = _fresh_python("from mitsuba_ir.kernel.runtime import mi; mi()", **env)
    assert p.returncode != 0 and "libllvm19" in p.stderr


def _code_lines(node) -> int:
    """A function's length in lines without its docstring (numpydoc sections document, they do not add steps)."""
    n = node.end_lineno - node.lineno + 1
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        n -= first.end_lineno - first.lineno + 1
    return n


def test_long_functions_and_long_parameter_lists_say_why():
    """A function over 60 lines or with more than 8 parameters carries a ``# size:`` comment saying why (the
    others take an options dataclass: RenderOptions, CameraOptions, RetrievalOptions)."""
    bad = []
    for p in _sources():
        src = p.read_text()
        lines = src.splitlines()
        for node in ast.walk(ast.parse(src)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            a = node.args
            n_par = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
            n_par -= 1 if a.args and a.args[0].arg in ("self", "cls") else 0
            if _code_lines(node) > 60 or n_par > 8:
                head = lines[node.lineno - 1:node.body[0].lineno]
                if not any("# size:" in ln for ln in head):
                    bad.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name}")
    assert bad == []


def test_long_functions_are_few_and_none_is_very_long():
    """Functions are split into named steps: at most 5 in the package over 60 lines of code (each with its
    ``# size:`` reason, above), none over 80; a docstring's lines do not count."""
    lengths = sorted(((_code_lines(node), f"{p.relative_to(ROOT)}:{node.lineno} {node.name}")
                      for p in _sources() for node in ast.walk(ast.parse(p.read_text()))
                      if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))), reverse=True)
    assert [w for n, w in lengths if n > 80] == []
    assert len([w for n, w in lengths if n > 60]) <= 5, [w for n, w in lengths if n > 60]


def test_code_above_the_kernel_reads_no_plugin_internals():
    """Above the kernel, plugins are seen through kernel.inspect (``mi.traverse``, isinstance): no ``.m_*`` member
    of a plugin is read and no class is recognised by its name as a string."""
    pat = re.compile(r"\.m_[a-z]\w*|type\([^)]*\)\.__name__\s*[!=]=")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in _sources() if "kernel" not in p.relative_to(PACKAGE).parts
            for i, line in enumerate(p.read_text().splitlines(), 1) if pat.search(line)]
    assert hits == []


#: the calls that build the camera chain (a detector from a name, the image distance, the noise model) and the one
#: module allowed to make them (besides each function's own definition)
_CHAIN_CALLS = {"image_distance": {"camera/model.py", "physics/analytic.py"},
                "noise_terms": {"camera/model.py", "camera/noise.py"},
                "detector": {"camera/model.py", "camera/detectors.py", "camera/__init__.py"},
                "_named_detector": {"camera/model.py"}, "make_detector": {"camera/model.py"}}


def _chain_violations(root: Path) -> list:
    """(module, line, what) for every camera-chain construction outside camera/model.py, and every numeric
    integration-time default (a parameter or typer option named integration_time* or tau*) outside config/."""
    out = []
    for p in sorted(q for q in root.rglob("*.py") if "__pycache__" not in q.parts):
        rel = p.relative_to(root).as_posix()
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
                if name in _CHAIN_CALLS and rel not in _CHAIN_CALLS[name]:
                    out.append((rel, node.lineno, f"{name}()"))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not rel.startswith("config/"):
                a = node.args
                pos = a.posonlyargs + a.args
                pairs = list(zip(pos[len(pos) - len(a.defaults):], a.defaults)) + \
                    [(k, d) for k, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
                for arg, d in pairs:
                    if not re.match(r"(integration_time|tau)(_s)?$", arg.arg):
                        continue
                    if isinstance(d, ast.Call) and d.args:  # typer.Option(<default>, ...)
                        d = d.args[0]
                    if isinstance(d, ast.Constant) and isinstance(d.value, float):
                        out.append((rel, node.lineno, f"{node.name}({arg.arg}={d.value!r})"))
    return out


def test_one_construction_of_the_camera_chain_and_one_integration_time_default():
    """Only camera/model.py builds the camera chain (a detector from its name, the image distance, the noise
    model: :class:`mitsuba_ir.camera.model.CameraModel`); no integration-time default is written outside config/
    (``CAMERA_INTEGRATION_TIME_S``, ``RETRIEVAL_INTEGRATION_TIME_S``)."""
    assert _chain_violations(PACKAGE) == []


def test_the_camera_chain_check_finds_a_second_construction(tmp_path):
    """The check can fail: a module that builds its own detector and image distance, and a function with its own
    integration-time default, are each reported."""
    d = tmp_path / "analysis"
    d.mkdir()
    (d / "rogue.py").write_text(
        "from mitsuba_ir.camera.detectors import detector as make_detector\n"
        "from mitsuba_ir.physics.analytic import image_distance\n\n\n"
        "def gain(h, sc, integration_time_s: float = 1e-3):\n"
        "    det = make_detector('insb', sc.operating_temperature_k, sc.detector_thickness_m)\n"
        "    return det, image_distance(sc.focal_length_m, h.range_m)\n")
    got = {w for _, _, w in _chain_violations(tmp_path)}
    assert got == {"make_detector()", "image_distance()", "gain(integration_time_s=0.001)"}


#: drawing: the modules that make pictures (matplotlib, Pillow) and our figure helpers
_DRAWING = ("matplotlib", "PIL", "mitsuba_ir.report.figures")
#: I/O that physics/ may not do: processes, temporary files, folder trees
_PROCESS_MODULES = ("subprocess", "shutil", "tempfile", "multiprocessing")
#: calls that write a file or make a folder (``open`` in a write mode is checked apart)
_WRITE_CALLS = {"write_text", "write_bytes", "mkdir", "makedirs", "replace", "rename", "unlink", "touch", "save",
                "savez", "savez_compressed", "savetxt", "savefig", "to_netcdf", "system", "popen"}


def _imported(node) -> list:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom) and node.module:
        return [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    return []


def _presentation_and_io_violations(root: Path) -> list:
    """(module, line, what) for every module outside report/ that draws (imports matplotlib, Pillow or the report's
    figure helpers) and every process or file write in physics/."""
    out = []
    for p in sorted(q for q in root.rglob("*.py") if "__pycache__" not in q.parts):
        rel = p.relative_to(root).as_posix()
        layer = rel.split("/")[0]
        for node in ast.walk(ast.parse(p.read_text())):
            names = _imported(node)
            if layer not in ("report", "examples") and any(n == d or n.startswith(d + ".") for n in names
                                                            for d in _DRAWING):
                out.append((rel, node.lineno, "draws: imports " + names[0]))
            if layer != "physics":
                continue
            if any(n.split(".")[0] in _PROCESS_MODULES for n in names):
                out.append((rel, node.lineno, "imports " + names[0]))
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
                mode = node.args[1] if name == "open" and len(node.args) > 1 else next(
                    (k.value for k in node.keywords if k.arg == "mode"), None) if name == "open" else None
                if name in _WRITE_CALLS and not (name == "replace" and isinstance(f, ast.Attribute)
                                                 and _is_str_or_dataclass_replace(f)):
                    out.append((rel, node.lineno, f"{name}()"))
                elif isinstance(mode, ast.Constant) and any(c in str(mode.value) for c in "wax+"):
                    out.append((rel, node.lineno, f"open(mode={mode.value!r})"))
    return out


def _is_str_or_dataclass_replace(f: ast.Attribute) -> bool:
    """``dataclasses.replace(...)`` and ``text.replace(a, b)`` are not file renames (``os.replace`` is)."""
    return not (isinstance(f.value, ast.Name) and f.value.id in ("os", "shutil"))


def test_figures_are_drawn_in_report_and_physics_does_no_io():
    """Every figure is drawn in report/ (xarray's plot/ apart from its core): nothing else imports matplotlib,
    Pillow or the figure helpers (the user-facing examples/ excepted); physics/ keeps formulas: no process, no
    temporary file, no file written (LOWTRAN7's build, runs and cache are io.lowtran7; the tables' writer
    io.atmosphere_csv)."""
    assert _presentation_and_io_violations(PACKAGE) == []


def test_the_presentation_and_io_check_finds_a_figure_and_a_write(tmp_path):
    """The check can fail: an analysis module drawing a figure, and a physics module running a process, writing a
    file and opening one for writing, are each reported; a dataclasses.replace in physics is not."""
    (tmp_path / "analysis").mkdir()
    (tmp_path / "physics").mkdir()
    (tmp_path / "analysis" / "rogue.py").write_text(
        "def plot(path):\n    from mitsuba_ir.report.figures import subplots\n    fig, ax = subplots()\n")
    (tmp_path / "physics" / "rogue.py").write_text(
        "import dataclasses\nimport subprocess\nfrom pathlib import Path\n\n\n"
        "def f(x, p: Path):\n    subprocess.run(['true'])\n    p.write_text('x')\n    open(p, 'w')\n"
        "    return dataclasses.replace(x, a=1)\n")
    got = sorted(w for _, _, w in _presentation_and_io_violations(tmp_path))
    assert got == ["draws: imports mitsuba_ir.report.figures", "imports subprocess", "open(mode='w')", "write_text()"]


def _module_names() -> set:
    return {".".join(p.relative_to(ROOT).with_suffix("").parts).replace(".__init__", "") for p in _sources()
            if "examples" not in p.relative_to(PACKAGE).parts}


def _named_in_architecture(text: str) -> set:
    """The modules docs/architecture.md names in its "Every module" table."""
    section = text.split("## Every module", 1)[1] if "## Every module" in text else ""
    return set(re.findall(r"^\| `(mitsuba_ir(?:\.\w+)*)` \|", section, re.MULTILINE))


def test_docs_architecture_names_every_module():
    """docs/architecture.md's "Every module" table names each module of the package, and nothing else."""
    named = _named_in_architecture((ROOT / "docs" / "architecture.md").read_text())
    mods = _module_names()
    assert sorted(mods - named) == [] and sorted(named - mods) == []


def test_the_module_index_check_finds_a_missing_and_a_stale_name():
    text = (ROOT / "docs" / "architecture.md").read_text()
    text = text.replace("| `mitsuba_ir.physics.sun` |", "| `mitsuba_ir.physics.moon` |")
    named = _named_in_architecture(text)
    assert _module_names() - named == {"mitsuba_ir.physics.sun"} and named - _module_names() == {"mitsuba_ir.physics.moon"}


TESTS = ROOT / "tests"


def test_tests_mirror_the_package_and_the_unit_tier_runs_no_command_line():
    """tests/unit holds one folder per layer of the package (tests/unit/camera/test_camera_chain.py tests
    mitsuba_ir/camera), beside the cross-cutting checks at its top; no unit test runs the command line (that is the
    cli and system tiers', through tests._cli, the one definition of the executable); the root conftest imports no
    Mitsuba (the plugins, system and regression tiers register it; the unit tests that need it take the mi_spectral
    fixture)."""
    unit = TESTS / "unit"
    folders = sorted(d.name for d in unit.iterdir() if d.is_dir() and d.name != "__pycache__")
    assert folders and set(folders) <= set(LAYERS), folders
    for d in folders:
        assert list((unit / d).glob("test_*.py")), f"tests/unit/{d} holds no test"
    spawn = re.compile(r"tests\._cli|[\"']mitsuba-ir[\"']\)|with_name\([\"']mitsuba-ir")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in sorted(unit.rglob("*.py")) if p.name != "test_architecture.py"
            for i, line in enumerate(p.read_text().splitlines(), 1) if spawn.search(line)]
    assert hits == []
    defs = [p.relative_to(ROOT).as_posix() for p in sorted(TESTS.rglob("*.py"))
            if re.search(r"with_name\([\"']mitsuba-ir[\"']\)|/ [\"']mitsuba-ir[\"']", p.read_text())]
    assert defs == ["tests/_cli.py"]
    p = _fresh_python(f"import sys; sys.path.insert(0, {str(ROOT)!r}); import tests.conftest; "
                      "print(sorted(m for m in ('mitsuba', 'drjit') if m in sys.modules))")
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stderr


def test_one_csv_writer():
    """Every table is written by io.files.write_csv (atomic, no NaN or inf): no other module makes a csv writer."""
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in _sources() if p.relative_to(PACKAGE).as_posix() != "io/files.py"
            for i, line in enumerate(p.read_text().splitlines(), 1) if re.search(r"csv\.(writer|DictWriter)\(", line)]
    assert hits == []


#: the kernel's modules of Dr.Jit code (imported lazily, after kernel.runtime has located libLLVM)
DRJIT_MODULES = ("drutil.py", "lobe_quadrature.py")


def test_no_module_imports_mitsuba_or_drjit_at_import():
    """Every module of the package imports at its top (their dependencies in plain sight), and none of them loads
    Mitsuba or Dr.Jit doing so: kernel.runtime locates libLLVM on first use, before Dr.Jit loads (the plugins and
    kernel.drutil and kernel.lobe_quadrature, which are Dr.Jit code, are imported by the kernel after that)."""
    mods = [".".join(p.relative_to(ROOT).with_suffix("").parts).replace(".__init__", "") for p in _sources()
            if "plugins" not in p.parts and "examples" not in p.parts and p.name not in DRJIT_MODULES]
    code = ("import importlib, sys\n"
            f"for m in {mods!r}:\n"
            "    importlib.import_module(m)\n"
            "print(sorted(m for m in ('mitsuba', 'drjit') if m in sys.modules))\n")
    p = _fresh_python(code)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip() == "[]"


def test_the_command_line_loads_its_commands_without_numpy():
    """``mitsuba-ir --help`` imports the app (its command modules load when one is resolved, tests/cli/test_help.py)
    and no NumPy, SciPy, Mitsuba or Dr.Jit; a command module loads none of them either (a command's library loads
    when it runs)."""
    p = _fresh_python("import sys, mitsuba_ir.cli.main, mitsuba_ir.cli.app as A; A.load_commands(); "
                      "print(sorted(m for m in ('numpy', 'scipy', 'mitsuba', 'drjit', 'matplotlib') if m in sys.modules))")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"


def test_every_function_local_import_says_why():
    """Imports are at module top; the few inside functions (a heavy or optional dependency, Dr.Jit after libLLVM is
    located, the command modules' libraries that --help does not load) carry a one-line ``lazy:`` reason."""
    bad = []
    for p in (q for q in _sources() if "examples" not in q.parts):  # (the examples are a user's scripts)
        src = p.read_text()
        lines = src.splitlines()
        tree = ast.parse(src)
        top = {id(n) for n in tree.body}
        top |= {id(x) for n in tree.body if isinstance(n, ast.If) for x in n.body}  # if TYPE_CHECKING: ...
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in top:
                here = " ".join(lines[node.lineno - 2:node.end_lineno])
                if "lazy" not in here:
                    bad.append(f"{p.relative_to(ROOT)}:{node.lineno}")
    assert bad == []


def test_the_mutation_run_names_files_that_exist():
    """`make mutation`'s configuration (pyproject.toml [tool.mutmut]) mutates modules and runs test files that exist:
    its test paths once went stale when the tests moved into tiers, and the run then tested nothing."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    missing = [p for p in cfg["only_mutate"] + cfg["pytest_add_cli_args_test_selection"] if not (ROOT / p).is_file()]
    assert missing == []
