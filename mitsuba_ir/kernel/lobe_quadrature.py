"""The specular lobe of a scene's own BSDF integrated against zenith profiles, by a deterministic quadrature in one
Dr.Jit kernel (the table behind :mod:`mitsuba_ir.render.specular`).

For geometry node i (the direction towards the camera ``wo_i`` and the world zenith ``zenith_i``, both in the local
shading frame, normal +z) and profile zenith angles z_0 < ... < z_{J-1} [deg], the kernel returns::

    W_ij = int f_s(w, wo_i) cos(theta_w) h_j(z(w)) dw ,   z(w) = acos(w . zenith_i) [deg]

with h_j the piecewise-linear "hat" of node j (the interpolation weights of a profile sky, clamped outside: sum_j
h_j = 1), f_s the BSDF's glossy/delta lobes only (the render's ``specular`` pass).  The directions are the BSDF's own
samples (``bsdf.sample``, so the integrand's weight f cos / pdf is the plugin's), at an n x n product grid on the
unit square mapped by u = t - sin(2 pi t) / (2 pi) on each axis: the map's weight 1 - cos(2 pi t) vanishes at the
square's edges, where the GGX lobe's visible-normal map sends its heavy tail (the midpoint rule alone converges as
1/n there; measured on 4000 random nodes, e = 0.0042: max |W_16 - W_64| 9e-4 of rho_spec 0.2, RMS 7e-5, the
largest at grazing incidence mu < 0.003; 5e-3 and 4e-4 with the plain midpoint rule).

One lane per node, a symbolic loop over the n^2 samples: no per-sample storage.  Units: angles in degrees; W is
dimensionless (a reflectance split over the profiles).
"""
from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from mitsuba_ir.kernel.hostmem import host_array


def sample_grid(n: int) -> tuple:
    """(u1, u2, weight) of the n x n rule on the unit square (flat, n^2 each; the weights sum to 1).

    Parameters
    ----------
    n : int
        Points per axis [1].

    Returns
    -------
    tuple of ndarray
        u1, u2 [1], weight [1].
    """
    t = (np.arange(int(n)) + 0.5) / int(n)
    u = t - np.sin(2.0 * math.pi * t) / (2.0 * math.pi)
    w = (1.0 - np.cos(2.0 * math.pi * t)) / int(n)
    u1, u2 = np.meshgrid(u, u, indexing="ij")
    return u1.ravel(), u2.ravel(), np.outer(w, w).ravel()


#: the partition of unity between the two rules: the BSDF's samples within TAIL_FROM_DEG of the mirror direction,
#: the grid beyond TAIL_FULL_DEG, a smooth step (in log angle) between
TAIL_FROM_DEG = 1.5
TAIL_FULL_DEG = 3.0


def tail_grid(n_radial: int, n_azimuth: int) -> tuple:
    """(angle from the mirror direction [rad], azimuth about it [rad], weight [sr]) of the tail's product rule: the
    angle log-spaced from TAIL_FROM_DEG to 180 deg (midpoints in log angle), the azimuth uniform; the weight is the
    solid angle times the tail's share 1 - chi of the partition (flat, n_radial * n_azimuth each).

    Parameters
    ----------
    n_radial, n_azimuth : int
        Points [1].

    Returns
    -------
    tuple of ndarray
    """
    a0, span = math.radians(TAIL_FROM_DEG), math.log(math.pi / math.radians(TAIL_FROM_DEG))
    s = (np.arange(int(n_radial)) + 0.5) / int(n_radial)
    th = a0 * np.exp(span * s)
    phi = (np.arange(int(n_azimuth)) + 0.5) / int(n_azimuth) * 2.0 * math.pi
    w_r = np.sin(th) * th * span / int(n_radial) * (1.0 - core_share(th))
    T, P = np.meshgrid(th, phi, indexing="ij")
    return T.ravel(), P.ravel(), np.repeat(w_r, int(n_azimuth)) * (2.0 * math.pi / int(n_azimuth))


def core_share(angle_rad):
    """chi(angle) of the partition: 1 below TAIL_FROM_DEG, 0 above TAIL_FULL_DEG, a C1 smooth step in log angle
    between (NumPy or Dr.Jit).

    Parameters
    ----------
    angle_rad : ndarray or Float
        Angle from the mirror direction [rad].

    Returns
    -------
    ndarray or Float
        [1].
    """
    a0, a1 = math.radians(TAIL_FROM_DEG), math.radians(TAIL_FULL_DEG)
    if isinstance(angle_rad, np.ndarray) or np.isscalar(angle_rad):
        x = np.clip(np.log(np.maximum(angle_rad, 1e-30) / a0) / math.log(a1 / a0), 0.0, 1.0)
    else:
        x = dr.clip(dr.log(dr.maximum(angle_rad, 1e-30) / a0) / math.log(a1 / a0), 0.0, 1.0)
    return 1.0 - x * x * (3.0 - 2.0 * x)


def _hats(z, profile_deg):
    """[h_j(z)] the interpolation weights of the profile angles (clamped outside)."""
    pz = [float(v) for v in profile_deg]
    out = []
    for j in range(len(pz)):
        lo = (z - pz[j - 1]) / (pz[j] - pz[j - 1]) if j > 0 else mi.Float(1.0)
        hi = (pz[j + 1] - z) / (pz[j + 1] - pz[j]) if j < len(pz) - 1 else mi.Float(1.0)
        out.append(dr.clip(dr.minimum(lo, hi), 0.0, 1.0))
    return out


def _mirror(si):
    return mi.Vector3f(-si.wi.x, -si.wi.y, si.wi.z)


def _step(bsdf, ctx, si, zen, grid, i, profile_deg, acc):
    """One sample of the core's loop: the BSDF's direction, its weight f cos / pdf times the rule's and chi, spread
    over the hats."""
    u1, u2, wq = (dr.gather(mi.Float, g, i) for g in grid)
    bs, w = bsdf.sample(ctx, si, mi.Float(0.5), mi.Point2f(u1, u2))
    chi = core_share(dr.safe_acos(dr.dot(bs.wo, _mirror(si))))
    w_all = dr.select(bs.pdf > 0, w[0] * wq, 0.0)
    w0 = w_all * chi
    z = dr.acos(dr.clip(dr.dot(bs.wo, zen), -1.0, 1.0)) * (180.0 / math.pi)
    return [a + h * w0 for a, h in zip(acc[:-1], _hats(z, profile_deg))] + [acc[-1] + w_all]


def _tail_step(bsdf, ctx, si, zen, tail, i, profile_deg, acc):
    """One point of the tail's loop: the direction at (angle, azimuth) about the mirror direction, f cos from the
    BSDF's eval times the rule's weight, spread over the hats."""
    th, ph, wq = (dr.gather(mi.Float, g, i) for g in tail)
    r = _mirror(si)
    t1, t2 = mi.coordinate_system(r)
    st = dr.sin(th)
    d = dr.cos(th) * r + st * (dr.cos(ph) * t1 + dr.sin(ph) * t2)
    f = bsdf.eval(ctx, si, d)
    w0 = f[0] * wq
    z = dr.acos(dr.clip(dr.dot(d, zen), -1.0, 1.0)) * (180.0 / math.pi)
    return [a + h * w0 for a, h in zip(acc[:-1], _hats(z, profile_deg))] + [acc[-1]]


@dr.syntax
def _integrate(bsdf, si, zen, grid, n_samples, tail, n_tail, profile_deg):
    """The symbolic loops: one lane per node, the core's samples and the tail's points accumulated in registers."""
    ctx = mi.BSDFContext()
    ctx.type_mask = +(mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.DeltaReflection)
    acc = [mi.Float(0.0) for _ in range(len(profile_deg) + 1)]  # the hats, then the lobe's whole reflectance
    i = mi.UInt32(0)
    while i < n_samples:
        acc = _step(bsdf, ctx, si, zen, grid, i, profile_deg, acc)
        i += 1
    k = mi.UInt32(0)
    while k < n_tail:
        acc = _tail_step(bsdf, ctx, si, zen, tail, k, profile_deg, acc)
        k += 1
    return acc


def lobe_weights(bsdf, wo, zenith, profile_deg, wavelength_nm: float, n: int = 16, tail: tuple = (16, 24),
                 chunk: int = 1 << 18) -> np.ndarray:
    """(N, J) W_ij (module doc) of ``bsdf`` for N nodes.

    Parameters
    ----------
    bsdf : mitsuba.BSDF
        The BSDF (its glossy/delta lobes; a grey one: the first wavelength lane is used).
    wo : ndarray, shape (N, 3)
        Unit directions towards the camera, local (normal +z) [1].
    zenith : ndarray, shape (N, 3)
        The world zenith in the same frames [1].
    profile_deg : sequence of float
        The profiles' zenith angles, increasing [deg].
    wavelength_nm : float
        Where the BSDF is evaluated [nm].
    n : int
        The core's points per axis [1].
    tail : tuple of int
        The tail's points in angle and azimuth [1].
    chunk : int
        Nodes per kernel launch [1].

    Returns
    -------
    ndarray, shape (N, J)
        [1].
    """
    wo, zenith = np.asarray(wo, float), np.asarray(zenith, float)
    grid = [mi.Float(host_array(g)) for g in sample_grid(n)]
    tail_pts = [mi.Float(host_array(g)) for g in tail_grid(*tail)]
    out = np.empty((len(wo), len(profile_deg)))
    for a in range(0, len(wo), chunk):
        b = min(a + chunk, len(wo))
        si = dr.zeros(mi.SurfaceInteraction3f, b - a)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
        si.wi = mi.Vector3f(*(mi.Float(host_array(c)) for c in wo[a:b].T))
        si.wavelengths = mi.Spectrum(float(wavelength_nm))
        zen = mi.Vector3f(*(mi.Float(host_array(c)) for c in zenith[a:b].T))
        acc = _integrate(bsdf, si, zen, grid, mi.UInt32(int(n) * int(n)), tail_pts, mi.UInt32(int(tail[0] * tail[1])),
                         list(profile_deg))
        dr.eval(*acc)
        part = np.stack([np.asarray(v, float) for v in acc[:-1]], axis=1)
        # the split's sum to the reflectance of the BSDF's samples alone (exact to float32: their weights are smooth)
        tot = part.sum(axis=1, keepdims=True)
        out[a:b] = part * np.divide(np.asarray(acc[-1], float)[:, None], tot, out=np.zeros_like(tot), where=tot > 0)
    return out


def _axis_cell(axis, n, x):
    """(index i, fraction t) of x on a sorted axis (Dr.Jit Float of n nodes), clamped to its ends."""
    i = dr.binary_search(0, n - 1, lambda k: dr.gather(mi.Float, axis, k) <= x)
    i = mi.UInt32(dr.clip(mi.Int32(i) - 1, 0, n - 2))
    a, b = dr.gather(mi.Float, axis, i), dr.gather(mi.Float, axis, i + 1)
    return i, dr.clip((x - a) / (b - a), 0.0, 1.0)


def hit_weights(si, hit, axes, values) -> np.ndarray:
    """(N_hit, J) a lobe table (axes z_m [deg], mu_o, psi [deg]; ``values`` (n_z, n_mu, n_psi, J)) interpolated
    trilinearly at the hits of a traced SurfaceInteraction, in one kernel: the view direction ``si.wi`` and the world
    zenith (+z) in the shading frame give (z_m, mu_o, psi) as :func:`mitsuba_ir.render.specular.hit_coordinates`
    does; a hit facing away from its shading normal gets 0.

    Parameters
    ----------
    si : mitsuba.SurfaceInteraction3f
        All rays' interactions.
    hit : ndarray of bool
        Which rays hit.
    axes : tuple of ndarray
        The table's axes [deg, 1, deg].
    values : ndarray
        The table [1].

    Returns
    -------
    ndarray, shape (N_hit, J)
        [1].
    """
    idx = mi.UInt32(host_array(np.flatnonzero(hit), np.uint32))
    wo = dr.normalize(dr.gather(mi.Vector3f, si.wi, idx))
    f = si.sh_frame
    zen = mi.Vector3f(dr.gather(mi.Float, f.s.z, idx), dr.gather(mi.Float, f.t.z, idx), dr.gather(mi.Float, f.n.z, idx))
    mu = dr.clip(wo.z, 0.0, 1.0)
    r = mi.Vector3f(-wo.x, -wo.y, wo.z)
    cz = dr.clip(dr.dot(r, zen), -1.0, 1.0)
    s = dr.safe_sqrt(1.0 - mu * mu)
    tiny = s < 1e-6
    e1 = dr.select(tiny, mi.Vector3f(1.0, 0.0, 0.0), (mi.Vector3f(0.0, 0.0, 1.0) - mu * r) / dr.select(tiny, 1.0, s))
    e2 = dr.cross(r, e1)
    tz = zen - cz * r
    coords = (dr.acos(cz) * (180.0 / math.pi), mu, dr.atan2(dr.abs(dr.dot(tz, e2)), dr.dot(tz, e1)) * (180.0 / math.pi))
    cells = [_axis_cell(mi.Float(host_array(a)), len(a), x) for a, x in zip(axes, coords)]
    nz, nm, npsi, nj = values.shape
    table = mi.Float(host_array(values.ravel()))
    out = [mi.Float(0.0) for _ in range(nj)]
    for c in range(8):
        b = [(c >> k) & 1 for k in range(3)]
        w = mi.Float(1.0)
        for (_, t), bk in zip(cells, b):
            w = w * (t if bk else 1.0 - t)
        node = ((cells[0][0] + b[0]) * nm + cells[1][0] + b[1]) * npsi + cells[2][0] + b[2]
        for j in range(nj):
            out[j] = out[j] + w * dr.gather(mi.Float, table, node * nj + j)
    front = wo.z > 0.0
    out = [dr.select(front, v, 0.0) for v in out]
    dr.eval(*out)
    return np.stack([np.asarray(v, float) for v in out], axis=1)
