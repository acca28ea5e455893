"""Small helpers shared by the plugins, valid in scalar and JIT (llvm/cuda) variants, and the Dr.Jit array
namespace of the Sandford-Robertson formulas (:data:`SR_DR`, the counterpart of
:data:`mitsuba_ir.physics.sandford_robertson.NP`)."""
from types import SimpleNamespace

import drjit as dr
import numpy as np

from mitsuba_ir.io import array_cache
from mitsuba_ir.kernel.hostmem import host_array
from mitsuba_ir.physics import sandford_robertson as sr


def scalar(v) -> float:
    """First element of a Python number or a Dr.Jit array, as a Python float.

    Parameters
    ----------
    v : float or Dr.Jit array
        A number [any unit].

    Returns
    -------
    float
        Its first element [unit of v].
    """
    if isinstance(v, (int, float)):
        return float(v)
    return float(dr.ravel(v)[0])


def opaque(v):
    """Make a JIT array opaque (a kernel parameter, not a literal); no-op in scalar variants.

    Parameters
    ----------
    v : Dr.Jit array or number
        The value [any unit].

    Returns
    -------
    Dr.Jit array or number
        The same value, opaque to the JIT [unit of v].
    """
    if dr.is_jit_v(v):
        dr.make_opaque(v)
    return v


def emissivity_texture(props, plugin: str, default_eps: float, default_rho_d: float):
    """The emissivity texture of a ``sandford_robertson``/``thermal`` Properties: the eq. 3.8
    closure 1 - specular_reflectivity - diffuse_reflectivity when ``specular_reflectivity`` is
    given, else ``emissivity`` (texture or number), else a uniform ``default_eps``.

    Parameters
    ----------
    props : mitsuba.Properties
        The plugin's properties.
    plugin : str
        The plugin's name, for the messages.
    default_eps : float
        Emissivity when none is given [1].
    default_rho_d : float
        Diffuse reflectivity when none is given [1].

    Returns
    -------
    mitsuba.Texture
        The emissivity [1].
    """
    import mitsuba as mi  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM


    eps = sr.emissivity_from_props(props, plugin, default_rho_d)
    if eps is None and "emissivity" in props:
        return props.get_unbounded_texture("emissivity", default_eps)
    return mi.load_dict({"type": "uniform", "value": default_eps if eps is None else eps}, parallel=False)


def const_value(tex):
    """The value of a texture that is constant over space and wavelength, else None.

    Parameters
    ----------
    tex : mitsuba.Texture
        The texture.

    Returns
    -------
    float or None
        Its value [the texture's unit].
    """
    try:
        if tex.is_spatially_varying():
            return None
        mean, mx = scalar(tex.mean()), scalar(tex.max())
        return mean if abs(mx - mean) <= 1e-7 * max(abs(mx), 1e-30) else None
    except Exception:
        return None


def max_value(tex):
    """Upper bound of a texture's values (for validation), or None if unknown.

    Parameters
    ----------
    tex : mitsuba.Texture
        The texture.

    Returns
    -------
    float or None
        The bound [the texture's unit].
    """
    try:
        return scalar(tex.max())
    except Exception:
        return None


def dr_namespace():
    """The Sandford-Robertson formulas' array namespace for Dr.Jit (:mod:`mitsuba_ir.physics.sandford_robertson` takes
    ``xp``): the Dr.Jit functions they use under NumPy's names, plus ``gather_row`` (a row of a packed lobe table).

    Returns
    -------
    types.SimpleNamespace
        The namespace.
    """
    import drjit as dr  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
    import mitsuba as mi  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    def gather_row(table, i):
        # a row of the [NX, 4] table, stored flat: one packed 4-wide gather (JIT variants);
        # scalar variants keep the NumPy table (see :func:`sr_device_table`)
        if isinstance(table, np.ndarray):
            return mi.Vector4f(*(float(v) for v in table[int(i)]))
        return dr.gather(mi.Vector4f, table, mi.UInt32(i))

    return SimpleNamespace(sqrt=dr.sqrt, select=dr.select, maximum=dr.maximum, minimum=dr.minimum,
                           abs=dr.abs, pi=dr.pi, floor=dr.floor, gather_row=gather_row)


class _LazyDR:
    _ns = None

    def __getattr__(self, name):
        if _LazyDR._ns is None:
            _LazyDR._ns = dr_namespace()
        return getattr(_LazyDR._ns, name)


SR_DR = _LazyDR()


#: the lobe tables' cache (io.array_cache): its version, raised when physics.sandford_robertson's tables change
SR_TABLE_CACHE, SR_TABLE_VERSION = "sr_lobe", 1


def sr_lobe_table(b: float, e: float, cutoff: bool) -> np.ndarray:
    """The [NX, 4] float32 lobe table (:meth:`mitsuba_ir.physics.sandford_robertson.LobeTables.packed`) of (b, e) at
    the plugins' float32 precision, read from the on-disk cache or computed once and stored there (0.15 CPU s a
    table, which every render paid for each plugin that holds one).

    Parameters
    ----------
    b, e : float
        The Sandford-Robertson grazing and lobe-width parameters [1].
    cutoff : bool
        The albedos with the A.14 cut-off.

    Returns
    -------
    ndarray, shape (NX, 4)
        float32 q1, q2, A1, A2 [1].
    """
    b32, e32 = float(np.float32(b)), float(np.float32(e))
    key = array_cache.cache_key(SR_TABLE_VERSION, sr.NX, b32, e32, bool(cutoff))
    hit = array_cache.load(SR_TABLE_CACHE, key, ("table",), finite=("table",))
    if hit is not None and hit["table"].shape == (sr.NX, 4):
        return np.asarray(hit["table"], np.float32)
    table = sr.lobe_tables(b32, e32).packed(bool(cutoff))
    array_cache.store(SR_TABLE_CACHE, key, {"table": table})
    return table


def sr_device_table(arr):
    """A [NX, 4] float32 table for the plugins: a flat Dr.Jit Float in JIT variants, the NumPy
    array itself in scalar variants (where Dr.Jit has no packed gather).

    Parameters
    ----------
    arr : ndarray, shape (NX, 4)
        The lobe table [1].

    Returns
    -------
    Dr.Jit Float or ndarray
        The table for the variant [1].
    """
    import drjit as dr  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
    import mitsuba as mi  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    if dr.is_jit_v(mi.Float):
        return mi.Float(host_array(np.ravel(arr)))
    return np.asarray(arr, np.float32)
