"""Detector materials, one module each (registered in :data:`mitsuba_ir.config.detectors.DETECTOR_MATERIALS`).

A material module holds ``DATA`` (its constants, each with its source; ``n`` the real refractive index and
``ra_ohm_m2`` the RA product at 77 K are required), ``bandgap_ev(detector, temperature_k)`` [eV] and
``absorption_per_m(detector, lam_m)`` [1/m] for a :class:`mitsuba_ir.camera.detectors.Detector` of it.
"""
