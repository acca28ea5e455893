"""The specular pass in closed form: for a single convex target under a ``banded_sky`` that interpolates its zenith
profiles, the sky a point's glossy lobe reflects towards the camera is a function of three angles and the profiles.

The sky is L(lambda, z) = sum_j h_j(z) S_j(lambda) (S_j the profile at zenith angle z_j, h_j its piecewise-linear
hat), so the specular layer of pixel p in bin k is::

    L_s,k(p) = < sum_j W_j(g(x_s)) (tau S_j)_k >_s ,   W_j(g) = int f_s(w, wo) cos(theta_w) h_j(z(w)) dw

(hits x_s of the same stratified sub-pixel rays as the closed-form diffuse layer, misses count zero; tau inside
each bin's film response as the render applies it).  A convex body never hides its own sky from a point's upper
hemisphere, so W_j depends on the lobe and the geometry only: g = (z_m, mu_o, psi), z_m the zenith angle of the
mirror direction of the view ray about the shading normal, mu_o the cosine of the view angle to the normal, psi
the angle at the mirror direction between the great circles to the normal and to the zenith (0..180 deg: the
sky is symmetric about every vertical plane).  W is tabulated once per (BSDF, profile angles) by
:func:`mitsuba_ir.kernel.lobe_quadrature.lobe_weights` -- the BSDF's own samples, so the table is the render's
expectation of its own lobe -- on a grid whose z_m axis holds the profile angles themselves (h_j's kinks lie on
grid lines; refined within 0.75 deg of them, where a narrow lobe rounds the kink), and is kept on disk
(:mod:`mitsuba_ir.io.array_cache` ``specular``).  Per hit the three angles come from the shading frame and the
view direction, the table is interpolated trilinearly, and the spectra enter as a (J, K) matrix: no pass per bin.

Where it does not hold (concave or several bodies, a rotated or flat-band sky, a spatially varying or spectral
emissivity or diffuse reflectivity, a mirror (delta) lobe, emitters other than the sky and a sun), the pass is
rendered and the header says why.  Measured against the rendered pass: :func:`table_error` (the interpolation) and
``tests/system/test_render_vs_analytic.py`` (the layer, within its Monte Carlo error); docs/benchmarks.md.

Units: angles in degrees, wavelengths in nm at the Mitsuba boundary, radiance W/(m^2 sr nm).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mitsuba_ir.io import array_cache
from mitsuba_ir.kernel.inspect import banded_sky_layout, sr_parameters
from mitsuba_ir.render.diffuse import sky_and_body, sky_profiles

#: bump when the table's grid or quadrature changes (old cache entries are then never read)
TABLE_VERSION = 3
#: the cache's folder
CACHE_NAME = "specular"
#: the lobe integral's points (kernel.lobe_quadrature): the core's BSDF samples per axis, the tail's grid (angle,
#: azimuth)
QUAD_POINTS = 16
TAIL_POINTS = (16, 24)
#: offsets [deg] about each profile angle added to the mirror-zenith axis (a narrow lobe rounds h_j's kink there)
KINK_OFFSETS_DEG = (0.05, 0.1, 0.2, 0.35, 0.5, 0.75)
#: the psi axis [deg]
PSI_DEG = tuple(np.linspace(0.0, 180.0, 9))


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
    env, shape = scene.environment(), scene.shapes()[0]
    par = sr_parameters(shape.bsdf())
    if par["delta"]:
        return "a mirror (delta) lobe"
    if par["eps"] is None or par["rho_d"] is None:
        return "emissivity or diffuse_reflectivity is not a constant"
    for em in scene.emitters():
        if not (em is env or em is shape.emitter() or mi.has_flag(em.flags(), mi.EmitterFlags.DeltaDirection)):
            return "an emitter other than the sky, the target and a sun"
    return None


def lobe_grid(profile_deg) -> tuple:
    """(z_m [deg], mu_o [1], psi [deg]) the table's axes for the profile angles ``profile_deg``.

    Parameters
    ----------
    profile_deg : sequence of float
        The sky's profile angles [deg].

    Returns
    -------
    tuple of ndarray
    """
    z = [np.linspace(0.0, 180.0, 181), np.asarray(profile_deg, float)]
    for p in profile_deg:
        z += [p - np.asarray(KINK_OFFSETS_DEG), p + np.asarray(KINK_OFFSETS_DEG)]
    z = np.unique(np.round(np.clip(np.concatenate(z), 0.0, 180.0), 9))
    # no node at mu = 0: the reciprocal lobe reflects rho_spec from every direction above the horizon (W jumps from
    # 0 to its full value there); below the first node the table holds its value, and a hit facing away gets 0
    mu = np.unique(np.concatenate([np.geomspace(1e-6, 0.05, 16),
                                   np.cos(np.radians(np.arange(0.0, 87.0, 3.0)))]))
    return z, mu, np.asarray(PSI_DEG, float)


def node_frames(z_deg, mu, psi_deg) -> tuple:
    """(wo (N, 3), zenith (N, 3)) local (normal +z) of the geometry nodes (z_m, mu_o, psi) (flat arrays): the view
    direction in the x-z plane, the zenith at z_m from the mirror direction r, at psi from the great circle to the
    normal.  Inverse of :func:`hit_coordinates`.

    Parameters
    ----------
    z_deg, mu, psi_deg : ndarray
        The nodes [deg, 1, deg].

    Returns
    -------
    tuple of ndarray
        [1].
    """
    mu = np.asarray(mu, float)
    s = np.sqrt(np.maximum(1.0 - mu * mu, 0.0))
    zero, one = np.zeros_like(mu), np.ones_like(mu)
    r = np.stack([-s, zero, mu], axis=1)
    e1 = np.stack([mu, zero, s], axis=1)  # towards the normal along the sphere at r
    e2 = np.stack([zero, one, zero], axis=1)  # r x e1
    z, p = np.radians(z_deg)[:, None], np.radians(psi_deg)[:, None]
    zen = np.cos(z) * r + np.sin(z) * (np.cos(p) * e1 + np.sin(p) * e2)
    return np.stack([s, zero, mu], axis=1), zen


def hit_coordinates(wo, zenith) -> tuple:
    """(z_m [deg], mu_o [1], psi [deg]) of hits from the view direction and the world zenith in their shading frames.

    Parameters
    ----------
    wo : ndarray, shape (N, 3)
        Towards the camera, local [1].
    zenith : ndarray, shape (N, 3)
        The world zenith, local [1].

    Returns
    -------
    tuple of ndarray
    """
    wo = wo / np.linalg.norm(wo, axis=1, keepdims=True)
    mu = np.clip(wo[:, 2], 0.0, 1.0)
    r = np.stack([-wo[:, 0], -wo[:, 1], wo[:, 2]], axis=1)
    cz = np.clip(np.einsum("ij,ij->i", r, zenith), -1.0, 1.0)
    s = np.sqrt(np.maximum(1.0 - mu * mu, 0.0))
    e1 = -mu[:, None] * r
    e1[:, 2] += 1.0
    tiny = s < 1e-12  # at normal incidence every psi gives the same lobe: any unit vector normal to r
    e1[tiny] = [1.0, 0.0, 0.0]
    e1 /= np.where(tiny, 1.0, s)[:, None]
    e2 = np.cross(r, e1)
    tz = zenith - cz[:, None] * r
    psi = np.degrees(np.arctan2(np.abs(np.einsum("ij,ij->i", tz, e2)), np.einsum("ij,ij->i", tz, e1)))
    return np.degrees(np.arccos(cz)), mu, psi


@dataclass(frozen=True)
class LobeTable:
    """W_j on the grid (z_m, mu_o, psi): ``values`` (n_z, n_mu, n_psi, J) [1]."""

    z_deg: np.ndarray
    mu: np.ndarray
    psi_deg: np.ndarray
    values: np.ndarray

    def __call__(self, z_deg, mu, psi_deg) -> np.ndarray:
        """(N, J) W at the hits' coordinates, trilinear (clamped to the axes).

        Parameters
        ----------
        z_deg, mu, psi_deg : ndarray
            [deg, 1, deg].

        Returns
        -------
        ndarray, shape (N, J)
            [1].
        """
        axes = (self.z_deg, self.mu, self.psi_deg)
        idx, frac = [], []
        for ax, x in zip(axes, (z_deg, mu, psi_deg)):
            i = np.clip(np.searchsorted(ax, x, side="right") - 1, 0, len(ax) - 2)
            idx.append(i)
            frac.append(np.clip((x - ax[i]) / (ax[i + 1] - ax[i]), 0.0, 1.0))
        flat = self.values.reshape(-1, self.values.shape[-1])
        nz, nm, npsi = (len(a) for a in axes)
        out = np.zeros((len(idx[0]), self.values.shape[-1]))
        for c in range(8):
            b = [(c >> k) & 1 for k in range(3)]
            w = np.prod([f if bk else 1.0 - f for f, bk in zip(frac, b)], axis=0)
            out += w[:, None] * flat[((idx[0] + b[0]) * nm + idx[1] + b[1]) * npsi + idx[2] + b[2]]
        return out


def lobe_table(bsdf, profile_deg, wavelength_nm: float) -> LobeTable:
    """The table of ``bsdf``'s specular lobe over the profiles ``profile_deg``: from the disk cache when there,
    else computed (about 1 CPU s) and kept.

    Parameters
    ----------
    bsdf : mitsuba.BSDF
        A grey ``sandford_robertson`` BSDF.
    profile_deg : sequence of float
        The sky's profile angles [deg].
    wavelength_nm : float
        Where the BSDF is evaluated [nm] (grey: any).

    Returns
    -------
    LobeTable
    """
    from mitsuba_ir.kernel import lobe_quadrature as lq  # lazy: the Dr.Jit kernel only where it is needed

    pz = tuple(float(p) for p in profile_deg)
    par = sr_parameters(bsdf)
    key = array_cache.cache_key(TABLE_VERSION, QUAD_POINTS, TAIL_POINTS, lq.TAIL_FROM_DEG, lq.TAIL_FULL_DEG,
                                KINK_OFFSETS_DEG, PSI_DEG, pz, tuple(sorted(par.items())))
    z, mu, psi = lobe_grid(pz)
    got = array_cache.load(CACHE_NAME, key, ("values",), finite=("values",))
    if got is not None and got["values"].shape == (len(z), len(mu), len(psi), len(pz)):
        return LobeTable(z, mu, psi, got["values"])
    zz, mm, pp = (a.ravel() for a in np.meshgrid(z, mu, psi, indexing="ij"))
    wo, zen = node_frames(zz, mm, pp)
    vals = lq.lobe_weights(bsdf, wo, zen, pz, wavelength_nm, QUAD_POINTS, TAIL_POINTS)
    vals = vals.reshape(len(z), len(mu), len(psi), len(pz))
    if not np.all(np.isfinite(vals)):
        raise FloatingPointError("specular lobe table: non-finite values (the BSDF's samples)")
    array_cache.store(CACHE_NAME, key, {"values": vals})
    return LobeTable(z, mu, psi, vals)


def hit_geometry(si, hit) -> tuple:
    """(wo, zenith) (N, 3) local of the hits of a traced SurfaceInteraction: the view direction ``si.wi`` and the
    world +z in the shading frame.

    Parameters
    ----------
    si : mitsuba.SurfaceInteraction3f
        All rays' interactions.
    hit : ndarray of bool
        Which rays hit.

    Returns
    -------
    tuple of ndarray
        [1].
    """
    wo = np.asarray(si.wi, float).T[hit]
    f = si.sh_frame
    zen = np.stack([np.asarray(f.s, float)[2], np.asarray(f.t, float)[2], np.asarray(f.n, float)[2]], axis=1)[hit]
    return wo, zen


def specular_layer(mi, scene, sensor, crop, size, bins, tau_grid, n_sub: int = 8, traced=None) -> np.ndarray:
    # size: the same arguments as diffuse.diffuse_layer, and its traced rays when they exist
    """(K, h, w) the specular layer on ``crop`` (x0, y0, w, h) of a ``size``^2 film for ``bins`` with the
    transmission ``tau_grid`` on ``bins.grid_m``: the rays of :func:`mitsuba_ir.kernel.inspect.trace_crop` (``traced``
    when the caller has them, else traced here with ``n_sub``), the lobe table, the sky's profiles.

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
        The crop's rays, already traced (with ``frames=True``, else the frames are traced again).

    Returns
    -------
    ndarray, shape (K, h, w)
        [W m-2 sr-1 nm-1].
    """
    from mitsuba_ir.kernel.inspect import trace_crop  # lazy: loads NumPy only where it is used
    from mitsuba_ir.kernel.lobe_quadrature import hit_weights  # lazy: the Dr.Jit kernel only where it is needed

    tr = traced if traced is not None else trace_crop(mi, scene, sensor, crop, size, n_sub, frames=True)
    x0, y0, w, h = crop
    env = scene.environment()
    pz = banded_sky_layout(env)["profile_zenith_deg"]
    fine, q = bins.quadrature(tau_grid)
    _, L = sky_profiles(mi, env, fine * 1e9)  # (J, n_fine)
    table = lobe_table(scene.shapes()[0].bsdf(), pz, 0.5 * (fine[0] + fine[-1]) * 1e9)
    W = hit_weights(tr.si, tr.hit, (table.z_deg, table.mu, table.psi_deg), table.values)  # (N, J)
    per_pixel = np.stack([np.bincount(tr.pixel, weights=W[:, j] * tr.weight, minlength=h * w)
                          for j in range(W.shape[1])], axis=1)  # (h w, J)
    return (per_pixel @ (L @ q.T)).T.reshape(bins.k, h, w)


def table_error(bsdf, profile_deg, wavelength_nm: float, n: int = 2000, seed: int = 0) -> dict:
    """The table's interpolation error at ``n`` random geometries (uniform in z_m and psi, mu_o = u^2) against the
    lobe quadrature at the same points: max and RMS of |W_table - W_direct| summed over j, and the reflectance
    scale (the largest sum_j W, rho_spec at b = 0).

    Parameters
    ----------
    bsdf : mitsuba.BSDF
        The BSDF.
    profile_deg : sequence of float
        The profiles [deg].
    wavelength_nm : float
        [nm].
    n : int
        Points [1].
    seed : int
        Their seed.

    Returns
    -------
    dict
        ``max``, ``rms``, ``scale`` [1].
    """
    from mitsuba_ir.kernel.lobe_quadrature import lobe_weights  # lazy: the Dr.Jit kernel only where it is needed

    rng = np.random.default_rng(seed)
    z, mu, psi = rng.uniform(0.0, 180.0, n), rng.uniform(0.0, 1.0, n) ** 2, rng.uniform(0.0, 180.0, n)
    direct = lobe_weights(bsdf, *node_frames(z, mu, psi), profile_deg, wavelength_nm, QUAD_POINTS, TAIL_POINTS)
    err = np.abs(lobe_table(bsdf, profile_deg, wavelength_nm)(z, mu, psi) - direct).sum(axis=1)
    return {"max": float(err.max()), "rms": float(math.sqrt(np.mean(err**2))), "scale": float(direct.sum(1).max())}
