"""The machinery of the commands' contract, unit by unit: the output plan (overlaps through symlinks and hard links,
duplicates, unwritable folders tried for real, the clean-up of a failed run), folders replaced as a set (also under
concurrent writers), JSON without NaN, the signals, and the heating model's refusals and warnings."""
import os
import signal
import threading
from pathlib import Path

import numpy as np
import pytest

from mitsuba_ir.io import interrupt as _interrupt
from mitsuba_ir.io.files import OutputError, non_finite_keys, write_json
from mitsuba_ir.io.outputs import OutputPlan, replace_folder


def test_an_output_that_is_an_input_is_refused_through_symlinks_hard_links_and_folders(tmp_path):
    src = tmp_path / "r.exr"
    src.write_bytes(b"render")
    (tmp_path / "link.exr").symlink_to(src)
    os.link(src, tmp_path / "hard.exr")
    for out in (src, tmp_path / "link.exr", tmp_path / "hard.exr", tmp_path / "sub" / ".." / "r.exr"):
        with pytest.raises(OutputError, match="also an input"):
            OutputPlan().input(src, "render").output(out).check()
    with pytest.raises(OutputError, match="also an input"):  # a file the command writes into its output folder
        OutputPlan().input(src, "render").folder(tmp_path, files=("r.exr",)).check()
    OutputPlan().input(src, "render").folder(tmp_path, files=("maps.exr",)).check()  # another file: fine
    with pytest.raises(OutputError, match="inside"):  # a folder replaced as a set may not hold an input
        sub = tmp_path / "frames"
        sub.mkdir()
        (sub / "spec.yaml").write_text("x")
        OutputPlan().input(sub / "spec.yaml", "spec").folder(tmp_path, replace_set=("frames",)).check()


def test_two_outputs_with_one_name_folders_for_files_and_missing_inputs_are_refused(tmp_path):
    with pytest.raises(OutputError, match="one file"):
        OutputPlan().output(tmp_path / "o_irradiance.exr", "side output").output(tmp_path / "o_irradiance.exr").check()
    (tmp_path / "d.exr").mkdir()
    with pytest.raises(OutputError, match="is a folder, not a file"):
        OutputPlan().output(tmp_path / "d.exr").check()
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        OutputPlan().folder(tmp_path / "f").check()
    with pytest.raises(OutputError, match="cannot be made"):
        OutputPlan().output(tmp_path / "f" / "x.nc").check()
    with pytest.raises(OutputError, match="no such file"):
        OutputPlan().input(tmp_path / "nosuch.exr", "render").check()


def test_a_folder_is_writable_only_if_a_file_can_be_made_there():
    """/proc exists and root passes os.access there; only a real write says no."""
    assert os.path.isdir("/proc")
    for plan in (OutputPlan().output("/proc/x.exr"), OutputPlan().folder("/proc/mitsuba-ir/out"),
                 OutputPlan().store("/proc/x.zarr")):
        with pytest.raises(OutputError, match="not writable"):
            plan.check()


def test_the_guard_removes_what_a_failed_run_made_and_nothing_else(tmp_path):
    old = tmp_path / "out" / "earlier.csv"
    old.parent.mkdir()
    old.write_text("an earlier result")
    keep = tmp_path / "c.exr"
    keep.write_text("an earlier camera output")
    plan = OutputPlan().folder(tmp_path / "out").output(tmp_path / "new" / "deep" / "x.nc").output(keep)
    for exc in (ValueError("late"), KeyboardInterrupt(), _interrupt.Terminated(signal.SIGTERM), SystemExit(2)):
        with pytest.raises(type(exc)):
            with plan.guard():
                (tmp_path / "out" / "work").mkdir()
                (tmp_path / "out" / "work" / "skin.npy").write_text("x")
                (tmp_path / "out" / "sequence.nc").write_text("x")
                (tmp_path / "new" / "deep").mkdir(parents=True)
                (tmp_path / "new" / "deep" / "x.nc").write_text("x")
                raise exc
        assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == \
            ["c.exr", "out", "out/earlier.csv"]
        assert old.read_text() == "an earlier result" and keep.read_text() == "an earlier camera output"
    with plan.guard():  # success keeps everything
        (tmp_path / "out" / "sequence.nc").write_text("x")
    assert (tmp_path / "out" / "sequence.nc").exists()


def test_a_folder_replaced_as_a_set_loses_the_stale_files_and_survives_a_failed_write(tmp_path):
    target = tmp_path / "frames"

    def frames(n):
        def write(d):
            for i in range(n):
                (d / f"mwir_{i:04d}.exr").write_text(str(n))
        return write

    replace_folder(target, frames(5))
    replace_folder(target, frames(2))
    assert sorted(p.name for p in target.iterdir()) == ["mwir_0000.exr", "mwir_0001.exr"]

    def broken(d):
        (d / "half.exr").write_text("x")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        replace_folder(target, broken)
    assert sorted(p.name for p in target.iterdir()) == ["mwir_0000.exr", "mwir_0001.exr"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]  # no temporary left


def test_concurrent_writers_of_one_folder_each_land_whole(tmp_path):
    """zarr stores once raced (rmtree then rename: 14 of 60 writers raised); now each writer renames a complete folder
    and the last one wins."""
    target = tmp_path / "s.zarr"
    errors = []

    def writer(k):
        def write(d):
            for i in range(20):
                (d / f"chunk{i}").write_text(str(k))
        try:
            replace_folder(target, write)
        except Exception as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(24)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    vals = {p.read_text() for p in target.iterdir()}
    assert len(list(target.iterdir())) == 20 and len(vals) == 1  # one writer's complete set
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.zarr"]


def test_json_outputs_refuse_nan_and_inf_naming_the_key(tmp_path):
    assert non_finite_keys({"a": 1.0, "b": [1.0, float("nan")], "c": {"d": np.float32("inf")}}) == ["b[1]", "c.d"]
    assert non_finite_keys({"m": np.array([1.0, np.nan]), "ok": np.arange(3.0), "i": np.arange(3)}) == ["m"]
    with pytest.raises(OutputError, match=r"b\[1\], c\.d"):
        write_json(tmp_path / "s.json", {"a": 1.0, "b": [1.0, float("nan")], "c": {"d": np.float32("inf")}})
    assert not (tmp_path / "s.json").exists()
    write_json(tmp_path / "s.json", {"a": None, "b": 2.5})
    assert (tmp_path / "s.json").read_text().split() == ["{", '"a":', "null,", '"b":', "2.5", "}"]


def test_sigterm_and_sighup_raise_a_keyboard_interrupt_with_their_exit_status(monkeypatch):
    monkeypatch.setattr(_interrupt, "_last", None)  # (this process's record of signals, restored after)
    for s, code, text in ((signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)"),
                          (signal.SIGHUP, 129, "hung up (SIGHUP)")):
        with pytest.raises(KeyboardInterrupt) as e:
            _interrupt.handler(s, None)
        assert _interrupt.signum_of(e.value) == s and _interrupt.exit_code(s) == code
        assert _interrupt.message(s) == f"mitsuba-ir: {text}"
        assert (type(e.value) is KeyboardInterrupt) == (s == signal.SIGINT)
        with pytest.raises(KeyboardInterrupt) as e2:  # recorded: the next check raises it once more, then not
            _interrupt.check()
        assert _interrupt.signum_of(e2.value) == s
        _interrupt.check()


def test_scenario_values_are_checked_against_their_ranges_and_relations():
    """What a sweep's grid point may be (config.scenario.check_values): finite, lengths and temperatures > 0,
    reflectivities in [0, 1] summing to at most 1, an obscuration smaller than the aperture."""
    from mitsuba_ir.config.scenario import check_value, check_values

    check_values({"aperture_m": 0.6, "rho_spec": 0.5, "rho_diff": 0.5, "observer_altitude_m": 0.0})
    for name, v, msg in (("aperture_m", 0.0, "> 0"), ("target_distance_m", -1000.0, "> 0"),
                         ("r0_m", float("nan"), "finite"), ("rho_spec", 1.2, r"within \[0.0, 1.0\]"),
                         ("sun_zenith_deg", 181.0, "within"), ("peak_temperature_k", float("inf"), "finite")):
        with pytest.raises(ValueError, match=msg):
            check_value(name, v)
    with pytest.raises(ValueError, match="rho_spec \\+ rho_diff"):
        check_values({"rho_spec": 0.6, "rho_diff": 0.5})
    with pytest.raises(ValueError, match="smaller than aperture_m"):
        check_values({"obscuration_m": 0.6})


# --- the heating model's refusals and warnings ---------------------------------------------------------------
def test_heating_refuses_what_it_cannot_resolve_or_finish():
    from mitsuba_ir.physics import heating as H

    g = H.ShellGrid.cylinder(0.5, 1.0, 0.01)
    H.check_discretisation(g, 0.1, 5.0, 0.05)
    with pytest.raises(ValueError, match="time steps, more than"):
        H.check_discretisation(g, 0.1, 5.0, 5.0 / (H.MAX_STEPS + 1))
    H.check_discretisation(g, 0.1, 5.0, 5.0 / H.MAX_STEPS)
    with pytest.raises(ValueError, match="cannot resolve the beam"):
        H.check_discretisation(H.ShellGrid.cylinder(0.5, 1.0, 0.051), 0.1, 5.0, 0.05)
    for bad in (float("inf"), float("nan"), 0.0, -1.0):
        with pytest.raises(ValueError, match="length_m must be finite and > 0"):
            H.ShellGrid.cylinder(0.5, bad, 0.01)
    skin = H.Skin(emissivity=0.0)  # Kirchhoff's absorptivity from a zero emissivity: no heating at all
    with pytest.raises(ValueError, match="absorptivity is 0 everywhere"):
        H.solve(H.ShellGrid.plate(0.2, 0.01), skin, H.Beam(1e3, 0.05), 0.1, 0.05)


def test_a_skin_above_its_solidus_is_flagged_and_warned_and_radiation_off_keeps_the_laser_on():
    from mitsuba_ir.physics import heating as H

    g = H.ShellGrid.plate(0.4, 0.01)
    al = H.MATERIALS["al2024-t3"]
    assert al.solidus_k == pytest.approx(775.15) and "solidus 502 C" in al.citation
    hot = H.Beam(3e5, 0.05)
    with pytest.warns(H.MeltingWarning, match="above the solidus of al2024-t3"):
        res = H.solve(g, H.Skin(emissivity=0.5), hot, 0.5, 0.05)
    assert res.above_solidus[-1] and not res.above_solidus[0]
    assert np.array_equal(res.above_solidus, res.peak_temperature_k > al.solidus_k)
    # losses off (no radiating face, no convection): at least as hot as with losses, the same absorbed energy
    on = H.solve(g, H.Skin(emissivity=0.5), H.Beam(3e4, 0.05), 0.5, 0.05)
    off = H.solve(g, H.Skin(emissivity=0.5, radiating_faces=0), H.Beam(3e4, 0.05), 0.5, 0.05)
    assert off.peak_temperature_k[-1] >= on.peak_temperature_k[-1] > 310.0
    assert np.allclose(off.ledger["absorbed_j"], on.ledger["absorbed_j"])
    assert np.all(off.ledger["lost_j"] == 0) and np.max(np.abs(off.energy_residual())) < 1e-9
    idle = H.solve(g, H.Skin(emissivity=0.5, radiating_faces=0), H.Beam(0.0, 0.05), 0.2, 0.05)
    assert np.all(idle.energy_residual() == 0)  # nothing moves: 0, not 0/0 (it once printed "within 8.9e+289")


def test_a_corrupt_lowtran_cache_entry_is_named_and_recomputed_and_a_read_only_cache_is_bypassed(tmp_path,
                                                                                               monkeypatch):
    from mitsuba_ir.io import lowtran7

    calls = []
    fake = {k: np.linspace(1.0, 2.0, 5) for k in lowtran7.RUN_FIELDS}

    def run(deck):
        calls.append(deck)
        return fake

    class Deck:
        def cards(self):
            return "a deck"

    monkeypatch.setattr(lowtran7, "run", run)
    first = lowtran7.cached_run(Deck(), tmp_path)
    (f,) = list(tmp_path.glob("*.npz"))
    assert len(calls) == 1 and lowtran7.cached_run(Deck(), tmp_path)["key"] == first["key"] and len(calls) == 1
    f.write_bytes(b"PK\x03\x04 truncated")
    with pytest.warns(UserWarning, match=str(f.name)):
        again = lowtran7.cached_run(Deck(), tmp_path)
    assert len(calls) == 2 and np.array_equal(again["transmittance"], fake["transmittance"])
    assert lowtran7.read_run(f) is not None  # replaced by a good entry
    np.savez(f, **{k: np.full(5, np.nan) for k in lowtran7.RUN_FIELDS})  # readable, but not a run: recomputed too
    with pytest.warns(UserWarning, match="non-finite"):
        lowtran7.cached_run(Deck(), tmp_path)
    assert len(calls) == 3
    with pytest.warns(UserWarning, match="not writable"):
        r = lowtran7.cached_run(Deck(), Path("/proc/mitsuba-ir-cache"))
    assert len(calls) == 4 and np.array_equal(r["path_radiance"], fake["path_radiance"])


def test_property_the_plan_refuses_exactly_the_outputs_that_resolve_to_an_input(tmp_path_factory):
    """Hypothesis: random layouts of inputs, symlinks to them and outputs spelt with ``..`` and ``.``: the check
    refuses exactly when some output names the same file as some input (compared by inode where both exist)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    names = st.sampled_from(["a.exr", "b.exr", "c.exr"])
    spell = st.sampled_from(["{n}", "./{n}", "sub/../{n}", "sub/./../{n}", "ln_{n}"])

    @settings(max_examples=60, deadline=None)
    @given(inputs=st.lists(names, min_size=1, max_size=3, unique=True),
           outputs=st.lists(st.tuples(names, spell), min_size=1, max_size=3))
    def check(inputs, outputs):
        d = tmp_path_factory.mktemp("prop")
        (d / "sub").mkdir()
        for n in ("a.exr", "b.exr", "c.exr"):
            if n in inputs:
                (d / n).write_text(n)
            (d / f"ln_{n}").symlink_to(d / n)  # (dangling where the file is not an input)
        outs = [d / s.format(n=n) for n, s in outputs]
        plan = OutputPlan()
        for n in inputs:
            plan.input(d / n)
        for o in dict.fromkeys(outs):  # (duplicate outputs are their own refusal)
            plan.output(o)
        targets = {Path(os.path.realpath(o)).name for o in outs}
        dup = len({os.path.realpath(o) for o in dict.fromkeys(outs)}) < len(dict.fromkeys(outs))
        clash = bool(targets & set(inputs))
        if clash or dup:
            want = "|".join(w for w, on in (("also an input", clash), ("one file", dup)) if on)
            with pytest.raises(OutputError, match=want):
                plan.check()
        else:
            plan.check()

    check()


def test_the_one_csv_writer_formats_refuses_or_blanks_non_finite_values(tmp_path):
    """io.files.write_csv: rows as sequences or mappings (extra keys ignored, missing ones empty), floats as given,
    a NaN an error naming the file and column or an empty cell, never the text 'nan'; the row separator as asked."""
    import csv as _csv

    from mitsuba_ir.io.files import write_csv

    p = write_csv(tmp_path / "a.csv", ["x", "y"], [[1.0, 2.5], {"y": 0.125, "x": 3, "z": 9}], float_format="{:.2f}")
    assert list(_csv.reader(open(p))) == [["x", "y"], ["1.00", "2.50"], ["3", "0.12"]]
    with pytest.raises(ValueError, match=r"b.csv: column y holds a non-finite value"):
        write_csv(tmp_path / "b.csv", ["x", "y"], [[1.0, float("nan")]])
    assert not (tmp_path / "b.csv").exists()
    q = write_csv(tmp_path / "c.csv", ["x", "y"], [[float("inf"), 1.5]], non_finite="blank", line_end="\r\n")
    assert q.read_bytes() == b"x,y\r\n,1.5\r\n" and "nan" not in q.read_text() and "inf" not in q.read_text()
