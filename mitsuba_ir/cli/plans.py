"""Every command's output plan: its inputs and the files and folders it writes, from its options alone (the
:func:`mitsuba_ir.cli.app.contract` decorator checks it before any work and removes what a failed, interrupted or
terminated run created).  A new command adds one function here and one decorator line; the contract test
(``tests/cli/test_contract.py``) runs its bad inputs on every command of the app."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mitsuba_ir.cli.app import CliError
from mitsuba_ir.cli.readout_options import camera_readout
from mitsuba_ir.scene.shipped import resolve

if TYPE_CHECKING:
    from mitsuba_ir.io.outputs import OutputPlan  # lazy: loads NumPy; --help does not


def _new(command: str) -> OutputPlan:
    """A command's empty plan (io.outputs loads NumPy: imported when a command runs, not for --help)."""
    from mitsuba_ir.io.outputs import OutputPlan  # lazy: loads NumPy; --help does not

    return OutputPlan(command)


def _v(x):
    return getattr(x, "value", x)


def _suffix(path: Path, suffixes, what: str = "output") -> None:
    if path.suffix.lower() not in suffixes:
        raise CliError(f"{what} must end in {' or '.join(suffixes)}, got {path}")


def _scene(scene) -> Path:
    try:
        return resolve(scene)
    except FileNotFoundError as exc:
        raise CliError(str(exc)) from None


def _real_array(kw) -> bool:
    """Whether the command's readout options make a real array (whose fixed-pattern maps are a side output)."""
    if "preset" not in kw:
        return False
    return camera_readout(kw["preset"], kw.get("adc_bits"), kw.get("conversion_gain_uv_per_e"), kw.get("prnu_percent"),
                          kw.get("dsnu_e"), kw.get("dead_pixel_rate"), kw.get("nuc"),
                          kw.get("output_level", "electrons"), kw.get("defect_map"),
                          kw.get("readout_fields"))[0] is not None


def camera_outputs(plan: OutputPlan, out: Path, fmt: str, png: bool, fpn: bool = False) -> OutputPlan:
    """The camera stage's files: OUT (.exr or .nc), OUT_irradiance.exr (EXR), OUT_fpn.exr (EXR of a real array:
    ``fpn``), OUT.png, OUT_pixels.csv/.json."""
    from mitsuba_ir.io.camera_exr import fixed_pattern_path, irradiance_path  # lazy: loads NumPy; --help does not

    _suffix(out, (f".{fmt}",), f"output (--format {fmt})")
    plan.output(out, "output")
    if fmt == "exr":
        plan.output(irradiance_path(out), "side output")
        if fpn:
            plan.output(fixed_pattern_path(out), "side output")
    if png:
        plan.output(out.with_suffix(".png"), "preview")
    base = out.with_name(out.stem + "_pixels")
    for ext in (".csv", ".json"):
        plan.output(base.with_name(base.name + ext), "pixel table")
    return plan


def render(kw) -> OutputPlan:
    _suffix(kw["out"], (".exr",))
    return _new("render").input(_scene(kw["scene"]), "scene").input(kw.get("mesh"), "--mesh").output(kw["out"])


def camera(kw) -> OutputPlan:
    plan = _new("camera").input(kw["exr"], "render")
    return camera_outputs(plan, kw["out"], _v(kw["fmt"]), kw["png"], _real_array(kw))


def _optional(plan: OutputPlan, path, suffix: str, option: str) -> OutputPlan:
    """An output file named by an option that may be absent (``--save-render``, ``--texture``)."""
    if path is not None:
        _suffix(path, (suffix,), option)
        plan.output(path, option)
    return plan


def _netcdf_and_figure(command: str, out: Path) -> OutputPlan:
    """OUT.nc and its OUT.png (``heat``, ``atmosphere``)."""
    _suffix(out, (".nc",))
    return _new(command).output(out).output(out.with_suffix(".png"), "figure")


def simulate(kw) -> OutputPlan:
    plan = _new("simulate").input(_scene(kw["scene"]), "scene").input(kw.get("mesh"), "--mesh")
    camera_outputs(plan, kw["out"], _v(kw["fmt"]), kw["png"], _real_array(kw))
    return _optional(plan, kw.get("save_render"), ".exr", "--save-render")


def characterize(kw) -> OutputPlan:
    """``characterize``: its folder and the files it writes there."""
    from mitsuba_ir.report.characterize import CHARACTERIZE_FILES  # lazy: loads NumPy; --help does not

    return _new("characterize").folder(kw["out"], "--output", files=CHARACTERIZE_FILES)


def heat(kw) -> OutputPlan:
    return _optional(_netcdf_and_figure("heat", kw["out"]), kw.get("texture"), ".npy", "--texture")


def atmosphere(kw) -> OutputPlan:
    plan = _netcdf_and_figure("atmosphere", kw["out"]).input(kw.get("trajectory"), "--trajectory")
    if kw.get("scene_dir") is not None:
        plan.folder(kw["scene_dir"], "--scene-dir", files=("detec_mwir.xml", "detec_lwir.xml"))
    return plan


RETRIEVE_FILES = ("maps.exr", "profile.csv", "summary.json", "profile.png", "coverage.json", "coverage.csv",
                  "coverage.png")


def retrieve(kw) -> OutputPlan:
    plan = _new("retrieve").input(kw["mwir"], "MWIR render").input(kw["lwir"], "LWIR render")
    for f in kw.get("frames") or ():
        plan.input(f, "--frames")
    for f in kw.get("scenes") or ():
        plan.input(f, "--scenes")
    return plan.folder(kw["out"], "output folder", files=RETRIEVE_FILES)


SEQUENCE_FILES = ("sequence.nc", "summary.csv", "checks.csv", "estimates.csv", "frames_mwir.gif", "frames_lwir.gif",
                  "frames_mwir.mp4", "frames_lwir.mp4", "T_peak.png", "power_fit.json")


def sequence(kw) -> OutputPlan:
    return (_new("sequence").input(kw.get("spec"), "sequence spec")
            .folder(kw["out"], "output folder", files=SEQUENCE_FILES, replace_set=("frames", "work")))


def sweep(kw) -> OutputPlan:
    out = kw["out"]
    _suffix(out, (".nc", ".zarr"))
    plan = _new("sweep").input(kw["spec"], "sweep spec")
    fixed = out.with_name(f"{out.stem}_fixed{out.suffix}")
    outs = [out] + ([fixed] if kw.get("compare_fixed") else [])
    for o in outs:
        if o.suffix == ".zarr":
            plan.store(o)  # a store (a folder) replaced whole by the rename of a complete one
        else:
            plan.output(o)

    # what the sweep made goes (its outputs and figures, named after the output's stem; an interrupted task's .work
    # folder in sweep_cache/), except the finished tasks' cache files (sweeps resume from them)
    def keep(p: Path) -> bool:
        top = p.relative_to(out.parent).parts[0]
        return top == "sweep_cache" and p.suffix == ".json"

    folder = out.parent if str(out.parent) else Path(".")
    plan.folder(folder, "output folder", prefix=out.stem, keep=keep)
    plan.folder(folder / "sweep_cache", "sweep cache", keep=keep)
    return plan


def study(kw) -> OutputPlan:
    return _new("study").folder(kw["out"], "output folder")


def bench(kw) -> OutputPlan:
    return _new("bench").folder(kw["out_dir"], "--output",
                                      files=("bench.csv", "bench.png", "bench.json", "bench_processes.csv"))


def demo(kw) -> OutputPlan:
    return _new("demo").folder(kw["out_dir"], "--out-dir")


def copy_to(kw) -> OutputPlan:
    """``scenes`` and ``examples``: the folder they copy into (existing files are kept, never replaced)."""
    return _new("copy").folder(kw.get("copy_to"), "--copy-to")
