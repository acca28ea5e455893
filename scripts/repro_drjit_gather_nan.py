import sys, drjit as dr
from drjit.llvm import Float, UInt32, Array4f
if "debug" in sys.argv: dr.set_flag(dr.JitFlag.Debug, True)
if "off" in sys.argv: dr.set_flag(dr.JitFlag.PacketOps, False)
table = dr.arange(Float, 64 * 4)                       # 64 rows of 4
x = Float([float("nan")] * 1000)
i = UInt32(dr.minimum(dr.floor(x), 62.0))              # NaN -> 0x80000000
print(i[0], flush=True)
print(dr.gather(Array4f, table, i)[0][:2], flush=True)  # packet gather, row 2^31
