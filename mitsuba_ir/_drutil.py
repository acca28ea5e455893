"""Small helpers shared by the plugins, valid in scalar and JIT (llvm/cuda) variants."""
import drjit as dr


def scalar(v) -> float:
    """First element of a Python number or a Dr.Jit array, as a Python float."""
    if isinstance(v, (int, float)):
        return float(v)
    return float(dr.ravel(v)[0])


def opaque(v):
    """Make a JIT array opaque (a kernel parameter, not a literal); no-op in scalar variants."""
    if dr.is_jit_v(v):
        dr.make_opaque(v)
    return v
