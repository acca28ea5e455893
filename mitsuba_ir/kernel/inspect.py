"""What a loaded Mitsuba scene holds: its BSDF lobes and emitters, whether its environment is black in a band,
whether it is one convex mesh, and rays traced through a film crop (the fixed geometry of the forward models)."""
from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from mitsuba_ir.kernel.hostmem import host_array


def env_is_black(mi, scene, lo_nm, hi_nm) -> bool:
    """Whether the scene's environment emitter radiates nothing in [lo_nm, hi_nm] (no environment counts as black): its
    radiance sampled on a grid of directions and wavelengths.

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.
    lo_nm, hi_nm : float
        The band [nm].

    Returns
    -------
    bool
    """
    import drjit as dr  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    env = scene.environment()
    if env is None:
        return True
    n = 4096
    rng = np.random.default_rng(1)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(*(mi.Float(host_array(-d[:, j])) for j in range(3)))
    lam = rng.uniform(lo_nm, hi_nm, size=(n, 4))
    si.wavelengths = mi.Spectrum(*[mi.Float(host_array(lam[:, j])) for j in range(4)])
    return float(np.max(np.array(env.eval(si)))) == 0.0


def is_closed_convex(vertices, faces, rel_tol: float = 1e-6) -> bool:
    """Whether a triangle mesh (``vertices`` (V, 3) [m], ``faces`` (F, 3) indices) bounds one convex body: after
    merging coincident vertices (UV seams) it is closed and consistently oriented (every edge shared by exactly two
    faces, traversed once each way), one genus-0 surface (V - E + F = 2), and locally convex (across every edge the
    neighbouring face's third vertex lies on the inner side of the face's plane, within ``rel_tol`` of the mesh's
    size), with outward normals (positive enclosed volume).  A closed, connected, locally convex surface bounds a
    convex body.  NumPy only (O(F log F)).

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
        [m].
    faces : ndarray of int, shape (F, 3)
        Vertex indices.
    rel_tol : float
        Tolerance relative to the body's size [1].

    Returns
    -------
    bool
    """
    v = np.asarray(vertices, float).reshape(-1, 3)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    if len(v) < 4 or len(f) < 4:
        return False
    scale = float(np.linalg.norm(v.max(0) - v.min(0)))
    if not np.isfinite(scale) or scale <= 0:
        return False
    _, inv = np.unique(np.round(v / (scale * 1e-9)).astype(np.int64), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    f = inv[f]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
    nv = int(inv.max()) + 1
    pos = np.zeros((nv, 3))
    pos[inv] = v
    a, b, c = pos[f[:, 0]], pos[f[:, 1]], pos[f[:, 2]]
    n = np.cross(b - a, c - a)
    if np.any(np.linalg.norm(n, axis=1) <= (scale * 1e-12) ** 2):
        return False  # a zero-area face
    # directed edges (i -> j) of each face, with the face's third vertex
    src = f[:, [0, 1, 2]].reshape(-1)
    dst = f[:, [1, 2, 0]].reshape(-1)
    face = np.repeat(np.arange(len(f)), 3)
    key = src * nv + dst
    order = np.argsort(key)
    if np.any(np.diff(key[order]) == 0):
        return False  # an edge traversed twice the same way: not consistently oriented (or not manifold)
    rev = dst * nv + src
    j = np.searchsorted(key[order], rev)
    j = np.minimum(j, len(key) - 1)
    if not np.array_equal(key[order][j], rev):
        return False  # an edge with no opposite: open
    twin_face = face[order][j]
    n_edges = len(key) // 2
    if nv - n_edges + len(f) != 2:
        return False  # several bodies, or handles
    if float(np.einsum("ij,ij->", a, np.cross(b, c))) <= 0:
        return False  # inward-facing normals (negative enclosed volume): the one-sided BSDFs would see its back
    g = f[twin_face]
    third = pos[g.sum(1) - src - dst]  # the twin face's vertex off the shared edge
    height = np.einsum("ij,ij->i", n[face], third - pos[src]) / np.linalg.norm(n[face], axis=1)
    return bool(np.all(height <= rel_tol * scale))


def single_convex(mi, scene) -> bool:
    """The scene holds one mesh and it bounds a convex body (:func:`is_closed_convex`).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    bool
    """
    shapes = list(scene.shapes())
    if len(shapes) != 1 or not shapes[0].is_mesh():
        return False
    s = shapes[0]
    return is_closed_convex(np.array(s.vertex_positions_buffer()), np.array(s.faces_buffer()))


def scene_flags(mi, scene):
    """What a scene's shapes hold: (any emitter, any diffuse lobe, any specular or glossy lobe), read from their BSDFs'
    flags; the render plans its passes from them.

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    tuple of bool
        (emission, diffuse, specular).
    """
    has_em = has_d = has_s = False
    for s in scene.shapes():
        has_em |= s.emitter() is not None
        b = s.bsdf()
        if b is not None:
            fl = b.flags()
            has_d |= mi.has_flag(fl, mi.BSDFFlags.DiffuseReflection)
            has_s |= mi.has_flag(fl, mi.BSDFFlags.GlossyReflection) or mi.has_flag(fl, mi.BSDFFlags.DeltaReflection)
    return has_em, has_d, has_s


def has_sun(mi, scene) -> bool:
    """The scene holds a directional emitter (its sun): the flag alone, nothing traced or read.

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    bool
    """
    return any(mi.has_flag(em.flags(), mi.EmitterFlags.DeltaDirection) for em in scene.emitters())


def suns(mi, scene) -> list:
    """The scene's directional emitters (its sun) as [(unit vector towards the light (3,), wavelengths [nm],
    irradiance [W/(m^2 nm)] at them)] (an ``irregular`` irradiance spectrum; other spectra are read at 1 nm
    steps over 200 nm - 20 um).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.

    Returns
    -------
    list of tuple
        (direction [1], wavelengths [nm], irradiance [W m-2 nm-1]) per sun.
    """
    import drjit as dr  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    out = []
    for em in scene.emitters():
        if not mi.has_flag(em.flags(), mi.EmitterFlags.DeltaDirection):
            continue
        it = dr.zeros(mi.Interaction3f)
        ds, _ = em.sample_direction(it, mi.Point2f(0.5, 0.5))
        d = np.array([float(dr.slice(ds.d.x)), float(dr.slice(ds.d.y)), float(dr.slice(ds.d.z))])
        params = mi.traverse(em)
        keys = [k for k in params.keys() if k.endswith("irradiance.values")]
        wkeys = [k for k in params.keys() if k.endswith("irradiance.wavelengths")]
        if keys and wkeys:
            lam, val = np.array(params[wkeys[0]], float).ravel(), np.array(params[keys[0]], float).ravel()
        else:
            lam = np.arange(200.0, 20000.0, 1.0)
            si = dr.zeros(mi.SurfaceInteraction3f, len(lam) // 4)
            si.wavelengths = mi.Spectrum(*[mi.Float(host_array(lam.reshape(-1, 4)[:, j])) for j in range(4)])
            _, w = em.sample_direction(si, mi.Point2f(0.5, 0.5))
            val = np.array(w).reshape(4, -1).T.ravel()
        out.append((d / np.linalg.norm(d), lam, val))
    return out


#: sub-samples of a pixel on the target's outline (see :func:`trace_crop`): a randomly shifted (0, m, 2)-net of this many
#: points.  The n_sub x n_sub grid projects a straight edge along the pixel rows or columns onto n_sub positions, so an
#: outline pixel's coverage is rounded to 1/n_sub the same way all along a straight limb: the default scene's limb,
#: 0.19 of a pixel, came out 0.25 at n_sub 4 and 8 and 0 at 2, which moved a wide spot's fitted peak by +1.5 / -4.9 K
#: (docs/retrieval.md).  The shifted net is exact in expectation (a new shift per pixel), within 1/64 of a pixel on a
#: straight edge.
REFINE_POINTS = 64


@dataclass
class TracedCrop:
    """Rays traced through a film crop: per hit the flat crop ``pixel`` index, world position ``p`` (Ns, 3) [m], normal
    ``n`` (Ns, 3) and quadrature ``weight`` (a pixel's weights sum to 1: its mean is ``bincount(pixel, weight *
    value)``); ``si`` the SurfaceInteraction of all rays, ``hit`` the mask of the hits among them, ``refined`` the
    number of outline pixels sampled by the net."""

    pixel: np.ndarray
    p: np.ndarray
    n: np.ndarray
    si: object
    hit: np.ndarray
    weight: np.ndarray
    refined: int = 0


def subpixel_net(n_points: int, shift) -> np.ndarray:
    """(n_points, 2) points in the unit pixel: the Hammersley (0, m, 2)-net in base 2 (``n_points`` = 2^m; every
    elementary interval of area 1/n_points holds one point, so n_points distinct positions along either axis),
    shifted by ``shift`` (2,) modulo 1 (Cranley-Patterson: each point uniform in the pixel, the set still
    equidistributed).

    Parameters
    ----------
    n_points : int
        A power of 2.
    shift : ndarray, shape (2,)
        The Cranley-Patterson shift [pixel].

    Returns
    -------
    ndarray, shape (n_points, 2)
        Points in the unit pixel [pixel].
    """
    m = int(round(np.log2(n_points)))
    if 2**m != n_points:
        raise ValueError(f"the outline net needs a power of 2 points, got {n_points}")
    i = np.arange(n_points)
    rev = np.zeros(n_points, dtype=np.int64)
    for b in range(m):
        rev |= ((i >> b) & 1) << (m - 1 - b)
    pts = np.stack([(i + 0.5) / n_points, (rev + 0.5) / n_points], axis=1)
    return np.mod(pts + np.asarray(shift, float)[None, :], 1.0)


def _trace(mi, scene, sensor, fx, fy, size, frames: bool = False):
    import drjit as dr  # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM

    ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(mi.Float(host_array(np.ravel(fx) / size)),
                                                    mi.Float(host_array(np.ravel(fy) / size))), mi.Point2f(0.5, 0.5))
    si = scene.ray_intersect(ray)
    valid = si.is_valid()
    # one kernel for what the callers read (each read back alone re-traced every ray, 0.3 s each); the view
    # directions and shading frames (12 floats a ray) only for those that ask
    dr.eval(valid, si.p, si.n, *((si.wi, si.sh_frame) if frames else ()))
    return si, np.asarray(valid, bool)


def _outline(pix, hit, shape, per_pixel, labels=None) -> np.ndarray:
    """(npx,) the pixels whose 3 x 3 neighbourhood of pixels holds both a hit and a miss or, among the hits, both
    values of ``labels`` (a step between two pixels is caught even where the grid missed the sliver of it)."""
    from scipy.ndimage import binary_dilation  # lazy: scipy.ndimage costs ~55 ms to import, which `camera` paid

    npx = shape[0] * shape[1]
    n_hit = np.bincount(pix[hit], minlength=npx)
    near = np.ones((3, 3), bool)

    def both(a, b):
        return binary_dilation(a.reshape(shape), structure=near) & binary_dilation(b.reshape(shape), structure=near)

    out = both(n_hit > 0, n_hit < per_pixel)
    if labels is not None:
        n_true = np.bincount(pix[hit], weights=labels[hit].astype(float), minlength=npx)
        out |= both(n_true > 0, n_true < n_hit)
    return out.ravel()


def trace_crop(mi, scene, sensor, crop, size: int, n_sub: int = 2, refine: int = REFINE_POINTS, split=None,
               seed: int = 0, rule: str = "gauss", frames: bool = False) -> TracedCrop:
    # size: the crop, its film, the two quadratures and the step the caller knows of (each a documented choice)
    """Rays of ``sensor`` (a ``size``^2 film) through the pixels of ``crop`` (x0, y0, w, h), intersected with
    ``scene``: the n_sub x n_sub product Gauss-Legendre rule (exact for polynomials of degree 2 n_sub - 1 along each
    axis: the integrand is smooth inside the body; the midpoint rule's h^2 error needed n_sub 16 for a 0.15 m spot on
    a 256^2 film, Gauss-Legendre's h^(2 n_sub) converges at 2-4), except
    on the target's outline -- the pixels whose 3 x 3 neighbourhood holds both hits and misses at n_sub, or hits with
    both values of ``split(p, n)`` (a temperature step the caller knows of, e.g. a one-sided hot spot) -- which are
    sampled by a :func:`subpixel_net` of ``refine`` points with a seeded shift per pixel (0: the grid everywhere;
    the shift depends on the pixel, not on n_sub, so that two quadratures differ only inside the body).  ``rule``
    "midpoint": the n_sub x n_sub cell centres with equal weights instead (the thesis baseline's rays).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.
    sensor : mitsuba.Sensor
        The orthographic sensor.
    crop : tuple of int
        (x0, y0, w, h) [px].
    size : int
        The film's side [px].
    n_sub : int
        Rule points per pixel and axis [1].
    refine : int
        Points of the net in outline pixels [1].
    split : callable, optional
        Which pixels get the net.
    seed : int
        The net's shift seed.
    rule : {"gauss", "midpoint"}
        The rule inside the body.
    frames : bool
        Also evaluate ``si.wi`` and ``si.sh_frame`` with the hits (the specular layer reads them).

    Returns
    -------
    TracedCrop
    """
    x0, y0, w, h = crop
    npx = w * h
    if rule == "gauss":
        xi, wi = np.polynomial.legendre.leggauss(int(n_sub))  # Gauss-Legendre nodes and weights on [-1, 1]
        node, wt = 0.5 * (xi + 1.0), 0.5 * wi
    elif rule == "midpoint":
        node, wt = (np.arange(n_sub) + 0.5) / n_sub, np.full(n_sub, 1.0 / n_sub)
    else:
        raise ValueError(f"trace_crop: rule must be 'gauss' or 'midpoint', got {rule!r}")
    # the (h n_sub, w n_sub) grid of rule points, row-major, from its rows' and columns' own coordinates (the same
    # numbers as index arithmetic on the whole grid, at a fifth of its cost)
    grid = (h * n_sub, w * n_sub)
    col, row = np.repeat(np.arange(w), n_sub), np.repeat(np.arange(h), n_sub)
    fx = np.broadcast_to(x0 + col + np.tile(node, w), grid).ravel()
    fy = np.broadcast_to((y0 + row + np.tile(node, h))[:, None], grid).ravel()
    pix = (row[:, None] * w + col[None, :]).ravel()
    weight = (np.tile(wt, h)[:, None] * np.tile(wt, w)[None, :]).ravel()
    si, hit = _trace(mi, scene, sensor, fx, fy, size, frames)
    outline = np.zeros(npx, bool)
    if refine:
        labels = None
        if split is not None:
            labels = np.zeros(len(hit), bool)
            labels[hit] = split(_hits(si.p, hit), _hits(si.n, hit))
        outline = _outline(pix, hit, (h, w), n_sub * n_sub, labels)
    if outline.any():
        keep = ~outline[pix]
        rows = np.flatnonzero(outline)
        shifts = np.random.default_rng(seed).random((npx, 2))  # one per pixel of the crop: the same for any n_sub
        # (len(rows) * refine, 2): the one net, shifted per pixel (subpixel_net's arithmetic, all pixels at once)
        net = np.mod(subpixel_net(refine, (0.0, 0.0))[None, :, :] + shifts[rows][:, None, :], 1.0).reshape(-1, 2)
        rp = np.repeat(rows, refine)
        fx = np.concatenate([fx[keep], x0 + rp % w + net[:, 0]])
        fy = np.concatenate([fy[keep], y0 + rp // w + net[:, 1]])
        pix = np.concatenate([pix[keep], rp])
        weight = np.concatenate([weight[keep], np.full(len(rp), 1.0 / refine)])
        si, hit = _trace(mi, scene, sensor, fx, fy, size, frames)
    return TracedCrop(pix[hit], _hits(si.p, hit), _hits(si.n, hit), si, hit, weight[hit], int(outline.sum()))


def geometry_key(mi, scene, sensor) -> str:
    """A digest of what :func:`trace_crop`'s rays see: every shape's own parameters (its type, transform and mesh
    buffers: ``mi.traverse``'s names without a dot, so not its BSDF or emitter) and the sensor's. Two scenes with the
    same key trace the same hits (a study's two bands: one geometry, other spectra).

    Parameters
    ----------
    mi : module
        Mitsuba.
    scene : mitsuba.Scene
        The scene.
    sensor : mitsuba.Sensor
        The sensor the rays come from.

    Returns
    -------
    str
        SHA-256 hex digest.
    """
    import hashlib  # lazy: only where a render reuses its traces

    h = hashlib.sha256()

    def add(obj):
        h.update(type(obj).__name__.encode())
        params = mi.traverse(obj)
        for k in sorted(k for k in params.keys() if "." not in k):
            v = params[k]
            h.update(k.encode())
            try:
                h.update(np.ascontiguousarray(np.asarray(v, dtype=np.float64)).tobytes())
            except (TypeError, ValueError):  # a value with no numeric form: its text
                h.update(repr(v).encode())

    for shape in scene.shapes():
        add(shape)
    add(sensor)
    return h.hexdigest()


def _hits(v, hit) -> np.ndarray:
    """(n_hit, 3) float64 of a traced Dr.Jit 3-vector at the hits: its float32 rows masked, then widened (the same
    numbers as widening all of it and masking the transposed copy, at a third of the cost)."""
    return np.asarray(v)[:, hit].T.astype(float)


# --------------------------------------------------------------------------- the project's plugins, from outside
#: XML type name -> class name of the project's plugins (their modules in mitsuba_ir.kernel.plugins)
PLUGIN_CLASSES = {"banded_sky": "BandedSky", "sandford_robertson": "SandfordRobertsonBSDF",
                  "gaussian_hotspot": "GaussianHotspot", "temperature_map": "TemperatureMap",
                  "thermal": "ThermalEmitter", "target_path": "TargetPath"}


def is_plugin(obj, name: str) -> bool:
    """Whether ``obj`` is an instance of the project's plugin ``name`` (its XML ``type``), in the current variant
    (the plugin modules are re-executed per variant, so the class is looked up each time).

    Parameters
    ----------
    obj : object
        A Mitsuba object.
    name : str
        The plugin's XML type.

    Returns
    -------
    bool
    """
    cls = getattr(importlib.import_module(f"mitsuba_ir.kernel.plugins.{name}"), PLUGIN_CLASSES[name])
    return isinstance(obj, cls)


def parameters(mi, obj) -> dict:
    """{name: value} of what ``obj`` exposes through ``traverse`` (``mi.traverse``; nested objects' names joined with
    dots, e.g. ``temperature.peak_temperature`` of a thermal emitter).

    Parameters
    ----------
    mi : module
        Mitsuba.
    obj : object
        A Mitsuba object.

    Returns
    -------
    dict
        Name -> value [each parameter's unit].
    """
    p = mi.traverse(obj)
    return {k: p[k] for k in p.keys()}


def banded_sky_layout(env) -> dict:
    """What the closed-form diffuse layer needs of a ``banded_sky``: whether it interpolates between its profiles,
    its to-world matrix (4 x 4) and its profiles' zenith angles [deg].

    Parameters
    ----------
    env : mitsuba.Emitter
        A ``banded_sky``.

    Returns
    -------
    dict
        ``interpolate``, ``to_world`` (4 x 4), ``profile_zenith_deg`` [deg].
    """
    return {"interpolate": bool(getattr(env, "m_interp", False)),
            "to_world": np.asarray(env.m_to_world.matrix, float).reshape(4, 4),
            "profile_zenith_deg": np.asarray(env.m_profile_zenith, float)}


def sr_diffuse(bsdf) -> tuple:
    """(b, rho_d) of a ``sandford_robertson`` BSDF: the lobe parameter b and the diffuse reflectivity where it is a
    constant (else None).

    Parameters
    ----------
    bsdf : mitsuba.BSDF
        A ``sandford_robertson`` BSDF.

    Returns
    -------
    tuple
        (b [1], rho_d [1] or None).
    """
    p = sr_parameters(bsdf)
    return p["b"], p["rho_d"]


def sr_parameters(bsdf) -> dict:
    """What a table of a ``sandford_robertson`` BSDF's specular lobe depends on: ``b``, ``e`` [1], ``cutoff``,
    ``delta`` (a mirror, e below the plugin's threshold) and ``eps``, ``rho_d`` where they are constants (else None).

    Parameters
    ----------
    bsdf : mitsuba.BSDF
        A ``sandford_robertson`` BSDF.

    Returns
    -------
    dict
    """
    from mitsuba_ir.kernel.drutil import const_value, scalar  # lazy: drutil imports Dr.Jit (after kernel.runtime)

    return {"b": scalar(bsdf.m_b), "e": scalar(bsdf.m_e), "cutoff": bool(bsdf.m_cutoff), "delta": bool(bsdf.m_delta),
            "eps": const_value(bsdf.m_eps), "rho_d": const_value(bsdf.m_rho_d)}


def hotspot_truth(mi, emitter) -> dict | None:
    """The Gaussian hot spot of a thermal emitter whose temperature is a ``gaussian_hotspot`` (read through
    ``mi.traverse``): {"center": (3,) [m], "normal": (3,) unit, "peak_temperature_k", "body_temperature_k",
    "sigma_m"}; None for any other temperature.

    Parameters
    ----------
    mi : module
        Mitsuba.
    emitter : mitsuba.Emitter
        A thermal emitter.

    Returns
    -------
    dict or None
        The hot spot (lengths [m], temperatures [K]).
    """
    from mitsuba_ir.kernel.drutil import scalar  # lazy: drutil imports Dr.Jit (after kernel.runtime)

    p = parameters(mi, emitter)
    if "temperature.center" not in p or "temperature.peak_temperature" not in p:
        return None
    normal = np.asarray(p["temperature.normal"], float).ravel()[:3]
    return {"center": np.asarray(p["temperature.center"], float).ravel()[:3], "normal": normal / np.linalg.norm(normal),
            "peak_temperature_k": scalar(p["temperature.peak_temperature"]),
            "body_temperature_k": scalar(p["temperature.body_temperature"]), "sigma_m": scalar(p["temperature.sigma"])}
