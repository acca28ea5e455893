"""Loop a render that crashed at random (SIGSEGV) in child processes and count the deaths.

    python tools/repro_crash.py [-n 30] [--scene enclosure|builtin] [--packet-ops on|off|product]
                                           [--guard on|off]

Cause (docs/crash.md): a NaN cos(theta) reached the Sandford-Robertson lobe table's row index;
floor(NaN) converts to UInt32 0x80000000 and the 4-wide packet gather read 32 GiB before the
table.  ``--guard off`` puts the old index rule back (the crash); the default runs the fixed code.

Each run is a fresh ``python -c`` child: a crash kills the child only, and the parent counts
it (signal), so one run of this script says how often the render dies on this CPU.

``--packet-ops on``      Dr.Jit's default (packet scatter-reductions in the LLVM backend);
``--packet-ops off``     ``dr.JitFlag.PacketOps`` off before anything is traced;
``--packet-ops product`` whatever ``mitsuba_ir`` sets on import (the product's workaround).

``--scene enclosure``: tests/plugins/test_kirchhoff.py's isothermal enclosure (a 300 K sphere with the
``sandford_robertson`` + ``thermal`` pair under Mitsuba's ``path`` integrator, ``specfilm``,
box filter, 48 x 48, 4 x 64 spp); ``--scene builtin``: built-in plugins only (a diffuse sphere
under a constant environment, ``specfilm`` + box filter), no mitsuba_ir code at all.
"""
from __future__ import annotations

import argparse
import collections
import os
import platform
import signal
import subprocess
import sys
import textwrap
import time

CHILD = textwrap.dedent(r"""
    import os, sys
    mode, scene_kind, guard = sys.argv[1], sys.argv[2], sys.argv[3]
    if scene_kind == "builtin" and mode != "product":
        import drjit as dr, mitsuba as mi
        sys.path.insert(0, os.getcwd())
        from mitsuba_ir.kernel.llvm import ensure_libllvm  # libLLVM >= 16 only, no plugin registration
        ensure_libllvm()
    else:
        import mitsuba_ir

        mitsuba_ir.register()  # libLLVM, plugins
        import drjit as dr, mitsuba as mi
    if mode in ("on", "off"):
        dr.set_flag(dr.JitFlag.PacketOps, mode == "on")
    if guard == "off":
        # the index rule before the fix (commit 8ec10cd): a NaN cos_t -> UInt32 0x80000000
        from mitsuba_ir.physics import sandford_robertson as S0
        def interp_table(xp, table, cos_t):
            x = xp.sqrt(xp.minimum(xp.maximum(cos_t, 0.0), 1.0)) * (S0.NX - 1)
            i = xp.minimum(xp.floor(x), S0.NX - 2.0)
            f = x - i
            lo, hi = xp.gather_row(table, i), xp.gather_row(table, i + 1.0)
            return lo * (1.0 - f) + hi * f
        S0.interp_table = interp_table
    mi.set_variant("llvm_ad_spectral")
    band = {"type": "regular", "wavelength_min": 9500.0, "wavelength_max": 10500.0, "values": "1, 1"}
    sensor = {"type": "orthographic",
              "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
              @ mi.ScalarTransform4f().scale([1.02, 1.02, 1]),
              "film": {"type": "specfilm", "width": 48, "height": 48, "rfilter": {"type": "box"}, "band": band},
              "sampler": {"type": "independent"}}
    if scene_kind == "enclosure":
        from mitsuba_ir.physics import sandford_robertson as S
        Gb = S.G(0.05)
        bsdf = {"type": "sandford_robertson", "emissivity": 0.3 * Gb, "diffuse_reflectivity": 0.2 * Gb,
                "b": 0.05, "e": 0.0042, "cutoff": True}
        env = {"type": "blackbody", "temperature": 300.0, "wavelength_min": 9000.0, "wavelength_max": 11000.0}
        ball = {"type": "sphere", "bsdf": bsdf,
                "emitter": {"type": "thermal", "temperature": 300.0,
                            "wavelength_min": 9500.0, "wavelength_max": 10500.0}}
    else:
        env = {"type": "blackbody", "temperature": 300.0, "wavelength_min": 9000.0, "wavelength_max": 11000.0}
        ball = {"type": "sphere", "bsdf": {"type": "diffuse"}}
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 3},
                          "sensor": sensor, "env": {"type": "constant", "radiance": env}, "ball": ball},
                         parallel=False)
    import numpy as np
    tot = 0.0
    for s in range(4):
        tot += float(np.array(mi.render(scene, spp=64, seed=s)).mean())
    print(f"packet_ops={dr.flag(dr.JitFlag.PacketOps)} mean={tot / 4:.6g}")
""")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=30, help="number of child runs")
    ap.add_argument("--scene", choices=("enclosure", "builtin"), default="enclosure")
    ap.add_argument("--packet-ops", choices=("on", "off", "product"), default="on")
    ap.add_argument("--guard", choices=("on", "off"), default="on",
                    help="off: put back the unguarded table index of sandford_robertson.interp_table "
                         "(the cause of the crash) to show it")
    ap.add_argument("--timeout-s", type=float, default=300.0)
    a = ap.parse_args(argv)
    import drjit
    import mitsuba
    print(f"# {platform.platform()} python {platform.python_version()} drjit {drjit.__version__} "
          f"mitsuba {mitsuba.__version__} cpu {_cpu()} cores {os.cpu_count()}")
    print(f"# scene={a.scene} packet_ops={a.packet_ops} guard={a.guard} runs={a.n}")
    outcome = collections.Counter()
    t0 = time.time()
    for i in range(a.n):
        try:
            p = subprocess.run([sys.executable, "-c", CHILD, a.packet_ops, a.scene, a.guard], capture_output=True,
                               text=True, timeout=a.timeout_s)
            rc = p.returncode
        except subprocess.TimeoutExpired:
            rc, p = "timeout", None
        if rc == 0:
            key = "ok"
        elif isinstance(rc, int) and rc < 0:
            key = signal.Signals(-rc).name
        else:
            key = f"rc={rc}"
        outcome[key] += 1
        last = (p.stdout.strip().splitlines() or [""])[-1] if p is not None and rc == 0 else \
            ((p.stderr.strip().splitlines() or [""])[-1][:160] if p is not None else "")
        print(f"run {i + 1:3d}: {key:8s} {last}", flush=True)
    deaths = a.n - outcome["ok"]
    print(f"# {deaths} of {a.n} runs died ({dict(outcome)}) in {time.time() - t0:.0f} s")
    return 1 if deaths else 0


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            txt = f.read()
        name = next(ln.split(":", 1)[1].strip() for ln in txt.splitlines() if ln.startswith("model name"))
        flags = next(ln for ln in txt.splitlines() if ln.startswith("flags")).split()
        isa = "avx512f" if "avx512f" in flags else ("avx2" if "avx2" in flags else "no-avx2")
        return f"{name!r} ({isa})"
    except (OSError, StopIteration):
        return platform.processor() or "?"


if __name__ == "__main__":
    sys.exit(main())
