"""Mitsuba plugins of mitsuba-ir, one plugin per file.

This folder ships inside the wheel as ``mitsuba_ir.kernel.plugins``.  Each module
registers its plugin with Mitsuba when imported under a spectral variant; the kernel
(:mod:`mitsuba_ir.kernel.registry`) imports them for the current variant and every
later one on first use of Mitsuba, or :func:`mitsuba_ir.register` for code that loads
our XML scenes through Mitsuba directly; do not import these modules yourself.
"""
#: module names, in registration order; each module's plugin has its module's name (the ``type=`` of the XML)
PLUGINS: list[str] = ["sandford_robertson", "gaussian_hotspot", "temperature_map", "thermal", "banded_sky", "target_path"]
