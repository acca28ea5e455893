"""Stand-alone Dr.Jit reproducer (no Mitsuba, no mitsuba-ir): a 4-wide packet gather at a row index that came from
floor(NaN) reads 2^31 rows before the table (random SIGSEGV); the scalar path wraps to row 0.  docs/crash.md.

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so python tools/repro_drjit_gather_nan.py [off] [debug]

``off``: dr.JitFlag.PacketOps off (no crash).  ``debug``: dr.JitFlag.Debug on (still crashes, nothing reported).
Seen with drjit 1.5.0 (drjit-core 3b96411), LLVM 19, x86-64 AVX2, Debian 12: 8 of 8 runs died, 0 of 8 with ``off``.
"""
import sys

import drjit as dr
from drjit.llvm import Array4f, Float, UInt32

if "debug" in sys.argv:
    dr.set_flag(dr.JitFlag.Debug, True)
if "off" in sys.argv:
    dr.set_flag(dr.JitFlag.PacketOps, False)
table = dr.arange(Float, 64 * 4)                       # 64 rows of 4 floats
x = Float([float("nan")] * 1000)
i = UInt32(dr.minimum(dr.floor(x), 62.0))              # NaN -> 0x80000000
print("row index", i[0], flush=True)
print("row", dr.gather(Array4f, table, i)[0][:2], flush=True)  # packet gather: getelementptr [4 x float], i32
