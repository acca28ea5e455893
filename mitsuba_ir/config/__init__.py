"""Configuration layer: the :class:`~mitsuba_ir.config.scenario.Scenario` (engagement, target, optics, FPA),
the thesis' switches and the default scenario.  Imports only :mod:`mitsuba_ir.physics`."""
