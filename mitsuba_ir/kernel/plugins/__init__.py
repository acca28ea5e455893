"""Mitsuba plugins of mitsuba-ir, one plugin per file.

This folder ships inside the wheel as ``mitsuba_ir.kernel.plugins``.  Each module
registers its plugin with Mitsuba when imported under a spectral variant; use
``import mitsuba_ir`` (which calls :func:`mitsuba_ir.register`) rather than
importing these modules directly.
"""
#: module names, in registration order
PLUGINS: list[str] = ["sandford_robertson", "gaussian_hotspot", "temperature_map", "thermal", "banded_sky", "target_path"]
#: the ``type=`` names a Mitsuba XML scene can use
PLUGIN_NAMES: list[str] = ["sandford_robertson", "gaussian_hotspot", "temperature_map", "thermal", "banded_sky", "target_path"]
