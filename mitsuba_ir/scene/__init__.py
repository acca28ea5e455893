"""Scene layer: target geometry (trimesh), the scene XML builders, the sky profiles and the shipped scenes
(:mod:`mitsuba_ir.scene.shipped`).  Imports physics, config and io; never the kernel."""
