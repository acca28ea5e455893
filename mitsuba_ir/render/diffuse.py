"""The diffuse pass in closed form: for a single convex target under an environment that depends only
on the zenith angle, the diffusely reflected radiance of a surface point depends only on its normal's zenith angle.

With the Sandford-Robertson diffuse lobe at b = 0 (f_d = rho_d / pi, eq. A.5 with g = G = 1) and the
``banded_sky`` environment interpolated in zenith, the render's diffuse layer of pixel p in bin k is::

    L_d,k(p) = < (rho_d / pi) (tau E)_k(theta_n(x_s)) >_s ,   E(lambda, theta_n) = int L_sky(lambda, z) cos+ dw

(hits x_s of stratified sub-pixel rays, misses count zero; tau_atm inside each bin's film response as the render
applies it).  E is exact for the piecewise-linear zenith profiles (:func:`mitsuba_ir.physics.analytic.irradiance`); the
sky is read back from the scene's own ``banded_sky`` (``eval`` at its profile angles), so an edited XML is honoured.
Measured against the rendered diffuse layer: within 1-3 standard errors (<= 0.5 %) while removing the pass's Monte
Carlo noise (13-14 % per render pixel at 64 spp) and its cost (docs/benchmarks.md).

Units: wavelengths in nm at the Mitsuba boundary, radiance W/(m^2 sr nm).
"""
from __future__ import annotations

import math

import numpy as np

from mitsuba_ir.kernel.hostmem import host_array
from mitsuba_ir.kernel.inspect import banded_sky_layout, is_plugin, single_convex, sr_diffuse
from mitsuba_ir.kernel.runtime import dr as _drjit
from mitsuba_ir.physics.analytic import irradiance


def sky_and_body(mi, scene) -> str | None:
    """What both closed-form layers need (this one and :mod:`mitsuba_ir.render.specular`): None when the scene's
    environment is an unrotated ``banded_sky`` interpolating its profiles around one convex mesh with a
    ``sandford_robertson`` BSDF, else why not (one phrase).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    str or None
    """
    env = scene.environment()
    if env is None or not is_plugin(env, "banded_sky"):
        return "the environment is not banded_sky"
    sky = banded_sky_layout(env)
    if not sky["interpolate"]:
        return "banded_sky without interpolate"
    if not np.allclose(sky["to_world"], np.eye(4)):
        return "banded_sky is rotated"
    if not single_convex(mi, scene):
        return "not a single convex mesh"
    if not is_plugin(scene.shapes()[0].bsdf(), "sandford_robertson"):
        return "the BSDF is not sandford_robertson"
    return None


def applicable(mi, scene) -> str | None:
    """None when the closed form holds for ``scene``, else why not (one phrase).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    str or None
    """
    why = sky_and_body(mi, scene)
    if why is not None:
        return why
    b, rho_d = sr_diffuse(scene.shapes()[0].bsdf())
    if b != 0.0:
        return "b > 0 (the diffuse lobe is not Lambertian)"
    if rho_d is None:
        return "diffuse_reflectivity is not a constant"
    return None


def sky_profiles(mi, env, wavelengths_nm) -> tuple:
    """(zenith angles [deg], (n_zenith, n_lambda) radiance [W/(m^2 sr nm)]) of a ``banded_sky``, read back with
    its own ``eval`` at its profile angles (exact: the plugin is linear in zenith between them).

    Parameters
    ----------
    mi : module
        Mitsuba.
    env : mitsuba.Emitter
        The ``banded_sky``.
    wavelengths_nm : ndarray
        [nm].

    Returns
    -------
    zenith_deg : ndarray
        [deg].
    radiance : ndarray, shape (n_zenith, n_lambda)
        [W m-2 sr-1 nm-1].
    """
    dr = _drjit()
    from mitsuba_ir.kernel.inspect import banded_sky_layout  # lazy: loads NumPy only where it is used

    z = banded_sky_layout(env)["profile_zenith_deg"]
    lam = np.asarray(wavelengths_nm, float)
    zz, ll = np.meshgrid(z, lam, indexing="ij")
    n = zz.size
    zr = np.radians(zz.ravel())
    d = np.stack([np.sin(zr), np.zeros(n), np.cos(zr)], axis=1)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(*(mi.Float(host_array(-d[:, j])) for j in range(3)))
    si.wavelengths = mi.Spectrum(mi.Float(host_array(ll.ravel())))
    val = np.asarray(env.eval(si))
    v = val[0] if val.ndim > 1 else val
    return z, v.reshape(zz.shape)


def diffuse_layer(mi, scene, sensor, crop, size, bins, tau_grid, n_sub: int = 8, traced=None) -> np.ndarray:
    # size: the crop, its film, the bins and transmission, the rays per pixel, and the rays when already traced
    """(K, h, w) the diffuse layer on ``crop`` (x0, y0, w, h) of a ``size``^2 film for ``bins``
    (:class:`mitsuba_ir.physics.bins.Bins`) with the transmission ``tau_grid`` on ``bins.grid_m``; ``n_sub`` x ``n_sub``
    rays per pixel inside the body, the outline's pixels by the finer net of :func:`trace_crop` (the grid alone rounds
    a limb pixel's coverage: 0.375 for 0.391 in the default scene at 8, 0.5 at 4, which moved the LWIR body pixel
    by 1e-4 after the blur: docs/benchmarks.md).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.
    sensor : mitsuba.Sensor
        The sensor.
    crop : tuple of int
        (x0, y0, w, h) [px].
    size : int
        The film's side [px].
    bins : Bins
        The spectral bins.
    tau_grid : ndarray
        Transmittance on ``bins.grid_m`` [1].
    n_sub : int
        Rays per pixel and axis [1].
    traced : TracedCrop, optional
        The crop's rays, already traced (:func:`mitsuba_ir.kernel.inspect.trace_crop` with ``n_sub``).

    Returns
    -------
    ndarray, shape (K, h, w)
        [W m-2 sr-1 nm-1].
    """
    from mitsuba_ir.kernel.inspect import sr_diffuse, trace_crop  # lazy: loads NumPy only where it is used

    tr = traced if traced is not None else trace_crop(mi, scene, sensor, crop, size, n_sub)
    hit_pix, nrm = tr.pixel, tr.n
    x0, y0, w, h = crop
    fine, q = bins.quadrature(tau_grid)  # (K, n_fine): the render's film weights
    env = scene.environment()
    z, L = sky_profiles(mi, env, fine * 1e9)
    th = np.degrees(np.arccos(np.clip(nrm[:, 2], -1.0, 1.0)))
    # faceted bodies have few distinct normal zeniths (the cylinder: 90 and 180 deg): exact there, else a 0.5 deg table
    uniq = np.unique(np.round(th, 6))
    thetas = uniq if len(uniq) <= 64 else np.linspace(0.0, 180.0, 361)
    tauE = np.stack([irradiance(z, L, t) @ q.T for t in thetas])  # (n_theta, K)
    if len(thetas) == 1:
        thetas, tauE = np.array([thetas[0], thetas[0] + 1e-9]), np.vstack([tauE, tauE])
    rho_d = float(sr_diffuse(scene.shapes()[0].bsdf())[1])
    out = np.zeros((bins.k, h * w))
    for k in range(bins.k):
        vals = rho_d / math.pi * np.interp(th, thetas, tauE[:, k])
        out[k] = np.bincount(hit_pix, weights=vals * tr.weight, minlength=h * w)
    return out.reshape(bins.k, h, w)
