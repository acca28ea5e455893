"""Mitsuba and Dr.Jit, initialised on first use.

:func:`mi` is how package code reaches Mitsuba: the first call points Dr.Jit at a libLLVM >= 16
(:func:`mitsuba_ir.kernel.llvm.ensure_libllvm`, :class:`~mitsuba_ir.kernel.llvm.LibLLVMNotFoundError` naming the
package to install when there is none), imports Mitsuba and registers the project's plugins for the current variant
and every variant set later (:func:`mitsuba_ir.kernel.registry.register`).  Later calls return the module.
"""
from __future__ import annotations

_READY = False


def mi():
    """The ``mitsuba`` module, with libLLVM located and the project's plugins registered.

    Returns
    -------
    module
        ``mitsuba``.
    """
    global _READY
    if not _READY:
        from mitsuba_ir.kernel.llvm import ensure_libllvm  # lazy: llvm and the registry run before and with Mitsuba

        ensure_libllvm()
        import mitsuba  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

        from mitsuba_ir.kernel.registry import register  # lazy: llvm and the registry run before and with Mitsuba

        register()
        _READY = True
    import mitsuba  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    return mitsuba


def dr():
    """The ``drjit`` module, libLLVM located first (Mitsuba is not imported): how code above the kernel (the camera's
    differentiable path, the analysis' forward operators) reaches Dr.Jit.

    Returns
    -------
    module
        ``drjit``.
    """
    from mitsuba_ir.kernel.llvm import ensure_libllvm  # lazy: llvm and the registry run before and with Mitsuba

    ensure_libllvm()
    import drjit  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    return drjit


def set_threads(n: int) -> None:
    """Dr.Jit's worker thread count (Mitsuba's renders and every JIT kernel).

    Parameters
    ----------
    n : int
        Threads (0: one per core).
    """
    dr().set_thread_count(int(n))


def has_cuda() -> bool:
    """Whether Dr.Jit has a CUDA device.

    Returns
    -------
    bool
    """
    d = dr()
    try:
        return bool(d.has_backend(d.JitBackend.CUDA))
    except Exception:
        return False


def jit_backend():
    """(drjit, array module) of the best JIT backend: ``drjit.cuda.ad`` where a CUDA device is present, else
    ``drjit.llvm.ad``.

    Returns
    -------
    tuple
        (drjit, its array module).
    """
    if has_cuda():
        import drjit.cuda.ad as m  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
    else:
        import drjit.llvm.ad as m  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
    return dr(), m


def default_variant() -> str:
    """``cuda_ad_spectral`` where Dr.Jit has a CUDA device, else ``llvm_ad_spectral``.

    Returns
    -------
    str
    """
    return "cuda_ad_spectral" if has_cuda() else "llvm_ad_spectral"


def load_scene(mi, xml_path, **defines):
    """``mi.load_file(xml_path, parallel=False, **defines)`` with the project's environment emitters attached
    (:func:`attach_scene`); a signal that arrived while a Python plugin's constructor ran (its handler's exception
    comes back as Mitsuba's RuntimeError) raises as the signal's own exception (:func:`mitsuba_ir.io.interrupt.check`),
    so that its clean-up runs. ``parallel=False``: Mitsuba 3.9's parallel instantiation once failed in CI on the
    shipped scene ("failed to instantiate film plugin of type specfilm"); one thread costs ~1 ms.

    Parameters
    ----------
    mi : module
        Mitsuba, its variant set.
    xml_path : path-like
        The scene.
    **defines
        Its ``$name`` values.

    Returns
    -------
    mitsuba.Scene
    """
    from mitsuba_ir.io import interrupt  # lazy: as the module's other imports

    try:
        scene = mi.load_file(str(xml_path), parallel=False, **defines)
    except Exception:
        interrupt.check()
        raise
    return attach_scene(scene)


def attach_scene(scene):
    """Give the project's environment emitters the scene's bounding sphere (needed by their ``sample_ray`` for light
    tracing; Python emitters cannot hook ``set_scene``).  Returns the scene.

    Parameters
    ----------
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    mitsuba.Scene
        ``scene``.
    """
    for em in scene.emitters():
        if hasattr(em, "attach_scene"):
            em.attach_scene(scene)
    return scene


class KernelCompiles:
    """Context manager counting the Dr.Jit kernels compiled (not found in the in-memory or on-disk kernel cache)
    while it is open, and their compile time [s], from Dr.Jit's kernel history: ``n`` and ``seconds`` after exit.
    The history is restored to its previous on/off state."""

    def __init__(self):
        self.n, self.seconds, self.launches = 0, 0.0, 0

    def __enter__(self):
        d = dr()
        self._was = bool(d.flag(d.JitFlag.KernelHistory))
        if self._was:
            d.kernel_history()  # (someone else's records: not ours to count)
        d.set_flag(d.JitFlag.KernelHistory, True)
        return self

    def __exit__(self, *exc):
        d = dr()
        hist = d.kernel_history()
        d.set_flag(d.JitFlag.KernelHistory, self._was)
        jit_type = d.KernelType.JIT
        jit = [k for k in hist if k["type"] == jit_type]  # (not str(): 20 000 memcpy records in a render)
        miss = [k for k in jit if not k.get("cache_hit") and not k.get("cache_disk")]
        self.launches = len(jit)
        self.n = len(miss)
        self.seconds = sum(float(k.get("codegen_time", 0.0)) + float(k.get("backend_time", 0.0)) for k in miss) * 1e-3
        return False


def kernel_cache_dir():
    """Dr.Jit's on-disk kernel cache (``~/.drjit``; Path).

    Returns
    -------
    Path
    """
    from pathlib import Path  # lazy: llvm and the registry run before and with Mitsuba

    return Path.home() / ".drjit"


def kernel_cache_is_cold() -> bool:
    """True when the on-disk kernel cache holds no kernel yet (a first run on this machine compiles them).

    Returns
    -------
    bool
    """
    d = kernel_cache_dir()
    return not d.is_dir() or not any(d.glob("*.bin"))
