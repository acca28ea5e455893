"""The contract of every command, run on every command of the app.

A table of commands (``COMMANDS``: one row each, a valid command line with its inputs and outputs) crossed with
the bad inputs every command must refuse the same way (``CASES``): a missing input, a corrupt input, an output
that is a folder, an output under /proc, an output that is an input (or two outputs with one name), NaN / inf /
negative / zero numbers.  Each refusal: exit 2, exactly one stderr line ``mitsuba-ir: error: ...`` naming the problem,
no traceback, no file left, every input unchanged (SHA-256).  Then SIGTERM and SIGHUP at a progress line: exit 143 /
129, the last line says so, no file left.  A new command is covered by adding one row; a command of the app without
a row fails ``test_every_command_has_a_row``.
"""
from __future__ import annotations

import hashlib
import shutil
import signal
import subprocess
import threading
from pathlib import Path

import pytest

from mitsuba_ir.cli import plans
from tests._cli import EXE

ROOT = Path(__file__).resolve().parents[2]


def _exr(path: Path, band: str = "mwir") -> Path:
    from _images import uniform_image

    uniform_image(400.0, 1.0, band, n=32).write(path)
    return path


def _copy(src: Path, dst: Path) -> Path:
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_bytes(src.read_bytes())
    return dst


def _yaml(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


SWEEP = "grid:\n  target_distance_m: [15794]\nbands: [mwir]\nintegration_times_s: [1e-3]\nrender: {spp: 1, bins: 1}\n"
SEQ = "frames: 2\ndwell_s: 0.2\nbands: [mwir]\nestimate_every: 0\nspp: 1\nbins: 1\ncheck_frames: []\n"


# One row per command: (valid argv from the input and output folders, the input files it reads (for the corrupt /
# missing cases: the first is replaced), the output that a case turns into a folder/file or moves to /proc, and
# whether that output is a folder; numeric options to poison).
def _row(argv, inputs=(), out=None, out_is_folder=False, numbers=(), same=None):
    return {"argv": argv, "inputs": inputs, "out": out, "folder": out_is_folder, "numbers": numbers, "same": same}


def _commands(i: Path, o: Path) -> dict:
    """The rows, with their inputs written into ``i``."""
    u, m, l_ = _exr(i / "u.exr"), _exr(i / "m.exr"), _exr(i / "l.exr", "lwir")
    spec, seq = _yaml(i / "sweep.yaml", SWEEP), _yaml(i / "seq.yaml", SEQ)
    return {
        "render": _row(["render", "detec_mwir", "-o", o / "r.exr", "--bins", "1", "--spp", "1"], (), o / "r.exr",
                       numbers=[("--spp", "0"), ("--bins", "-1")],
                       same=lambda: ["render", "detec_mwir", "--mesh", u, "-o", u]),
        "camera": _row(["camera", u, "-o", o / "c.exr"], [u], o / "c.exr",
                       numbers=[("--integration-time", "nan"), ("--integration-time", "-1"),
                                ("--integration-time", "0"), ("--full-well", "inf"), ("--adc-bits", "0"),
                                ("--adc-bits", "33"), ("--prnu-percent", "-1"), ("--dsnu-e", "nan"),
                                ("--dead-pixel-rate", "1.5"), ("--nuc", "300,300"), ("--output-level", "dn"),
                                ("--los-rate-urad-s", "nan,0"), ("--los-rate-urad-s", "5"), ("--row-time-us", "-1"),
                                ("--jitter-psd", i / "no_such_psd.csv"), ("--jitter-psd", u),
                                ("--defect-map", i / "no_such_defects.csv"), ("--defect-map", u),
                                ("--readout", "nosuch=1"), ("--readout", "stuck_pixel_rate=2"),
                                ("--readout", "prnu_percent")],
                       same=lambda: ["camera", u, "-o", u]),
        "simulate": _row(["simulate", "detec_mwir", "-o", o / "s.exr", "--bins", "1", "--spp", "1"], (), o / "s.exr",
                         numbers=[("--integration-time", "nan"), ("--integration-time", "0"),
                                  ("--los-rate-urad-s", "1,inf"), ("--row-time-us", "nan"),
                                  ("--readout", "prnu_percent=nan")],
                         same=lambda: ["simulate", "detec_mwir", "-o", o / "s.exr", "--save-render",
                                       o / "s_irradiance.exr"]),
        "study": _row(["study", "--quick", "-o", o / "st"], (), o / "st", True, numbers=[("--spp", "0")]),
        "retrieve": _row(["retrieve", m, l_, "-o", o / "rt"], [m, l_], o / "rt", True,
                         numbers=[("--integration-time", "inf"), ("--integration-time", "-1e-3"),
                                  ("--smoothness", "nan"), ("--texel", "0"), ("--coverage", "1"),
                                  ("--coverage", "-5"), ("--presets", "mwir_insb_14bit"),
                                  ("--presets", "mwir_insb_14bit,nosuch"), ("--presets", "ideal,ideal")],
                         same=lambda: ["retrieve", _copy(m, o / "rt" / "maps.exr"), _copy(l_, o / "rt" / "summary.json"),
                                       "--method", "thesis", "-o", o / "rt"]),
        "scenes": _row(["scenes", "--copy-to", o / "sc"], (), o / "sc", True),
        "examples": _row(["examples", "--copy-to", o / "ex"], (), o / "ex", True),
        "sweep": _row(["sweep", spec, "-o", o / "sw.nc"], [spec], o / "sw.nc",
                      numbers=[("--workers", "0")],
                      same=lambda: ["sweep", _yaml(i / "sw.nc", SWEEP), "-o", i / "sw.nc"]),
        "atmosphere": _row(["atmosphere", "-o", o / "a.nc"], (), o / "a.nc",
                           numbers=[("--visibility-m", "nan"), ("--range-m", "-1"), ("--lat", "inf"),
                                    ("--frames", "0"), ("--trajectory", i / "no_such_trajectory.yaml"),
                                    ("--trajectory", u)]),
        "bench": _row(["bench", "--quick", "-o", o / "b"], (), o / "b", True),
        "heat": _row(["heat", "-o", o / "T.nc", "--dwell-s", "0.2"], (), o / "T.nc",
                     numbers=[("--power-w", "nan"), ("--length-m", "inf"), ("--dt-s", "1e-9"), ("--spacing-m", "10"),
                              ("--power-w", "-5")]),
        "sequence": _row(["sequence", seq, "-o", o / "seq"], [seq], o / "seq", True,
                         numbers=[("--systematics", "nan"), ("--systematics", "1.5")],
                         same=lambda: ["sequence", _yaml(o / "seq" / "sequence.nc", SEQ), "-o", o / "seq"]),
        "demo": _row(["demo", "--quick", "--out-dir", o / "d"], (), o / "d", True, numbers=[("--bins", "0")]),
        "characterize": _row(["characterize", "--preset", "mwir_insb_14bit", "-o", o / "ch"], (), o / "ch", True,
                             numbers=[("--integration-time", "nan"), ("--adc-bits", "0"), ("--prnu-percent", "-2"),
                                      ("--nuc", "290"), ("--dead-pixel-rate", "-0.1"), ("--full-well", "0"),
                                      ("--readout", "adc_bits=12.5")]),
    }


def _run(argv, cwd, timeout=240):
    return subprocess.run([str(EXE), *map(str, argv)], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _snapshot(root: Path) -> dict:
    return {p: (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir") for p in sorted(root.rglob("*"))}


def _assert_refused(p, before: dict, root: Path, needle: str | None = None):
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert "Traceback" not in p.stderr, p.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("mitsuba-ir: error: "), p.stderr
    if needle is not None:
        assert needle.lower() in lines[0].lower(), lines[0]
    after = _snapshot(root)
    assert after == before, ({k for k in after if k not in before}, {k for k in before if k not in after},
                             [k for k in before if k in after and before[k] != after[k]])


CASES = ("missing input", "corrupt input", "output is a folder/file", "output under /proc", "output is an input",
         "bad numbers")


def _case_argv(case: str, row: dict, i: Path, o: Path):
    """(argv, text the one line must contain), or None where the case does not apply to the row."""
    argv = list(row["argv"])
    if case in ("missing input", "corrupt input"):
        if not row["inputs"]:
            return None
        src = row["inputs"][0]
        if case == "missing input":
            return [i / "nosuch" / src.name if a == src else a for a in argv], "nosuch"
        src.write_bytes(b"\x00garbage: not this file's format\n{[")
        return argv, src.name
    if case == "output is a folder/file":
        out = row["out"]
        if row["folder"]:
            out.write_text("a file where the folder goes")
            return argv, "not a folder"
        out.mkdir(parents=True)
        return argv, "folder"
    if case == "output under /proc":
        return [Path("/proc/mitsuba-ir-contract") / Path(a).name if a == row["out"] else a for a in argv], "/proc"
    if case == "output is an input":
        if not row["same"]:
            return None
        argv = row["same"]()
        return argv, ("one file" if "--save-render" in argv else "also an input")
    raise AssertionError(case)


def test_every_command_has_a_row_and_a_plan(tmp_path):
    """Every command of the app is in the table and declares its output plan (the contract decorator)."""
    from mitsuba_ir.cli.app import app, load_commands

    load_commands()
    names = {c.name or c.callback.__name__ for c in app.registered_commands}
    (tmp_path / "i").mkdir()
    assert names == set(_commands(tmp_path / "i", tmp_path / "o"))
    for c in app.registered_commands:
        assert getattr(c.callback, "output_plan", None) is not None, c.callback.__name__
        assert getattr(plans, c.callback.__name__, None) is c.callback.output_plan or \
            c.callback.output_plan is plans.copy_to, c.callback.__name__


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(["render", "camera", "simulate", "study", "retrieve", "scenes", "examples",
                                             "sweep", "atmosphere", "bench", "heat", "sequence", "demo",
                                             "characterize"]))
def test_every_command_refuses_bad_input_in_one_line_and_leaves_everything_as_it_was(tmp_path, command):
    for case in CASES:
        root = tmp_path / case.replace(" ", "_").replace("/", "_")
        i, o = root / "in", root / "out"
        i.mkdir(parents=True)
        o.mkdir()
        row = _commands(i, o)[command]
        if case == "bad numbers":
            for opt, val in row["numbers"]:
                before = _snapshot(root)
                _assert_refused(_run([*row["argv"], opt, val], root), before, root, opt)
            continue
        got = _case_argv(case, row, i, o)
        if got is None:
            continue
        argv, needle = got
        before = _snapshot(root)
        _assert_refused(_run(argv, root), before, root, needle)


def _signal_at(argv, text: str, sig, cwd: Path):
    # the child with SIGHUP at its default, as from a terminal: under nohup (a runner's or a user's) it would inherit
    # SIGHUP ignored, which the CLI honours on purpose
    proc = subprocess.Popen([str(EXE), *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_DFL))
    lines, seen = [], threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if text in line:
                seen.set()
        seen.set()

    t = threading.Thread(target=read, daemon=True)
    t.start()
    seen.wait(timeout=300)
    alive = proc.poll() is None  # the signal lands mid-work (not after the command ended, on a loaded machine)
    proc.send_signal(sig)
    proc.stdout.read()
    proc.wait(timeout=300)
    t.join(timeout=30)
    return proc.returncode, "".join(lines), alive


@pytest.mark.slow
@pytest.mark.parametrize("command,text,sig", [
    ("render", "progress: detec_mwir.xml", signal.SIGTERM),
    ("heat", "progress: heat", signal.SIGTERM),
    ("sequence", "progress: render mwir", signal.SIGTERM),
    ("study", "progress: study", signal.SIGHUP),
    ("simulate", "progress: detec_mwir.xml", signal.SIGTERM),
])
def test_sigterm_and_sighup_clean_up_and_exit_128_plus_the_signal(tmp_path, command, text, sig):
    """What a batch scheduler or ``timeout`` sends: the clean-up of Ctrl-C, one line, exit 143 (SIGTERM) or 129
    (SIGHUP); no output and no temporary left (before: exit -15, a ``.part`` file, ``seq/work/``)."""
    i, o = tmp_path / "in", tmp_path / "out"
    i.mkdir()
    o.mkdir()
    row = _commands(i, o)[command]
    argv = list(row["argv"])
    if command == "heat":
        argv[argv.index("--dwell-s") + 1] = "40"  # long enough to be mid-work (800 steps)
    if command in ("render", "simulate"):
        argv = [command, "detec_mwir", "-o", o / "r.exr", "--bins", "4"]
    before = _snapshot(o)
    for _ in range(3):  # a short command (study --quick: ~10 s) can finish its work before a loaded machine's
        rc, err, alive = _signal_at(argv, text, sig, tmp_path)  # signal lands (then it is only recorded: exit 0)
        if alive and rc != 0:
            break
        shutil.rmtree(o)  # that run's complete result; the next try starts from the same empty folder
        o.mkdir()
    assert alive and rc != 0, ("the command finished before the signal took effect, three times", rc, err[-500:])
    assert rc == 128 + sig, (rc, err[-2000:])
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert last == ("mitsuba-ir: terminated (SIGTERM)" if sig == signal.SIGTERM else "mitsuba-ir: hung up (SIGHUP)")
    assert "Traceback" not in err
    assert _snapshot(o) == before, set(_snapshot(o)) - set(before)


@pytest.mark.slow
def test_heat_no_losses_keeps_the_laser_on(tmp_path):
    """``--no-losses`` removes radiation and convection only: the peak is at least the one with losses (it once
    zeroed the emissivity, Kirchhoff's absorptivity with it, and printed 300.0 K under 35 kW)."""
    import xarray as xr

    peaks = {}
    for name, extra in (("losses", []), ("none", ["--no-losses"])):
        p = _run(["heat", "-o", tmp_path / f"{name}.nc", "--dwell-s", "0.5", "-q", *extra], tmp_path)
        assert p.returncode == 0, p.stderr
        with xr.open_dataset(tmp_path / f"{name}.nc") as ds:
            peaks[name] = float(ds["peak_temperature_k"][-1])
            assert float(ds.attrs["max_energy_residual"]) < 1e-9
    assert peaks["losses"] > 340.0  # 35 kW for 0.5 s raise the spot by ~50 K
    assert peaks["none"] >= peaks["losses"]


@pytest.mark.slow
def test_a_sequence_rerun_replaces_the_earlier_result_as_a_set(tmp_path):
    """A re-run into the same folder with fewer frames and one band leaves none of the earlier run's frame EXRs, its
    other band's GIF or its power fit (they once stayed beside the new sequence.nc), and no work/ folder."""
    two = _yaml(tmp_path / "two.yaml", SEQ.replace("bands: [mwir]", "bands: [mwir, lwir]").replace("frames: 2", "frames: 3"))
    one = _yaml(tmp_path / "one.yaml", SEQ)
    out = tmp_path / "seq"
    p = _run(["-q", "sequence", two, "-o", out, "--fit-power"], tmp_path)
    assert p.returncode == 0, p.stderr
    assert {f.name for f in (out / "frames").iterdir()} == {f"{b}_{i:04d}.exr" for b in ("mwir", "lwir") for i in range(3)}
    assert (out / "power_fit.json").is_file() and (out / "frames_lwir.gif").is_file()
    p = _run(["-q", "sequence", one, "-o", out], tmp_path)
    assert p.returncode == 0, p.stderr
    assert {f.name for f in (out / "frames").iterdir()} == {"mwir_0000.exr", "mwir_0001.exr"}
    assert not (out / "power_fit.json").exists() and not (out / "frames_lwir.gif").exists()
    assert not (out / "work").exists() and "removed an earlier run's" in p.stdout
    assert sorted(f.name for f in tmp_path.iterdir()) == ["one.yaml", "seq", "two.yaml"]  # no temporary left
