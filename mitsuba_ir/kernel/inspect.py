"""What a loaded Mitsuba scene holds: its BSDF lobes and emitters, whether its environment is black in a band,
whether it is one convex mesh, and rays traced through a film crop (the fixed geometry of the forward models)."""
from __future__ import annotations

import numpy as np


def env_is_black(mi, scene, lo_nm, hi_nm) -> bool:
    import drjit as dr

    env = scene.environment()
    if env is None:
        return True
    n = 4096
    rng = np.random.default_rng(1)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(-d[:, 0], -d[:, 1], -d[:, 2])
    lam = rng.uniform(lo_nm, hi_nm, size=(n, 4))
    si.wavelengths = mi.Spectrum(*[mi.Float(lam[:, j]) for j in range(4)])
    return float(np.max(np.array(env.eval(si)))) == 0.0


def single_convex(mi, scene) -> bool:
    shapes = list(scene.shapes())
    if len(shapes) != 1 or not shapes[0].is_mesh():
        return False
    import trimesh

    s = shapes[0]
    v = np.array(s.vertex_positions_buffer()).reshape(-1, 3)
    f = np.array(s.faces_buffer()).reshape(-1, 3)
    m = trimesh.Trimesh(v, f, process=True)
    m.merge_vertices()
    return bool(m.is_convex)


def scene_flags(mi, scene):
    has_em = has_d = has_s = False
    for s in scene.shapes():
        has_em |= s.emitter() is not None
        b = s.bsdf()
        if b is not None:
            fl = b.flags()
            has_d |= mi.has_flag(fl, mi.BSDFFlags.DiffuseReflection)
            has_s |= mi.has_flag(fl, mi.BSDFFlags.GlossyReflection) or mi.has_flag(fl, mi.BSDFFlags.DeltaReflection)
    return has_em, has_d, has_s


def trace_crop(mi, scene, sensor, crop, size: int, n_sub: int = 2):
    """Rays of ``sensor`` (a ``size``^2 film) through n_sub x n_sub stratified points of every pixel of ``crop``
    (x0, y0, w, h), intersected with ``scene``.  Returns (pixel: (Ns,) flat crop index of each hit, p: (Ns, 3)
    world positions [m], n: (Ns, 3) normals, the SurfaceInteraction of all rays, hit: mask over all rays)."""
    x0, y0, w, h = crop
    jj, ii = np.meshgrid(np.arange(w * n_sub), np.arange(h * n_sub))
    fx = (x0 + (jj + 0.5) / n_sub) / size
    fy = (y0 + (ii + 0.5) / n_sub) / size
    ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(fx.ravel().astype(np.float32), fy.ravel().astype(np.float32)),
                               mi.Point2f(0.5, 0.5))
    si = scene.ray_intersect(ray)
    hit = np.asarray(si.is_valid(), bool)
    p = np.asarray(si.p, float).T[hit]
    nrm = np.asarray(si.n, float).T[hit]
    pixel = ((ii.ravel() // n_sub) * w + jj.ravel() // n_sub)[hit]
    return pixel, p, nrm, si, hit
