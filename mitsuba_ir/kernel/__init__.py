"""Kernel layer: the only code that imports Mitsuba or Dr.Jit.

Mitsuba is initialised on first use (:func:`mitsuba_ir.kernel.runtime.mi`): libLLVM >= 16 is located
(:mod:`~mitsuba_ir.kernel.llvm`) and the project's plugins (:mod:`mitsuba_ir.kernel.plugins`) are registered for
the current variant and every later one.  Importing this package imports neither Mitsuba nor Dr.Jit."""
