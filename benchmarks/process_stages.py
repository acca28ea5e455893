"""Where a command's CPU time goes as a whole process: ``mitsuba-ir render`` and ``camera`` (or ``simulate``) run
in this process exactly as the console script runs them, with CPU clocks (user + system, all threads:
``time.process_time``) read around each stage.  The stages are timed by wrapping the functions that do them, so
nothing in the package changes.

Run (warm kernel cache: run it twice and keep the second)::

    .venv/bin/python benchmarks/process_stages.py render detec_mwir m.exr
    .venv/bin/python benchmarks/process_stages.py camera m.exr c.exr
    .venv/bin/python benchmarks/process_stages.py simulate detec_mwir s.exr

Prints a table: stage, CPU s, share of the process (the rest: argument parsing, tables, Python's own exit).
"""
import collections
import sys
import time

T0 = time.process_time()  # the interpreter's start-up and site imports are already in this clock
STAGES = collections.OrderedDict()
STAGES["interpreter start-up (python, site)"] = T0


def _add(name, dt):
    STAGES[name] = STAGES.get(name, 0.0) + dt


def _wrap(module, attr, name_of):
    f = getattr(module, attr)

    def timed(*a, **k):
        t = time.process_time()
        try:
            return f(*a, **k)
        finally:
            _add(name_of(*a, **k) if callable(name_of) else name_of, time.process_time() - t)

    setattr(module, attr, timed)


def main(argv):
    cmd = argv[0]
    t = time.process_time()
    import mitsuba_ir_launch  # noqa: F401
    from mitsuba_ir.cli import main as cli_main  # the CLI: typer, rich and the command modules
    _add("imports: CLI (typer, rich, commands)", time.process_time() - t)
    t = time.process_time()
    import numpy  # noqa: F401
    _add("imports: NumPy", time.process_time() - t)

    import mitsuba_ir.render.core as core
    from mitsuba_ir.camera import pipeline
    from mitsuba_ir.io import camera_exr, spectral_exr
    from mitsuba_ir.render import diffuse
    from mitsuba_ir.report import preview

    orig_load = core._load_scene

    def load(*a, **k):
        t = time.process_time()
        r = orig_load(*a, **k)
        _add("Mitsuba/Dr.Jit import + init, plugins, scene load (XML, mesh)", time.process_time() - t)
        return r

    core._load_scene = load

    def pass_name(frame, sensor, integrator, spp, seed, groups=1):
        s = str(integrator)
        mode = s.split("mode=")[1].split(",")[0]
        return {"coverage": "pass: coverage (probe + crop)", "emission": "pass: emission (16 bins)"}.get(
            mode, f"pass: {s.split('lobes=')[1].split(',')[0]} reflection (16 bins)")

    _wrap(core._Frame, "launch", pass_name)
    _wrap(diffuse, "diffuse_layer", "diffuse layer in closed form")
    _wrap(diffuse, "applicable", "closed-form check (convexity, sky layout)")
    _wrap(core, "_composite", "composite (layers + path radiance)")
    _wrap(core, "env_is_black", "pass planning (black-sky check)")
    _wrap(spectral_exr.SpectralImage, "write", "spectral EXR write")
    _wrap(spectral_exr, "read", "spectral EXR read")
    _wrap(pipeline, "run_camera", "camera model (MTF, FPA, QE, noise)")
    _wrap(camera_exr, "write_camera_exr", "camera EXR write")
    _wrap(preview, "preview_png", "PNG preview (Pillow)")
    sys.argv = ["mitsuba-ir", "-q", cmd, *argv[1:2], "-o", argv[2], *argv[3:]]
    try:
        cli_main.main()
    except SystemExit as e:
        if e.code not in (0, None):
            raise
    total = time.process_time()
    named = sum(v for k, v in STAGES.items())
    STAGES["other (parsing, headers, tables, checks)"] = total - named
    print(f"{'stage':58s} {'CPU s':>7s} {'share':>6s}")
    for k, v in STAGES.items():
        print(f"{k:58s} {v:7.2f} {100 * v / total:5.1f}%")
    print(f"{'total (process, before exit)':58s} {total:7.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
