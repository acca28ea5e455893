"""mitsuba-ir: a spectral infrared camera simulator built as plugins on Mitsuba 3.

Importing the package

1. points ``DRJIT_LIBLLVM_PATH`` at a libLLVM >= 16 (Dr.Jit's LLVM backend
   crashes with the libLLVM 15 that Debian 12 finds first), unless the user set
   it, and raises :class:`LibLLVMNotFoundError` naming the package to install
   when there is none;
2. registers the project's Mitsuba plugins (``plugins/``, shipped as
   :mod:`mitsuba_ir.plugins`) for the current Mitsuba variant and for every
   variant set later, so XML scenes and ``mi.load_dict`` can name them.

Units: SI at every public boundary (see :mod:`mitsuba_ir.radiometry`).
"""
from __future__ import annotations

from ._llvm import LibLLVMNotFoundError, ensure_libllvm

ensure_libllvm()

from . import radiometry  # noqa: E402
from .registry import attach_scene, register, registered_plugins  # noqa: E402

__version__ = "0.1.0"
__all__ = ["radiometry", "register", "attach_scene", "registered_plugins", "LibLLVMNotFoundError", "__version__"]

register()
