"""The package's one JSON, CSV and listing helpers (mitsuba_ir.io.files): no NaN or inf ever reaches a file, every
bad key named; the CSV's exact bytes and rows read back; the small CSV reader's comments, line ends and messages."""
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.io import files as F


def test_json_refuses_every_non_finite_value_naming_each_key(tmp_path):
    """A NaN or inf anywhere -- first or last in a list, nested in dicts, a NumPy float or array, a complex -- is
    refused before anything is written, the message naming the first five keys and how many more."""
    obj = {"a": [math.nan, 1.0, 2.0], "b": {"c": np.float32("inf"), "d": [1, [2.0, -math.inf]]},
           "e": np.array([1.0, np.nan]), "f": np.array([1 + 1j, complex(math.nan, 0)]), "g": 3.0,
           "h": [0.0, math.nan], "i": math.nan}
    assert F.non_finite_keys(obj) == ["a[0]", "b.c", "b.d[1][1]", "e", "f", "h[1]", "i"]
    assert F.non_finite_keys(math.nan) == ["(value)"] and F.non_finite_keys(np.array([np.inf])) == ["(value)"]
    assert F.non_finite_keys({"ints": np.array([1, 2]), "s": "nan", "n": None}) == []
    out = tmp_path / "x.json"
    with pytest.raises(F.OutputError) as e:
        F.write_json(out, obj)
    assert str(e.value) == (f"refusing to write {out}: non-finite value(s) (NaN or inf) at a[0], b.c, b.d[1][1], e, f"
                            " and 2 more")
    assert not out.exists()
    with pytest.raises(F.OutputError, match=r"at a\[0\]$"):
        F.write_json(out, {"a": [math.nan]})
    for n, tail in ((5, "k4$"), (6, "k4 and 1 more$")):  # five named, the rest counted
        with pytest.raises(F.OutputError, match=tail):
            F.write_json(out, {f"k{i}": math.inf for i in range(n)})


def test_json_writes_what_json_reads_back_with_its_default(tmp_path):
    """Finite values through ``default`` (NumPy scalars here) read back equal, indented by one space a level, one
    trailing newline."""
    out = F.write_json(tmp_path / "y.json", {"x": np.float64(0.25), "n": np.int64(3), "l": [1, None]},
                       default=lambda o: o.item())
    text = out.read_text()
    assert json.loads(text) == {"x": 0.25, "n": 3, "l": [1, None]}
    assert text == json.dumps({"x": 0.25, "n": 3, "l": [1, None]}, indent=1) + "\n"
    with pytest.raises(TypeError):  # without the default an int64 is not JSON (NumPy's float64 is a float)
        F.write_json(tmp_path / "z.json", {"n": np.int64(3)})


def test_csv_bytes_rows_and_missing_cells(tmp_path):
    """The rows as bytes: '\\n' between rows by default ('\\r\\n' when asked), a mapping's missing column an empty
    cell, keys beyond the header ignored; a non-finite float refused naming the column, or blank."""
    p = F.write_csv(tmp_path / "t.csv", ["a", "b"], [{"a": 1, "z": 9}, [2.5, "x"]])
    assert p.read_bytes() == b"a,b\n1,\n2.5,x\n"
    p = F.write_csv(tmp_path / "u.csv", ["a"], [[1]], line_end="\r\n")
    assert p.read_bytes() == b"a\r\n1\r\n"
    with pytest.raises(ValueError, match="column b holds a non-finite value"):
        F.write_csv(tmp_path / "v.csv", ["a", "b"], [[1.0, math.nan]])
    assert not (tmp_path / "v.csv").exists()
    assert F.write_csv(tmp_path / "w.csv", ["a", "b"], [[1.0, math.inf]], non_finite="blank").read_bytes() == \
        b"a,b\n1.0,\n"


def test_the_small_csv_reader(tmp_path):
    """Comments (also indented) and blank lines skipped, CRLF line ends and a quoted field with a line break read as
    written; a missing column or an empty file named in one line."""
    p = tmp_path / "in.csv"
    p.write_bytes(b"# a comment\r\n   # an indented one\r\ntime_s,x\r\n\r\n0.5,\"two\r\nlines\"\r\n1.0,3\r\n")
    rows = F.read_csv_rows(p, ("time_s", "x"), "trajectory")
    assert rows == [{"time_s": "0.5", "x": "two\r\nlines"}, {"time_s": "1.0", "x": "3"}]
    with pytest.raises(ValueError) as e:
        F.read_csv_rows(p, ("time_s", "y", "z"), "trajectory")
    assert str(e.value) == f"trajectory {p} needs the columns time_s, y, z, got time_s, x"
    empty = tmp_path / "empty.csv"
    empty.write_text("# nothing\n")
    with pytest.raises(ValueError) as e:
        F.read_csv_rows(empty, ("a",), "table")
    assert str(e.value) == f"table {empty} needs the columns a, got none"


def test_listing_takes_the_prefix_and_its_hidden_temporaries_and_never_follows_links(tmp_path):
    """The top-level names starting with the prefix or with '.' + prefix (a temporary of it), everything under
    them; a linked folder listed but not entered."""
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "a.txt").write_text("x")
    (tmp_path / ".run.part").write_text("x")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "b.txt").write_text("x")
    os.symlink(tmp_path / "other", tmp_path / "run_link")
    got = {p.relative_to(tmp_path).as_posix() for p in F.listing(tmp_path, "run")}
    assert got == {"run", "run/a.txt", ".run.part", "run_link"}
    assert {p.relative_to(tmp_path).as_posix() for p in F.listing(tmp_path)} >= {"other/b.txt", "run_link"}
    assert "run_link/b.txt" not in {p.relative_to(tmp_path).as_posix() for p in F.listing(tmp_path)}
    assert F.listing(tmp_path / "missing") == set()


def test_an_unwritable_folder_is_named_with_its_role_and_the_oss_reason(tmp_path):
    """/proc refuses a new file even to root (os.access says yes there): the probe gives the OS's own words, and the
    message names the folder's role once ("output folder", "--scene-dir folder"), the folder and that reason; a
    folder that would be made inside a file names the file; the probe leaves nothing behind where it can write."""
    import tempfile

    from mitsuba_ir.io.files import OutputError, check_folder_writable, probe_writable
    try:  # the OS's own reason, found here independently ("No such file or directory" as root)
        os.close(tempfile.mkstemp(dir="/proc")[0])
        pytest.skip("/proc takes new files here")
    except OSError as exc:
        reason = exc.strerror
    assert probe_writable(Path("/proc")) == reason
    for what, label in (("output", "output folder"), ("--scene-dir folder", "--scene-dir folder")):
        with pytest.raises(OutputError) as e:
            check_folder_writable(Path("/proc/x"), what)
        assert str(e.value) == f"{label} /proc is not writable (creating a file there: {reason})"
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError) as e:
        check_folder_writable(tmp_path / "f" / "sub", "sequence")
    assert str(e.value) == f"sequence folder {tmp_path / 'f' / 'sub'} cannot be made: {tmp_path / 'f'} is a file, not a folder"
    assert probe_writable(tmp_path) is None and sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_an_output_path_is_checked_by_its_folder_and_named_as_output_by_default(tmp_path):
    from mitsuba_ir.io.files import OutputError, check_writable
    assert check_writable(tmp_path / "new" / "a.nc") == tmp_path / "new" / "a.nc" and not (tmp_path / "new").exists()
    with pytest.raises(OutputError) as e:
        check_writable(tmp_path)
    assert str(e.value) == f"output {tmp_path} is a folder, not a file"
    with pytest.raises(OutputError) as e:
        check_writable("/proc/a.nc")
    assert str(e.value).startswith("output folder /proc is not writable (creating a file there: ")


@pytest.mark.parametrize("what", ["probe", "atomic_output", "replace_folder"])
def test_a_ctrl_c_right_after_a_temporary_is_created_leaves_nothing(tmp_path, monkeypatch, what):
    """SIGINT delivered the moment mkstemp / mkdtemp has created its file or folder (the race a slow machine hit: a
    Ctrl-C during ``demo``'s output probe left ``.mitsuba-ir-probe-*``): the signal is held until it is removed or
    inside the clean-up's reach, then raises; nothing is left in the folder."""
    import signal
    import tempfile

    from mitsuba_ir.io.outputs import replace_folder

    def then_sigint(real):
        def make(*a, **k):
            out = real(*a, **k)
            signal.raise_signal(signal.SIGINT)
            return out
        return make

    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    monkeypatch.setattr(tempfile, "mkstemp", then_sigint(tempfile.mkstemp))
    monkeypatch.setattr(tempfile, "mkdtemp", then_sigint(tempfile.mkdtemp))
    try:
        with pytest.raises(KeyboardInterrupt):
            if what == "probe":
                F.probe_writable(tmp_path)
            elif what == "atomic_output":
                with F.atomic_output(tmp_path / "out.csv") as tmp:
                    tmp.write_text("a\n")
            else:
                replace_folder(tmp_path / "frames", lambda d: (d / "a.txt").write_text("a\n"))
    finally:
        signal.signal(signal.SIGINT, old)
    assert list(tmp_path.iterdir()) == []
