"""Helpers for the Kirchhoff/energy tests: an independent quadrature of a BSDF plugin's
reflectance (lobe-centred spherical grid over outgoing directions; no half-vectors, no
tables), and the thermal emitter's directional emissivity read through Mitsuba."""
import math

import drjit as dr
import numpy as np


def _si(mi, wi, n):
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wavelengths = dr.full(mi.Spectrum, 10000.0, n)
    si.wi = wi
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.n = mi.Vector3f(0, 0, 1)
    return si


def plugin_reflectance(mi, bsdf, mu, mode="Radiance", n_g=700, n_c=1200):
    """int f(w_i, w_o) cos(theta_o) dw_o for w_i at cos(theta) = mu, by a midpoint rule on a
    grid centred on the mirror direction: angle gamma from the mirror direction = pi u^3
    (dense near the lobe); azimuth chi about it on [0, pi] (doubled: the BSDF is symmetric
    about the plane of incidence) as chi = pi (1 - cos(pi v))/2, dense towards the plane of
    incidence, where a grazing lobe is squeezed to a width ~ cos(theta).  Includes every lobe."""
    st = math.sqrt(max(1 - mu * mu, 0.0))
    mirror = np.array([-st, 0.0, mu])
    a = np.array([0.0, 1.0, 0.0])
    u1 = np.cross(a, mirror)
    u1 /= np.linalg.norm(u1)
    u2 = np.cross(mirror, u1)
    u = (np.arange(n_g) + 0.5) / n_g
    gam = np.pi * u**3
    dgam = 3 * np.pi * u**2 / n_g
    v = (np.arange(n_c) + 0.5) / n_c
    chi = np.pi * (1 - np.cos(np.pi * v)) / 2
    dchi = np.pi**2 * np.sin(np.pi * v) / (2 * n_c)
    G, C = np.meshgrid(gam, chi, indexing="ij")
    W = (2 * np.sin(G) * dgam[:, None] * dchi[None, :]).ravel()
    wo = (np.sin(G)[..., None] * (np.cos(C)[..., None] * u1 + np.sin(C)[..., None] * u2)
          + np.cos(G)[..., None] * mirror).reshape(-1, 3)
    n = wo.shape[0]
    wi = mi.Vector3f(np.full(n, st), np.zeros(n), np.full(n, mu))
    ctx = mi.BSDFContext(getattr(mi.TransportMode, mode))
    val = np.array(bsdf.eval(ctx, _si(mi, wi, n), mi.Vector3f(wo[:, 0], wo[:, 1], wo[:, 2]))[0], dtype=np.float64)
    return float(np.sum(val * W))


def sample_albedo(mi, bsdf, mu, mode, n=1_000_000, seed=0):
    """Mean and standard error of the sample weight from w_i at cos(theta) = mu."""
    st = math.sqrt(max(1 - mu * mu, 0.0))
    wi = mi.Vector3f(dr.full(mi.Float, st, n), 0.0, dr.full(mi.Float, mu, n))
    rng = np.random.default_rng(seed)
    ctx = mi.BSDFContext(getattr(mi.TransportMode, mode))
    _, w = bsdf.sample(ctx, _si(mi, wi, n), mi.Float(rng.random(n)), mi.Point2f(rng.random(n), rng.random(n)))
    w = np.array(w[0], dtype=np.float64)
    return float(w.mean()), float(w.std() / math.sqrt(n))


def surface(mi, bsdf_dict, temperature=300.0, emitter_extra=None):
    """A rectangle with the given BSDF and a thermal emitter: (shape, bsdf, emitter)."""
    em = {"type": "thermal", "temperature": temperature}
    em.update(emitter_extra or {})
    shape = mi.load_dict({"type": "rectangle", "bsdf": bsdf_dict, "emitter": em})
    return shape, shape.bsdf(), shape.emitter()


def emitted_over_planck(mi, emitter, mu, temperature=300.0):
    """L_emitted / B(T) towards cos(theta) = mu (local frame of the emitter's surface)."""
    from mitsuba_ir.kernel.plugins.thermal import planck_nm

    st = math.sqrt(max(1 - mu * mu, 0.0))
    si = _si(mi, mi.Vector3f(st, 0.0, mu), 1)
    L = emitter.eval(si)
    B = planck_nm(si.wavelengths, mi.Float(temperature))
    return float((L / B)[0][0])
