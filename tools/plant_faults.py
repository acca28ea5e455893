"""Plant faults one at a time, run the tests meant to catch each, restore the file: `python tools/plant_faults.py`.

Each fault is (name, file, original text, faulty text, pytest node ids).  A fault is *caught* when its tests fail
with it planted (and pass without it: run them once first).  Results are printed as the table of docs/mutation.md.
The file is restored even on Ctrl-C.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
T = "tests/unit/test_planted_faults.py::"
S = "tests/system/test_crash_interrupt_permissions.py::"
I = "tests/system/test_retrieval_methods.py::"
C = "tests/cli/test_cli_conventions.py::"
R = "tests/unit/analysis/test_two_band_retrieval.py::"

FAULTS = [
    # the first seven: saturation, retrieval cases, sweep cache and seeds, paths
    ("camera --full-well ignored", "mitsuba_ir/cli/camera.py",
     "return DEFAULT if full_well is None else dataclasses.replace(DEFAULT, full_well_e=full_well)", "return DEFAULT",
     [T + "test_camera_full_well_option_is_used"]),
    ("saturation flagged at 2x the well", "mitsuba_ir/camera/pipeline.py",
     "    saturated = (S + dark_mean) >= full_well\n    frame = np.minimum(frame, full_well)",
     "    saturated = (S + dark_mean) >= 2 * full_well\n    frame = np.minimum(frame, 2 * full_well)",
     [T + "test_a_pixel_at_one_and_a_half_full_wells_is_flagged_and_clipped"]),
    ("retrieval case 2 given case 3's path radiance", "mitsuba_ir/analysis/retrieval.py",
     "p = np.zeros_like(self.c) if case < 3 else self.path", "p = np.zeros_like(self.c) if case < 2 else self.path",
     [T + "test_case_2_has_no_path_radiance_and_case_3_has_it"]),
    ("sweep task key without the base scenario", "mitsuba_ir/analysis/sweep.py",
     'blob = json.dumps({"params": params, "base": spec["base"], ', 'blob = json.dumps({"params": params, ',
     [T + "test_sweep_task_key_depends_on_the_base_scenario"]),
    ("every sweep task rendered with one seed", "mitsuba_ir/analysis/sweep.py",
     "spp=r[\"spp\"], bins=r[\"bins\"],\n                               seed=task_seed(key))",
     "spp=r[\"spp\"], bins=r[\"bins\"],\n                               seed=0)",
     [T + "test_sweep_tasks_draw_their_own_noise_and_reproduce_it"]),
    ("output = input detection without resolving paths", "mitsuba_ir/io/files.py",
     "    ins = {Path(p).resolve() for p in inputs}\n    for o in outputs:\n        if Path(o).resolve() in ins:",
     "    ins = {Path(p) for p in inputs}\n    for o in outputs:\n        if Path(o) in ins:",
     [T + "test_output_equal_to_input_is_refused_through_relative_paths_and_symlinks"]),
    ("output folder writability check removed", "mitsuba_ir/io/files.py",
     "    why = probe_writable(base)\n    if why is not None:", "    why = None\n    if why is not None:",
     [T + "test_unwritable_output_folder_is_refused_for_a_non_root_user"]),
    # the crash, Ctrl-C and permission code
    ("lobe table row from the unguarded index (the SIGSEGV)", "mitsuba_ir/physics/sandford_robertson.py",
     "    i = xp.floor(xp.select(x >= 0.0, xp.minimum(x, NX - 2.0), 0.0))", "    i = xp.minimum(xp.floor(x), NX - 2.0)",
     [S + "test_lobe_table_lookup_of_nan_is_nan_and_never_reads_outside_the_table"]),
    ("outputs keep mkstemp's 0600", "mitsuba_ir/io/files.py",
     "            os.chmod(tmp, 0o666 & ~umask())", "            pass",
     [S + "test_outputs_get_the_permissions_the_umask_gives"]),
    ("SIGINT ignored until the render starts (no handler before the imports)", "mitsuba_ir_launch.py",
     "            continue  # nohup: keep ignoring the hang-up\n        signal.signal(s, _record)\n",
     "            continue  # nohup: keep ignoring the hang-up\n",
     [S + "test_sigint_at_any_moment_of_a_render_exits_130_and_leaves_no_file"]),
    ("camera EXR header read after its file is closed", "mitsuba_ir/io/camera_exr.py",
     "            header = dict(f.header())\n", "            header = f.header()\n",
     [I + "test_retrieve_cli_parametric_and_frames"]),
    ("detector/band mismatch not refused", "mitsuba_ir/camera/pipeline.py",
     "    if cut_m <= edges[0] * 1e-9 and not allow_band_mismatch:", "    if False:",
     [I + "test_retrieve_cli_parametric_and_frames"]),
    ("-D of a default no object uses accepted", "mitsuba_ir/scene/info.py",
     "    fixed = sorted(names - used)\n", "    fixed = []\n",
     [C + "test_render_takes_a_shipped_name_and_checks_defines_first"]),
    ("isolated tests run in-process (a crash ends the run)", "tests/conftest.py",
     '    if os.environ.get(_CHILD_ENV) or item.get_closest_marker("isolated") is None:',
     "    if True:",
     [S + "test_isolated_marker_fails_a_crashing_test_alone_and_the_run_reaches_its_summary"]),
    # this round's new functions and modules: fit_bounded, removed_on_interrupt, _interrupt, the launcher
    ("fit_bounded: golden section keeps the wrong half", "mitsuba_ir/analysis/retrieval.py",
     "        left = f1 <= f2  # the minimum lies in [lo, x2], else in [x1, hi]",
     "        left = f1 >= f2  # the minimum lies in [lo, x2], else in [x1, hi]",
     [R + "test_bounded_fit_is_the_least_squares_optimum"]),
    ("fit_bounded: eps' not clipped to [0, 1]", "mitsuba_ir/analysis/retrieval.py",
     "        e = np.clip(-(u1 * v1 + u2 * v2) / np.where(den > 0, den, 1.0), 0.0, 1.0)",
     "        e = -(u1 * v1 + u2 * v2) / np.where(den > 0, den, 1.0)",
     [R + "test_bounded_fit_is_the_least_squares_optimum"]),
    ("fit_bounded: 5 golden-section steps instead of 80", "mitsuba_ir/analysis/retrieval.py",
     "    for _ in range(80):\n        left = f1 <= f2", "    for _ in range(5):\n        left = f1 <= f2",
     [R + "test_bounded_fit_is_the_least_squares_optimum"]),
    ("fit_bounded: bracket of one grid node (the minimum can lie beside it)", "mitsuba_ir/analysis/retrieval.py",
     "    lo = np.log(g[np.maximum(k - 1, 0)])", "    lo = np.log(g[k])",
     [R + "test_bounded_fit_is_the_least_squares_optimum"]),
    ("fit_bounded: the infeasible pixels' estimates written to the wrong pixels", "mitsuba_ir/analysis/retrieval.py",
     "        T[sel], E[sel] = fit_bounded(s1[sel], s2[sel], m_mwir, m_lwir, case)",
     "        T[sel], E[sel] = fit_bounded(s1[sel][::-1], s2[sel][::-1], m_mwir, m_lwir, case)",
     [R + "test_thesis_fit_treats_every_pixel_on_its_own"]),
    ("removed_on_interrupt deletes files that existed before", "mitsuba_ir/io/files.py",
     "        for p in sorted(listing(folder, prefix) - before, key=", "        for p in sorted(listing(folder, prefix), key=",
     [S + "test_removed_on_interrupt_removes_only_what_the_block_created"]),
    ("removed_on_interrupt ignores keep", "mitsuba_ir/io/files.py",
     "            if keep is not None and keep(p):\n                continue\n", "",
     [S + "test_removed_on_interrupt_removes_only_what_the_block_created"]),
    ("removed_on_interrupt leaves a folder it made", "mitsuba_ir/io/files.py",
     "        if not existed:\n            try:\n                folder.rmdir()", "        if False:\n            try:\n                folder.rmdir()",
     [S + "test_removed_on_interrupt_removes_only_what_the_block_created"]),
    ("a recorded SIGINT is never forgotten", "mitsuba_ir/io/interrupt.py",
     "        s, _requested = _requested, None\n", "        s = _requested\n",
     [S + "test_a_recorded_sigint_raises_once"]),
    ("the CLI's handler does not record", "mitsuba_ir/io/interrupt.py",
     "    request(signum)\n    raise exception(signum)", "    raise exception(signum)",
     [S + "test_a_recorded_sigint_raises_once"]),
    ("an interrupted command exits 1, not 130", "mitsuba_ir_launch.py",
     "    os._exit(128 + int(signum))", "    os._exit(1)",
     [S + "test_sigint_at_any_moment_of_a_render_exits_130_and_leaves_no_file"]),
    ("a command keeps its outputs when it fails or is interrupted (no guard)", "mitsuba_ir/cli/app.py",
     "            with plan.guard():\n                return fn(*args, **kwargs)", "            return fn(*args, **kwargs)",
     [S + "test_sigint_stops_every_command_with_130_and_no_output"]),
    ("SIGTERM handled as SIGINT (exit 130, 'interrupted')", "mitsuba_ir/io/interrupt.py",
     "    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)", "    return KeyboardInterrupt()",
     ["tests/unit/io/test_output_plan.py::test_sigterm_and_sighup_raise_a_keyboard_interrupt_with_their_exit_status"]),
    ("the record of a SIGTERM lost (typer's Exit(130) then reads as Ctrl-C)", "mitsuba_ir/io/interrupt.py",
     "    if _last is None or _last == signal.SIGINT:\n        _last = int(signum)", "    pass",
     ["tests/cli/test_contract.py::test_sigterm_and_sighup_clean_up_and_exit_128_plus_the_signal"]),
    ("an output may be an input (the plan's overlap check removed)", "mitsuba_ir/io/outputs.py",
     "                if _same_file(p, q):", "                if False:",
     ["tests/cli/test_contract.py::test_every_command_refuses_bad_input_in_one_line_and_leaves_everything_as_it_was"]),
    ("heat --no-losses zeroes the emissivity (the laser off)", "mitsuba_ir/cli/heat.py",
     "    skin = H.Skin(material=mat, thickness_m=thickness_m, emissivity=eps,",
     "    skin = H.Skin(material=mat, thickness_m=thickness_m, emissivity=0.0 if no_losses else eps,",
     ["tests/cli/test_contract.py::test_heat_no_losses_keeps_the_laser_on"]),
]


def run(nodes) -> int:
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *nodes], cwd=ROOT,
                          capture_output=True, text=True).returncode


def main(argv) -> int:
    pick = [f for f in FAULTS if not argv or any(a in f[0] for a in argv)]
    print("| planted fault | file | catching test | caught |\n|---|---|---|---|")
    missed = 0
    for name, rel, old, new, nodes in pick:
        p = ROOT / rel
        src = p.read_text()
        if src.count(old) != 1:
            print(f"| {name} | {rel} | (original text not found once: update this script) | ? |")
            missed += 1
            continue
        try:
            p.write_text(src.replace(old, new))
            caught = run(nodes) != 0
        finally:
            p.write_text(src)
        missed += not caught
        tests = ", ".join(f"`{n.split('::')[1]}`" for n in nodes)
        print(f"| {name} | `{rel}` | {tests} | {'yes' if caught else '**no**'} |", flush=True)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
