"""Input/output layer: atomic writes, the typed render header, the spectral EXR and camera EXR formats, tables.
Imports only :mod:`mitsuba_ir.config` and :mod:`mitsuba_ir.physics`."""
