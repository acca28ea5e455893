"""Render then camera, in one call: the workflow of ``mitsuba-ir simulate`` (and of a script), returning both
results; nothing written but the spectral render where asked."""
from __future__ import annotations

from dataclasses import dataclass

from mitsuba_ir.camera.pipeline import CameraOptions, CameraResult, default_detector, run_camera
from mitsuba_ir.config.scenario import CAMERA_INTEGRATION_TIME_S
from mitsuba_ir.render.core import RenderOptions, RenderResult, render_scene


@dataclass
class Simulation:
    """A scene seen by the camera: the ``render`` (its spectral image in memory) and the ``camera``'s result."""

    render: RenderResult
    camera: CameraResult


def simulate(scene_xml, detector: str | None = None, integration_time_s: float = CAMERA_INTEGRATION_TIME_S,
             overrides: dict | None = None, render: RenderOptions | None = None, camera: CameraOptions | None = None,
             out_render=None, progress=None) -> Simulation:
    # size: the workflow's inputs: the scene and its -D values, the detector and time, both stages' options
    """Render ``scene_xml`` (``overrides``: its -D values; ``render``: :class:`~mitsuba_ir.render.core.RenderOptions`;
    the spectral EXR written to ``out_render`` if given; ``progress(advance, description)``), then put it through the
    camera: ``detector`` (default: the band's), ``integration_time_s`` [s], ``camera``:
    :class:`~mitsuba_ir.camera.pipeline.CameraOptions`. The same numbers as :func:`render_scene` then
    :func:`run_camera` with the same options (tests/cli/test_simulate.py: ``render`` then ``camera``).

    Parameters
    ----------
    scene_xml : path-like
        The scene.
    detector : str, optional
        The detector.
    integration_time_s : float
        [s].
    overrides : dict, optional
        ``-D`` values.
    render : RenderOptions, optional
        The render's options.
    camera : CameraOptions, optional
        The camera's options.
    out_render : path-like, optional
        The spectral EXR to write.
    progress : callable, optional
        ``progress(advance, description)``.

    Returns
    -------
    Simulation
    """
    res = render_scene(scene_xml, out_render, overrides, render or RenderOptions(), progress=progress)
    det = detector if detector is not None else default_detector(res.image)
    return Simulation(res, run_camera(res.image, det, integration_time_s, options=camera or CameraOptions()))
