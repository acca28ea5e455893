"""Gradients of the misfit by Mitsuba's automatic differentiation through render and camera (a check of the
fixed-geometry Jacobian)."""
from __future__ import annotations

import numpy as np

from mitsuba_ir.analysis.inversion.problem import TwoBandProblem, refl_factor
from mitsuba_ir.kernel.runtime import jit_backend, load_scene
from mitsuba_ir.kernel.runtime import mi as _mi
from mitsuba_ir.kernel.sensors import make_sensor as _make_sensor
from mitsuba_ir.kernel.sensors import sampler_spp
from mitsuba_ir.kernel.sensors import sensor_transform as _sensor_transform
from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.render.core import scene_atmosphere
from mitsuba_ir.scene.info import scene_info
from mitsuba_ir.scene.shipped import HERE

AD_PARAMS = ("peak_temperature", "body_temperature", "sigma")


def ad_misfit(problem: TwoBandProblem, values: dict | None = None, spp: int = 16, seed: int = 0,
              grad: bool = True) -> tuple:
    # size: one differentiable graph from the scene parameters through render and camera to the misfit
    """The whitened misfit sum_q r_q^2 of both bands with the target's emission *rendered by Mitsuba* (the
    render's own emission pass per bin on its crop, differentiable) through the camera operator
    (:meth:`CameraOperator.dr_apply`), and its gradient by Dr.Jit AD w.r.t. the scene's ``gaussian_hotspot``
    parameters (AD_PARAMS; kelvin, metres) -- the end-to-end chain temperature -> render -> camera -> misfit.
    ``values`` override the scene's parameters; eps stays the scene's.  Returns (misfit, {name: d misfit / d name}).
    Monte Carlo: seeded, so finite differences with the same seed see the same samples.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    values : dict, optional
        The emitter's parameters (default: the scene's).
    spp : int
        Samples per pixel [1].
    seed : int
        The render's seed.
    grad : bool
        Also the gradients.

    Returns
    -------
    total : float
        The misfit [1].
    grads : dict
        d misfit / d parameter [1 per the parameter's unit].
    """
    mi = _mi()
    dr, m = jit_backend()

    total, grads = 0.0, dict.fromkeys(AD_PARAMS, 0.0)
    for bi, b in enumerate(problem.bands):
        K, H, W = b.image.radiance.shape
        xml = HERE / str(b.image.header.scene)
        ov = b.image.header.defines_dict
        ov.setdefault("film_size", str(W))
        scene = load_scene(mi, xml, **ov)
        info = scene_info(xml, ov)
        atm = scene_atmosphere(info)
        bins = Bins(info.lo_m, info.hi_m, K)
        tau_grid = atm.transmittance(bins.grid_m)
        params = mi.traverse(scene)
        keys = {n: next(k for k in params.keys() if k.endswith("temperature." + n)) for n in AD_PARAMS}
        for n, k in keys.items():
            if values and n in values:
                params[k] = mi.Float(float(values[n]))
        params.update()
        if grad:
            for k in keys.values():
                dr.enable_grad(params[k])
        base = _sensor_transform(mi, scene.sensors()[0])
        integ = mi.load_dict({"type": "target_path", "mode": "emission", "max_depth": 1}, parallel=False)
        crop = b.geometry.crop
        imgs = []
        for k in range(K):
            sen = _make_sensor(mi, base, W, crop, bins.grid_m * 1e9, bins.weights[k] * tau_grid, spp, 0.5, 1e4)
            img = mi.render(scene, params, sensor=sen, integrator=integ, spp=sampler_spp(spp),
                            seed=seed + 101 * k + 7 * bi)
            imgs.append(dr.ravel(img) / float(bins.width_m * 1e9))
        cube = m.TensorXf(dr.concat(imgs), shape=(K, crop[3], crop[2]))
        S = b.op.dr_apply(cube)
        eps0 = problem.eps0
        rest = b.s_const + b.tau_scale * refl_factor(eps0, eps0) * b.s_refl - b.data
        w = np.where(b.mask, 1.0 / np.sqrt(b.var), 0.0)
        r = (S * float(b.tau_scale) + m.TensorXf(rest.astype(np.float32))) * m.TensorXf(w.astype(np.float32))
        loss = dr.sum(dr.ravel(r * r))
        total += float(dr.ravel(loss)[0])
        if grad:
            dr.backward(loss)
            for n, k in keys.items():
                grads[n] += float(dr.ravel(dr.grad(params[k]))[0])
    return total, grads
