"""Render layer: pass planning, sampling and allocation, the composite, the closed-form diffuse layer and Ctrl-C
handling; :func:`render_scene` turns a scene into at-aperture spectral radiance (a spectral EXR)."""
from mitsuba_ir.render.core import RenderError, RenderResult, render_scene

__all__ = ["RenderError", "RenderResult", "render_scene"]
