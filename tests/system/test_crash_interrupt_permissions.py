"""A render path that cannot crash, Ctrl-C from the first second, outputs that honour the umask."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.scene.shipped import HERE as SHIPPED
from tests._cli import EXE

ROOT = Path(__file__).resolve().parents[2]
SCENES = SHIPPED


# --- the crash: a NaN direction became the lobe table's row 0x80000000 -------------------------------
@pytest.mark.slow
@pytest.mark.isolated
def test_lobe_table_lookup_of_nan_is_nan_and_never_reads_outside_the_table(mi_spectral):
    """interp_table with NaN / +-inf / out-of-range cos(theta): NaN propagates, the others clamp to the
    table's ends (x = 0 and x = 1 rows), and no lookup leaves the table.  The old index rule
    (floor(NaN) -> UInt32 0x80000000, a packet gather 32 GiB before the table) killed this process
    with SIGSEGV in 3 of 5 tries per evaluation; here 12 fresh tables are read."""
    import drjit as dr

    mi = mi_spectral
    from mitsuba_ir.kernel.drutil import dr_namespace, sr_device_table
    from mitsuba_ir.physics import sandford_robertson as S

    assert dr.flag(dr.JitFlag.PacketOps)  # the packet gather is the path that crashed
    packed = S.lobe_tables(0.05, 0.0042).packed(True)
    cos = np.array([np.nan, np.inf, -np.inf, -3.0, 7.0, 0.0, 1.0, 0.25], np.float32)
    # independent: the table's own rows at x = sqrt(cos) (NX - 1) for the finite, clamped inputs
    want = {1: packed[-1], 2: packed[0], 3: packed[0], 4: packed[-1], 5: packed[0], 6: packed[-1]}
    for k in range(12):
        table = sr_device_table(packed * (1.0 + k * 1e-3))
        r = S.interp_table(dr_namespace(), table, mi.Float(np.tile(cos, 512)))
        got = np.stack([np.array(c) for c in r], axis=1)[: len(cos)]
        assert np.all(np.isnan(got[0])), got[0]
        for j, row in want.items():
            np.testing.assert_allclose(got[j], row * (1.0 + k * 1e-3), rtol=1e-5)
    # the NumPy path takes the same rule (before: int64(NaN) indexed the table with garbage)
    got_np = S.interp_table(S.NP, packed, cos)
    assert np.all(np.isnan(got_np[0])) and np.allclose(got_np[2], packed[0])


@pytest.mark.slow
@pytest.mark.isolated
def test_sr_bsdf_with_nan_directions_returns_zero_without_crashing(mi_spectral):
    """BSDF eval/pdf/sample with NaN directions (what a degenerate half-vector or an invalid hit hands
    the plugin): zero value, zero pdf, zero weight; finite lanes beside them are unchanged."""
    import drjit as dr

    mi = mi_spectral
    from mitsuba_ir.physics import sandford_robertson as S

    Gb = S.G(0.05)
    bsdf = mi.load_dict({"type": "sandford_robertson", "emissivity": 0.3 * Gb, "diffuse_reflectivity": 0.2 * Gb,
                         "b": 0.05, "e": 0.0042, "cutoff": True})
    n = 4096
    nan = np.full(n, np.nan, np.float32)
    one = np.ones(n, np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wavelengths = dr.full(mi.Spectrum, 10000.0, n)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Vector3f(0, 0, 1)
    ctx = mi.BSDFContext()
    for _k in range(6):
        si.wi = mi.Vector3f(np.where(np.arange(n) % 2 == 0, nan, 0.0), 0.0 * one, np.where(np.arange(n) % 2 == 0, nan, 1.0))
        wo = mi.Vector3f(nan, nan, nan)
        v = np.array(bsdf.eval(ctx, si, wo)[0])
        p = np.array(bsdf.pdf(ctx, si, wo))
        _, w = bsdf.sample(ctx, si, mi.Float(np.full(n, 0.3, np.float32)), mi.Point2f(0.5 * one, 0.5 * one))
        assert np.all(v == 0) and np.all(p == 0), (v[:4], p[:4])
        w = np.array(w[0])
        assert np.all(w[0::2] == 0) and np.all(np.isfinite(w)) and np.all(w[1::2] > 0)


@pytest.mark.slow
def test_isolated_marker_fails_a_crashing_test_alone_and_the_run_reaches_its_summary(tmp_path):
    """The helper (conftest.py): a SIGSEGV in an isolated test is one failure naming the signal and the
    test, and the tests after it still run."""
    (tmp_path / "conftest.py").write_text((ROOT / "tests" / "conftest.py").read_text())
    (tmp_path / "test_x.py").write_text(
        "import os, signal, sys, pytest\n"
        "@pytest.mark.isolated\n"
        "def test_dies():\n"
        "    sys.stderr.write('about to die\\n'); sys.stderr.flush()\n"
        "    os.kill(os.getpid(), signal.SIGSEGV)\n"
        "@pytest.mark.isolated\n"
        "def test_lives():\n"
        "    assert 1 + 1 == 2\n"
        "def test_after():\n"
        "    assert True\n")
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "1 failed, 2 passed" in p.stdout, p.stdout
    assert "test_dies" in p.stdout and "died with SIGSEGV" in p.stdout and "about to die" in p.stdout


# --- Ctrl-C at any moment ---------------------------------------------------------------------------
def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # what a background job of a script inherits


def _sigint_after(argv, delay_s, cwd):
    """Start ``mitsuba-ir ARGV`` with SIGINT ignored (as a background job is) and send SIGINT: after ``delay_s``
    seconds (a number: the imports, the scene load), or as soon as a stderr line contains ``delay_s`` (a string: a
    progress line of the work itself, so that the command is mid-work however fast it has become). Returns (exit
    code, stderr)."""
    import threading

    proc = subprocess.Popen([str(EXE), *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, preexec_fn=_ignore_sigint)
    lines, seen = [], threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if isinstance(delay_s, str) and delay_s in line:
                seen.set()
        seen.set()  # stderr closed: the command ended before the text came (the test then fails on its code)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if isinstance(delay_s, str):
        seen.wait(timeout=300)
    else:
        time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    proc.stdout.read()
    proc.wait(timeout=300)
    reader.join(timeout=30)
    return proc.returncode, "".join(lines)


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.2, 1.0, 2.5, "diffuse (closed form)"])
def test_sigint_at_any_moment_of_a_render_exits_130_and_leaves_no_file(tmp_path, delay_s):
    """SIGINT during the imports (0.2, 1 s), the scene load and first kernels (2.5 s) or the passes (when the
    progress reaches the diffuse layer, before the specular pass),
    with the process started with SIGINT ignored, as a background job is: exit 130, one line, no file.
    (Before: at 1-6 s the render ran to its end, wrote its file and exited 0.)"""
    rc, err = _sigint_after(["render", SCENES / "detec_mwir.xml", "-o", tmp_path / "x.exr"], delay_s, tmp_path)
    assert rc == 130, err
    assert err.replace("\r", "\n").strip().splitlines()[-1] == "mitsuba-ir: interrupted"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.3, 3.0])
def test_sigint_during_the_study_exits_130_and_leaves_no_file(tmp_path, delay_s):
    rc, err = _sigint_after(["study", "--quick", "-o", tmp_path / "s"], delay_s, tmp_path)
    assert rc == 130, err
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert files == [], files


# --- outputs honour the umask --------------------------------------------------------------------------
@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_outputs_get_the_permissions_the_umask_gives(tmp_path, umask):
    """Every writer goes through _io.atomic_output (mkstemp makes 0600): the finished file must have
    0666 & ~umask, as a plain open() gives -- checked for text, a NumPy CSV and a spectral EXR."""
    from mitsuba_ir.io import files as _io
    from mitsuba_ir.io.spectral_exr import SpectralImage

    old = os.umask(umask)
    try:
        ref = tmp_path / "ref.txt"
        ref.write_text("x")  # what open() gives under this umask
        _io.write_text(tmp_path / "a.json", "{}")
        with _io.atomic_output(tmp_path / "b.csv") as t:
            np.savetxt(t, np.ones((2, 2)))
        SpectralImage(np.array([4e-6, 4.1e-6]), {"": np.ones((2, 4, 4), np.float32)}).write(tmp_path / "c.exr")
    finally:
        os.umask(old)
    want = 0o666 & ~umask
    assert (ref.stat().st_mode & 0o777) == want
    for name in ("a.json", "b.csv", "c.exr"):
        assert (tmp_path / name).stat().st_mode & 0o777 == want, name


def _uniform_exr(path, band="mwir", n=32):
    from _images import uniform_image

    uniform_image(400.0, 1.0, band, n=n).write(path)
    return path


_COMMANDS = {
    "camera": lambda d, i: ["camera", str(_uniform_exr(i / "u.exr")), "-o", str(d / "c.exr")],
    "retrieve": lambda d, i: ["retrieve", str(_uniform_exr(i / "m.exr")), str(_uniform_exr(i / "l.exr", "lwir")),
                              "-o", str(d / "r")],
    "demo": lambda d, i: ["demo", "--quick", "--out-dir", str(d)],
    "bench": lambda d, i: ["bench", "--quick", "-o", str(d)],
    "sweep": lambda d, i: ["sweep", str(ROOT / "mitsuba_ir" / "examples" / "sweep_range_temperature.yaml"), "-o",
                           str(d / "s.nc")],
}


@pytest.mark.slow
@pytest.mark.parametrize("command,delay_s", [("camera", 0.3), ("retrieve", 0.3), ("demo", 0.3),
                                             ("demo", "render LWIR: coverage"), ("bench", 0.3),
                                             ("bench", "bench: mwir: reference"), ("sweep", 0.3),
                                             ("sweep", "(25 %")])  # a task done or failed (no LOWTRAN7)
def test_sigint_stops_every_command_with_130_and_no_output(tmp_path, command, delay_s):
    """Every command, during its imports (0.3 s) and, for the long ones, mid-work (at a progress line): exit 130,
    the last line
    'mitsuba-ir: interrupted', no output file (a sweep's cache keeps only complete task files, by design)."""
    d, i = tmp_path / "out", tmp_path / "in"
    d.mkdir()
    i.mkdir()
    rc, err = _sigint_after(_COMMANDS[command](d, i), delay_s, tmp_path)
    assert rc == 130, err
    assert err.replace("\r", "\n").strip().splitlines()[-1] == "mitsuba-ir: interrupted"
    left = [p for p in d.rglob("*") if p.is_file() and not (p.parent.name == "sweep_cache" and p.suffix == ".json")]
    assert left == [], left


def test_removed_on_interrupt_removes_only_what_the_block_created(tmp_path):
    """A pre-existing file and folder survive, new files and folders go, kept files stay (with their folder), and
    nothing is removed when the block ends normally or with another exception."""
    from mitsuba_ir.io.files import removed_on_interrupt

    (tmp_path / "old.txt").write_text("mine")
    (tmp_path / "olddir").mkdir()
    (tmp_path / "olddir" / "a").write_text("mine")
    with pytest.raises(KeyboardInterrupt):
        with removed_on_interrupt(tmp_path, keep=lambda p: p.name == "keep.json"):
            (tmp_path / "new.txt").write_text("x")
            (tmp_path / "olddir" / "b").write_text("x")
            (tmp_path / "newdir" / "deep").mkdir(parents=True)
            (tmp_path / "newdir" / "deep" / "c").write_text("x")
            (tmp_path / "cache").mkdir()
            (tmp_path / "cache" / "keep.json").write_text("{}")
            raise KeyboardInterrupt
    left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    assert left == ["cache", "cache/keep.json", "old.txt", "olddir", "olddir/a"], left
    # prefix: only names starting with it; a folder the block created is removed with its contents
    sub = tmp_path / "made"
    with pytest.raises(KeyboardInterrupt):
        with removed_on_interrupt(sub):
            sub.mkdir()
            (sub / "f").write_text("x")
            raise KeyboardInterrupt
    assert not sub.exists()
    with pytest.raises(KeyboardInterrupt):
        with removed_on_interrupt(tmp_path, prefix="out"):
            (tmp_path / "out.exr").write_text("x")
            (tmp_path / "other.exr").write_text("x")
            raise KeyboardInterrupt
    assert not (tmp_path / "out.exr").exists() and (tmp_path / "other.exr").exists()
    for exc in (None, ValueError):
        try:
            with removed_on_interrupt(tmp_path):
                (tmp_path / "done.txt").write_text("x")
                if exc:
                    raise exc("boom")
        except ValueError:
            pass
        assert (tmp_path / "done.txt").exists()


def test_a_recorded_sigint_raises_once():
    """_interrupt: a signal recorded by the handler raises KeyboardInterrupt at the next check, once (a long-lived
    Python session must not refuse every later write after one Ctrl-C)."""
    from mitsuba_ir.io import interrupt as _interrupt

    _interrupt.check()  # nothing recorded: no exception
    _interrupt.request()
    with pytest.raises(KeyboardInterrupt):
        _interrupt.check()
    _interrupt.check()  # forgotten after raising
    with pytest.raises(KeyboardInterrupt):
        _interrupt.handler(signal.SIGINT, None)  # the CLI's handler raises ...
    with pytest.raises(KeyboardInterrupt):
        _interrupt.check()  # ... and records, for code that swallowed the first exception


def test_ctrl_c_inside_a_lazy_import_is_an_interrupt(monkeypatch, capsys):
    """Ctrl-C while a command imports an extension module lazily (seen: SciPy's HiGHS mid-study) raises
    ``ImportError: initialization failed`` *caused by* the KeyboardInterrupt: the CLI still exits 130 with one line,
    and an ImportError of its own stays an error (a traceback, not 130)."""
    import typer.main as typer_main

    from mitsuba_ir.cli import main as M

    def interrupted_import(*a, **k):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise ImportError("initialization failed") from ki

    monkeypatch.setattr(typer_main, "get_command", lambda app: interrupted_import)
    monkeypatch.setattr("sys.argv", ["mitsuba-ir", "scenes"])
    monkeypatch.setattr("signal.signal", lambda *a: None)  # (main() would install its handler in pytest)
    with pytest.raises(SystemExit) as e:
        M.main()
    assert e.value.code == 130 and capsys.readouterr().err.strip() == "mitsuba-ir: interrupted"

    def plain_import_error(*a, **k):
        raise ImportError("no module named foo")

    monkeypatch.setattr(typer_main, "get_command", lambda app: plain_import_error)
    with pytest.raises(ImportError, match="foo"):
        M.main()
    assert M.interrupted_by(ValueError("x")) is None


def test_a_signal_whose_exception_cpp_code_replaced_still_exits_by_the_signal(monkeypatch, capsys, tmp_path):
    """SIGTERM while a Python plugin's constructor runs inside Mitsuba's scene loader: the handler records it and
    raises, Mitsuba turns that into a RuntimeError of its own text (seen: a sequence's band set-up, exit 1 with a
    traceback instead of 143). kernel.runtime.load_scene raises the recorded signal's own exception, and the CLI
    exits by a recorded signal behind any failure (cli.main.signal_behind); with none recorded a RuntimeError stays
    an error."""
    import typer.main as typer_main

    from mitsuba_ir.cli import main as M
    from mitsuba_ir.io import interrupt as _interrupt
    from mitsuba_ir.kernel import runtime

    saved = _interrupt._requested, _interrupt._last
    try:
        _signal_lost_in_cpp(monkeypatch, capsys, tmp_path, typer_main, M, _interrupt, runtime)
    finally:  # nothing recorded may outlive the test: a later check() would raise in this process
        _interrupt._requested, _interrupt._last = saved


def _signal_lost_in_cpp(monkeypatch, capsys, tmp_path, typer_main, M, _interrupt, runtime):
    class FakeMi:
        @staticmethod
        def load_file(*a, **k):
            try:
                _interrupt.handler(signal.SIGTERM, None)
            except KeyboardInterrupt:
                raise RuntimeError("[xml.cpp:1234] Error while loading: Terminated: 15") from None

    with pytest.raises(_interrupt.Terminated):
        runtime.load_scene(FakeMi, tmp_path / "scene.xml")
    assert _interrupt.pending() is None  # raised once

    def lost(*a, **k):
        _interrupt.request(signal.SIGTERM)
        raise RuntimeError("Terminated: 15")

    monkeypatch.setattr(typer_main, "get_command", lambda app: lost)
    monkeypatch.setattr("sys.argv", ["mitsuba-ir", "scenes"])
    monkeypatch.setattr("signal.signal", lambda *a: None)  # (main() would install its handler in pytest)
    with pytest.raises(SystemExit) as e:
        M.main()
    assert e.value.code == 143 and capsys.readouterr().err.strip() == "mitsuba-ir: terminated (SIGTERM)"
    _interrupt._requested = None  # (the CLI exited: nothing recorded stays)

    def plain(*a, **k):
        raise RuntimeError("a bug")

    monkeypatch.setattr(typer_main, "get_command", lambda app: plain)
    with pytest.raises(RuntimeError, match="a bug"):
        M.main()
