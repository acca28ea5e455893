"""The non-parametric estimator: texel temperatures around the spot plus one for the rest of the body, and eps, by
Gauss-Newton with a smoothness prior on the exact texel -> FPA-pixel map."""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse as sps
from scipy.sparse.csgraph import connected_components

from mitsuba_ir.analysis.forward import TargetGeometry
from mitsuba_ir.analysis.inversion.problem import TwoBandProblem, refl_factor
from mitsuba_ir.analysis.inversion.texel_modes import MODE_TOLERANCE_SIGMA, TexelOperator, band_operator


@dataclass
class TexelGrid:
    """Piecewise-constant temperature texels in the spot frame: axial position z [m] (along the target's axis
    from the spot centre) x azimuth phi [rad] about the axis (from the spot normal, via the hit normals).
    index: (Ns,) texel of each hit of the band's geometry, -1 = rest of the body; z_c, phi_c: (n,) centres."""

    dz: float
    dphi: float
    radius_m: float
    z_range: tuple
    z_c: np.ndarray
    phi_c: np.ndarray
    keys: np.ndarray  # (n, 2) integer (iz, iphi)


def _hit_coords(problem: TwoBandProblem, g: TargetGeometry):
    c, n, ax, lat = problem.spot_frame()
    z = (g.p - c) @ ax
    nperp = g.n - np.outer(g.n @ ax, ax)
    phi = np.arctan2(nperp @ lat, nperp @ n)
    return z, phi


def texel_grid(problem: TwoBandProblem, texel_m: float | None = None, z_range=(-1.5, 3.5),
               phi_max_rad: float | None = None) -> TexelGrid:
    """Texels of ``texel_m`` (default: one FPA pixel's footprint on the target) over ``z_range`` [m] and the
    azimuths the camera sees (within ``phi_max_rad`` of the spot normal where given: the limb's grazing texels,
    which the data hardly constrain, then belong to the rest of the body).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    texel_m : float, optional
        Texel side [m].
    z_range : tuple of float
        Along the axis [m].
    phi_max_rad : float, optional
        Azimuths kept [rad].

    Returns
    -------
    TexelGrid
    """
    b = problem.bands[0]
    g = b.geometry
    h = b.image.header
    if texel_m is None:
        texel_m = h.object_plane_pixel_m * h.oversampling
    if not (math.isfinite(texel_m) and texel_m > 0):
        raise ValueError(f"texel size must be finite and > 0 m, got {texel_m}")
    c, n, ax, lat = problem.spot_frame()
    # radius of the body of revolution: p_perp - c_perp = r (n_perp - n)
    dp = (g.p - c) - np.outer((g.p - c) @ ax, ax)
    nperp = g.n - np.outer(g.n @ ax, ax)
    dn = nperp - n
    ok = np.linalg.norm(dn, axis=1) > 0.2
    r = float(np.median(np.linalg.norm(dp[ok], axis=1) / np.linalg.norm(dn[ok], axis=1))) if np.any(ok) else 0.5
    z, phi = _hit_coords(problem, g)
    dphi = texel_m / r
    inr = (z >= z_range[0]) & (z < z_range[1])
    iz = np.floor((z - z_range[0]) / texel_m).astype(int)
    ip = np.floor(phi / dphi + 0.5).astype(int)
    if phi_max_rad is not None:
        inr &= np.abs(ip * dphi) <= phi_max_rad
    keys = np.unique(np.stack([iz[inr], ip[inr]], axis=1), axis=0)
    return TexelGrid(float(texel_m), float(dphi), r, tuple(z_range), z_range[0] + (keys[:, 0] + 0.5) * texel_m,
                     keys[:, 1] * dphi, keys)


def texel_index(problem, grid: TexelGrid, g: TargetGeometry) -> np.ndarray:
    """Each hit's texel (-1 outside the grid).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    grid : TexelGrid
        The texels.
    g : TargetGeometry
        The hits.

    Returns
    -------
    ndarray of int
    """
    z, phi = _hit_coords(problem, g)
    iz = np.floor((z - grid.z_range[0]) / grid.dz).astype(int)
    ip = np.floor(phi / grid.dphi + 0.5).astype(int)
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    inr = (z >= grid.z_range[0]) & (z < grid.z_range[1])
    return np.array([lut.get((a_, b_), -1) if m else -1 for a_, b_, m in zip(iz, ip, inr)], int)


def texel_operator(problem: TwoBandProblem, grid: TexelGrid, tol_sigma: float = MODE_TOLERANCE_SIGMA) -> list:
    """Per band the exact linear map of the forward model for piecewise-constant temperatures, electrons per unit
    (tau B)_k in each texel and in the rest of the body at the scene's emissivity, in spectral modes
    (:mod:`~mitsuba_ir.analysis.inversion.texel_modes`: the fewest whose truncation error on probe fields is at most
    ``tol_sigma`` of the noise).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    grid : TexelGrid
        The texels.
    tol_sigma : float
        The modes' truncation error allowed [noise sigma].

    Returns
    -------
    list of TexelOperator
        Per band.
    """
    return [band_operator(b, texel_index(problem, grid, b.geometry), len(grid.keys), tol_sigma)
            for b in problem.bands]


@dataclass
class InverseFit:
    """What :func:`fit_inverse` (or :func:`choose_smoothness`) found.

    Attributes
    ----------
    grid : TexelGrid
        The texels.
    t_texel_k, sigma_texel_k : ndarray
        Each texel's temperature and its posterior 1-sigma [K].
    t_rest_k : float
        The rest of the body's temperature [K].
    emissivity, sigma_emissivity : float
        The emissivity and its 1-sigma [1].
    chi2 : float
        The cost: data and prior [1].
    chi2_data : float
        The data's part [1].
    n_data : int
        Data residuals.
    iterations : int
        Gauss-Newton iterations.
    seconds : float
        Wall time [s].
    peak_texel : int
        The hottest texel's index.
    peak_temperature_k, peak_sigma_k : float
        Its temperature and 1-sigma [K].
    smoothness_k : float
        The prior's scale [K].
    log_evidence : float
        log p(data | smoothness) [1].
    evidence_slope, prior_gamma : float
        d log_evidence / d ln(smoothness) at this fit [1] (:func:`evidence_slope`) = the prior's chi^2 minus
        ``prior_gamma``, MacKay's number of directions the prior rather than the data determines [1].
    residuals, jacobian : ndarray, optional
        The whitened residuals [1] and their Jacobian [1] (with ``jacobian=True``).
    smoothness_search : list of tuple, optional
        (smoothness [K], log-evidence [1]) of every fit the search made (:func:`choose_smoothness`).
    smoothness_at_bound : bool, optional
        The search stopped at a bound of its range.
    """

    grid: TexelGrid
    t_texel_k: np.ndarray
    sigma_texel_k: np.ndarray
    t_rest_k: float
    emissivity: float
    sigma_emissivity: float
    chi2: float
    chi2_data: float
    n_data: int
    iterations: int
    seconds: float
    peak_texel: int
    peak_temperature_k: float
    peak_sigma_k: float
    smoothness_k: float
    log_evidence: float
    evidence_slope: float = math.nan
    prior_gamma: float = math.nan
    residuals: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    smoothness_search: list | None = None
    smoothness_at_bound: bool | None = None

    @property
    def chi2_data_per_pixel(self) -> float:
        """chi^2 of the data / max(n_data, 1) [1]."""
        return self.chi2_data / max(self.n_data, 1)


def fit_inverse(problem: TwoBandProblem, texel_m: float | None = None, z_range=(-1.5, 3.5),
                smoothness_k: float = 40.0, max_iter: int = 40, progress=None, grid: TexelGrid | None = None,
                ops=None, start=None, jacobian: bool = False) -> InverseFit:
    # size: the inverse method's own options (texels, prior, iterations, warm starts, precomputed operators)
    """Non-parametric retrieval: texel temperatures T = exp(u), the rest of the body's temperature and eps, by
    damped Gauss-Newton on the noise-weighted misfit plus a prior (T_i - T_j) / smoothness_k ~ N(0, 1) over
    neighbouring texels (axial and azimuthal).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    texel_m : float, optional
        Texel side [m].
    z_range : tuple of float
        [m].
    smoothness_k : float
        The prior's scale [K].
    max_iter : int
        Gauss-Newton iterations [1].
    progress : callable, optional
        ``progress(advance, description)``.
    grid : TexelGrid, optional
        Given texels.
    ops : list, optional
        Given operators.
    start : tuple, optional
        (texel temperatures [K], the rest of the body [K], emissivity [1]); default :func:`data_start`.
    jacobian : bool
        Keep the Jacobian.

    Returns
    -------
    InverseFit
    """
    t0 = time.perf_counter()
    if not (math.isfinite(smoothness_k) and smoothness_k > 0):
        raise ValueError(f"smoothness must be finite and > 0 K, got {smoothness_k}")
    grid = grid or texel_grid(problem, texel_m, z_range)
    ops = ops or texel_operator(problem, grid)
    start = data_start(problem, grid) if start is None else start
    u, u_rest, eps = np.log(np.asarray(start[0], float)), math.log(float(start[1])), float(start[2])
    misfit = _TexelMisfit(problem, ops, len(grid.keys), *_neighbour_pairs(grid), smoothness_k)
    u, u_rest, eps, it, cost, r, H = _damped_gauss_newton(misfit, u, u_rest, eps, max_iter, progress)
    if jacobian:
        r, H, _, J = misfit(u, u_rest, eps, True, full=True)
    p = _posterior(misfit, u, u_rest, cost, r, H)
    return InverseFit(grid, p["t_texel_k"], p["sigma_texel_k"], p["t_rest_k"], eps, p["sigma_emissivity"], cost,
                      p["chi2_data"], p["n_data"], it, time.perf_counter() - t0, p["peak_texel"],
                      p["peak_temperature_k"], p["peak_sigma_k"], smoothness_k, p["log_evidence"],
                      p["evidence_slope"], p["prior_gamma"], *((r, J) if jacobian else ()))


def data_start(problem: TwoBandProblem, grid: TexelGrid) -> tuple:
    """The data-driven start of :func:`fit_inverse`: (texel temperatures [K] from :func:`texel_start`, the rest of
    the body [K], emissivity [1]) from the problem's initial guess.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    grid : TexelGrid
        The texels.

    Returns
    -------
    tuple
        (ndarray [K], float [K], float [1]).
    """
    x0 = problem.initial_guess()
    return texel_start(problem, grid, x0[1], x0[5]), max(x0[1], 100.0), float(x0[5])


def _neighbour_pairs(grid: TexelGrid) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) index arrays of the texel pairs the prior ties together: axial and azimuthal neighbours."""
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    pairs = [(i, lut[(a + da, b + db)]) for i, (a, b) in enumerate(grid.keys) for da, db in ((1, 0), (0, 1))
             if (a + da, b + db) in lut]
    return (np.array(v, int) for v in zip(*pairs)) if pairs else (np.zeros(0, int), np.zeros(0, int))


class _TexelMisfit:
    """The inverse method's whitened residuals (data, then prior) as a function of (u = log T per texel, log T of the
    rest, eps), and their normal equations: per band the whitened texel Jacobian (window pixels x texels, from the
    spectral modes of :class:`TexelOperator`) and its symmetric rank update J^T J; with ``full`` the whole Jacobian
    too."""

    def __init__(self, problem: TwoBandProblem, ops, n: int, pi, pj, smoothness_k: float):
        self.problem, self.ops, self.n, self.pi, self.pj = problem, ops, n, pi, pj
        self.smoothness_k = smoothness_k
        self.planck = [b.geometry.planck for b in problem.bands]
        self.eps0 = problem.eps0
        self.ws = [1.0 / np.sqrt(b.var[b.mask]) for b in problem.bands]
        self.approximate = False  # J_u^T J_u from the leading modes' Grams (the iterations) or exact (the posterior)
        self.wfull = []  # per window pixel: the whitening weight, 0 outside the mask
        for b, w in zip(problem.bands, self.ws):
            wf = np.zeros(b.mask.size)
            wf[b.mask.ravel()] = w
            self.wfull.append(wf)

    def __call__(self, u, u_rest, eps, jac=False, full=False):
        """Residuals ``r``; with ``jac`` (r, H = J^T J, g = J^T r, J or None); with ``full`` J always."""
        n = self.n
        T, Tr = np.exp(u), math.exp(u_rest)
        res, cols = [], []
        H = np.zeros((n + 2, n + 2))
        gv = np.zeros(n + 2)
        for bi, (b, op) in enumerate(zip(self.problem.bands, self.ops)):
            rb, col = self._band(bi, b, op, T, Tr, eps, jac, full, H, gv)
            res.append(rb)
            if col is not None:
                cols.append(col)
        pr = (T[self.pi] - T[self.pj]) / self.smoothness_k
        r = np.concatenate(res + [pr])
        if not jac:
            return r
        rows = np.arange(len(self.pi))
        Jp = sps.csr_matrix((np.concatenate([T[self.pi], -T[self.pj]]) / self.smoothness_k,
                             (np.tile(rows, 2), np.concatenate([self.pi, self.pj]))), shape=(len(self.pi), n + 2))
        H += (Jp.T @ Jp).toarray()
        gv += Jp.T @ pr
        return r, H, gv, (np.vstack(cols + [Jp.toarray()]) if full else None)

    def _band(self, bi, b, op: TexelOperator, T, Tr, eps, jac, full, H, gv):
        # size: one band's model, residuals and its share of the normal equations (accumulated into H, gv)
        """One band's whitened residuals and (``full``) its Jacobian columns; with ``jac`` its share of H and g,
        added in place."""
        n, eps0, ws = self.n, self.eps0, self.ws[bi]
        B, dB = self.planck[bi](T, derivative=True)  # (K, n)
        Br, dBr = self.planck[bi](np.array([Tr]), derivative=True)
        ts = b.tau_scale
        a = ts * (eps / eps0) * dB * T[None, :]  # (K, n): d model / d u_n = sum_k G[k, :, n] a[k, n]
        exact = jac and (full or not self.approximate)
        if exact:  # the model and the whitened texel Jacobian (q, n; rows outside the mask 0) in one pass
            em, Ju = op.apply_and_jacobian(B, a, self.wfull[bi])
        else:
            em = op.apply(B)
        em = em + op.rest.T @ Br[:, 0]
        m = b.s_const.ravel() + ts * ((eps / eps0) * em + refl_factor(eps, eps0) * b.s_refl.ravel())
        msk = b.mask.ravel()
        rb = (m - b.data.ravel())[msk] * ws
        if not jac:
            return rb, None
        Jr = ts * (eps / eps0) * (op.rest.T @ (dBr[:, 0] * Tr))[msk] * ws
        Je = ts * (em / eps0 - (b.s_refl.ravel() / (1 - eps0) if eps0 < 1.0 else 0.0))[msk] * ws
        V = np.zeros((len(msk), 3))
        V[msk] = np.column_stack([Jr, Je, rb])
        if exact:
            cross = Ju.T @ V  # (n, 3): J_u^T [Jr, Je, r]
            H[:n, :n] += Ju.T @ Ju
        else:  # J_u = W sum_j Phi_j diag(c_j): J_u^T V = sum_j diag(c_j) Phi_j^T W V, exact; J_u^T J_u from the Grams
            ca = op.coefficients(a)
            cross = np.einsum("jn,jnm->nm", ca, op.transpose_apply(self.wfull[bi][:, None] * V))
            H[:n, :n] += op.gram_hessian(a, self.wfull[bi])
        H[:n, n:] += cross[:, :2]
        H[n:, :n] += cross[:, :2].T
        H[n:, n:] += V[:, :2].T @ V[:, :2]
        gv[:n] += cross[:, 2]
        gv[n:] += V[:, :2].T @ V[:, 2]
        if not full:
            return rb, None
        return rb, np.column_stack([Ju[msk], Jr, Je])


def _damped_gauss_newton(misfit: _TexelMisfit, u, u_rest, eps, max_iter: int, progress):
    """Levenberg-Marquardt on ``misfit`` from (u, u_rest, eps): at most a factor e^0.5 per iteration in T, eps in
    [0.01, 1]; stops when the cost falls by < 1e-7 relative or no step lowers it. The iterations' J_u^T J_u from the
    leading modes' Grams (:meth:`TexelOperator.gram_hessian`: no q n^2 product per iteration; the gradient exact; a
    damping that fails to make the normal equations positive definite counts as a rejected step), the returned H
    exact (float64) at the final point. Returns (u, u_rest, eps, iterations, cost,
    residuals, H)."""
    n = misfit.n
    lam = 1e-3
    misfit.approximate = True
    r, H, gvec, _ = misfit(u, u_rest, eps, True)
    cost = float(r @ r)
    it = 0
    c_new = cost
    for it in range(1, max_iter + 1):
        while True:
            Hd = H + lam * np.diag(np.diag(H) + 1e-12)
            try:
                step = -sla.solve(Hd, gvec, assume_a="pos")
            except (np.linalg.LinAlgError, ValueError):  # not positive definite in float32: damp more
                lam *= 10
                if lam > 1e8:
                    break
                continue
            step[:n + 1] = np.clip(step[:n + 1], -0.5, 0.5)  # at most a factor e^0.5 per iteration in T
            nu, nr, ne = u + step[:n], u_rest + step[n], float(np.clip(eps + step[n + 1], 0.01, 1.0))
            r_new = misfit(nu, nr, ne)
            c_new = float(r_new @ r_new)
            if c_new < cost:
                lam = max(lam / 5, 1e-9)
                break
            lam *= 10
            if lam > 1e8:
                break
        if progress is not None:
            progress(it)
        if c_new >= cost:
            break
        rel = (cost - c_new) / cost
        u, u_rest, eps = nu, nr, ne
        r, H, gvec, _ = misfit(u, u_rest, eps, True)
        cost = c_new
        if rel < 1e-7:
            break
    misfit.approximate = False
    r, H, _, _ = misfit(u, u_rest, eps, True)
    return u, u_rest, eps, it, float(r @ r), r, H


def _posterior(misfit: _TexelMisfit, u, u_rest, cost: float, r, H) -> dict:
    """The estimate's posterior (Laplace): texel temperatures and 1-sigma, the rest's temperature, eps' 1-sigma, the
    data's chi^2, the peak texel, and the log-evidence of the smoothness (for choose_smoothness: the
    prior's normaliser on its range, rank = texels - connected pieces of the neighbour graph; d T / d u = T)."""
    n = misfit.n
    cov = np.linalg.inv(H)
    T = np.exp(u)
    _, logdet = np.linalg.slogdet(H)
    rank = _prior_rank(n, misfit.pi, misfit.pj)
    log_ev = -0.5 * cost - 0.5 * logdet + float(np.sum(u)) - rank * math.log(misfit.smoothness_k)
    sig_T = T * np.sqrt(np.clip(np.diag(cov)[:n], 0, None))
    ip = int(np.argmax(T))
    nd = sum(int(b.mask.sum()) for b in misfit.problem.bands)
    return {"t_texel_k": T, "sigma_texel_k": sig_T, "t_rest_k": math.exp(u_rest),
            "sigma_emissivity": float(math.sqrt(max(cov[n + 1, n + 1], 0.0))), "chi2_data": float(np.sum(r[:nd] ** 2)),
            "n_data": nd, "peak_texel": ip, "peak_temperature_k": float(T[ip]), "peak_sigma_k": float(sig_T[ip]),
            "log_evidence": float(log_ev),
            **dict(zip(("evidence_slope", "prior_gamma"),
                       evidence_slope(T, cov, misfit.pi, misfit.pj, misfit.smoothness_k, rank)))}


def evidence_slope(T, cov, pi, pj, smoothness_k: float, rank: int) -> tuple[float, float]:
    """d log p(data | s) / d ln s at a fit's optimum (s = smoothness_k [K]) of the Laplace evidence
    -cost/2 - ln det H / 2 + sum u - rank ln s:

        slope = chi^2_prior - gamma,   gamma = rank - tr(H^-1 J_p^T J_p),

    MacKay's gamma, the number of directions the prior rather than the data determines. The cost's total derivative
    is its explicit one at the optimum (the prior's chi^2 ||T_i - T_j||^2 / s^2 is -2 x its derivative), and H's
    prior part J_p^T J_p scales as s^-2. The optimum's shift with s drops out where the model is linear in T: H =
    D G D with D = diag(T) and G the normal matrix in T, so ln det H = ln det G + 2 sum u and the evidence is
    -cost/2 - ln det G / 2 - rank ln s, whose slope with G held is the above (tests/unit/analysis/
    test_evidence_search.py: exact to 1e-6 on a problem linear in T; the Planck function's curvature in T is what
    it neglects here). J_p's rows are (T_i e_i - T_j e_j) / s in u.

    Parameters
    ----------
    T : ndarray
        The texels' temperatures at the optimum [K].
    cov : ndarray
        H^-1 over (u = ln T, u_rest, eps) [1].
    pi, pj : ndarray
        The prior's neighbour pairs, texel indices [1].
    smoothness_k : float
        The prior's scale s [K].
    rank : int
        The prior's rank [1].

    Returns
    -------
    tuple of float
        (slope [1], gamma [1]).
    """
    if len(pi) == 0:
        return float(-rank), float(rank)
    s2 = smoothness_k ** 2
    chi2_p = float(np.sum((T[pi] - T[pj]) ** 2)) / s2
    d = np.diag(cov)
    tr = float(np.sum(T[pi] ** 2 * d[pi] + T[pj] ** 2 * d[pj] - 2 * T[pi] * T[pj] * cov[pi, pj])) / s2
    gamma = rank - tr
    return chi2_p - gamma, gamma


def _prior_rank(n: int, pi, pj) -> int:
    """Rank of the first-difference prior's precision on ``n`` texels with neighbour pairs (pi, pj): n minus the
    connected pieces of the neighbour graph (a constant on each piece is unconstrained)."""
    if n == 0:
        return 0
    A = sp.coo_matrix((np.ones(len(pi)), (pi, pj)), shape=(n, n))
    return n - int(connected_components(A, directed=False)[0])


#: the smoothness search range [K] of choose_smoothness (first differences between neighbouring texels)
SMOOTHNESS_RANGE_K = (1.0, 1000.0)


def choose_smoothness(problem: TwoBandProblem, texel_m: float | None = None, z_range=(-1.5, 3.5), grid=None,
                      ops=None, start=None, bounds_k=SMOOTHNESS_RANGE_K, xatol: float = 0.1, max_iter: int = 40,
                      progress=None) -> dict:
    # size: fit_inverse's own options passed through, and the search's range, tolerance and iterations
    """:func:`fit_inverse` at the smoothness [K] the data choose: the maximum of the evidence p(data | smoothness)
    (type-II maximum likelihood; the Laplace approximation at each fit's optimum, ``log_evidence``), found from
    the evidence's slope in log smoothness (:func:`search_log_smoothness`: MacKay's fixed-point update;
    two to four fits where the old bounded search made seven to nine) within ``bounds_k`` to ``xatol`` (a fit
    near an earlier one starts from its optimum). Returns
    that fit, with "smoothness_k" the chosen value and "smoothness_search" [(smoothness_k, log_evidence)]. Its
    texels' 1-sigma is the posterior at the chosen smoothness (it holds the data's noise; the smoothness' own
    uncertainty is not added).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    texel_m : float, optional
        [m].
    z_range : tuple of float
        [m].
    grid : TexelGrid, optional
        Given texels.
    ops : list, optional
        Given operators.
    start : tuple, optional
        As :func:`fit_inverse`'s [K, K, 1].
    bounds_k : tuple of float
        The search range [K].
    xatol : float
        The search's tolerance in ln(smoothness) [1] (0.1: 10 %).
    max_iter : int
        [1].
    progress : callable, optional
        ``progress(advance, description)``.

    Returns
    -------
    InverseFit
        The fit at the chosen smoothness, with the search's curve.
    """
    lo, hi = (float(v) for v in bounds_k)
    if not (0 < lo < hi and np.isfinite(hi)):
        raise ValueError(f"smoothness bounds must satisfy 0 < lo < hi, got {bounds_k}")
    grid = grid or texel_grid(problem, texel_m, z_range)
    ops = ops or texel_operator(problem, grid)
    xlo, xhi = math.log(lo), math.log(hi)
    done = {}
    start = data_start(problem, grid) if start is None else start  # (once: 5 s on the default renders)

    def fit_at(x):
        # warm-started from the nearest earlier fit within SMOOTHNESS_WARM_START (a start from a much smoother or
        # rougher optimum crawled: s = 20 -> 89.6 K took 100 iterations where the data-driven start takes 37)
        near = min(done, key=lambda k: abs(k - x), default=None)
        st = start if near is None or abs(near - x) > SMOOTHNESS_WARM_START else done[near]
        f = fit_inverse(problem, grid=grid, ops=ops, smoothness_k=math.exp(x), start=st, max_iter=max_iter)
        done[x] = (f.t_texel_k, f.t_rest_k, f.emissivity)
        return f

    fits, at_bound = search_log_smoothness(fit_at, math.log(SMOOTHNESS_START_K), xlo, xhi, xatol, progress)
    best = min(fits, key=lambda k: -fits[k].log_evidence)
    return dataclasses.replace(
        fits[best], smoothness_search=sorted((math.exp(k), f.log_evidence) for k, f in fits.items()),
        smoothness_at_bound=bool(at_bound or min(abs(best - xlo), abs(best - xhi)) < 2 * xatol))


#: the first smoothness [K] of choose_smoothness' search, and the most fits it makes
SMOOTHNESS_START_K = 20.0
SMOOTHNESS_MAX_FITS = 12
#: the largest step of the search in ln(smoothness) [1] (a factor ~4.5), and the largest distance from an earlier
#: fit that it starts from that fit's optimum [1]
SMOOTHNESS_MAX_STEP = 1.5
SMOOTHNESS_WARM_START = 0.5


def search_log_smoothness(fit_at, x0: float, xlo: float, xhi: float, xatol: float = 0.1, progress=None,
                          max_fits: int = SMOOTHNESS_MAX_FITS) -> tuple[dict, bool]:
    """The evidence's maximum over x = ln(smoothness) in [xlo, xhi] from ``x0``: ``fit_at(x)`` returns a fit with
    ``log_evidence``, ``evidence_slope`` (d log_evidence / dx) and ``prior_gamma``; each next x from
    :func:`_next_log_smoothness` (clipped to the range), stopping when the step is below ``xatol`` [1] or after
    ``max_fits`` fits.

    Parameters
    ----------
    fit_at : callable
        ``fit_at(x)`` -> a fit at smoothness e^x [K].
    x0, xlo, xhi : float
        The first x and the range [1].
    xatol : float
        The tolerance in x [1].
    progress : callable, optional
        ``progress(fits so far)``.
    max_fits : int
        The most fits [1].

    Returns
    -------
    tuple
        ({x: fit}, whether it stopped against a bound); the caller takes the fit of the largest evidence.
    """
    fits, x = {}, min(max(x0, xlo), xhi)
    for _ in range(max_fits):
        f = fits[x] = fit_at(x)
        if progress is not None:
            progress(len(fits))
        x_new = min(max(_next_log_smoothness(x, f), xlo), xhi)
        if abs(x_new - x) < xatol:
            return fits, x in (xlo, xhi) and x_new == x
        x = x_new
    return fits, False


def _next_log_smoothness(x: float, fit: InverseFit) -> float:
    """The next ln(smoothness) of the evidence search from the fit at ``x``: MacKay's fixed-point update s^2 <- s^2
    chi^2_prior / gamma (the slope chi^2_prior - gamma is zero at the maximum; the step has the slope's sign), at
    most SMOOTHNESS_MAX_STEP. (A secant step on the slopes, tried as well, took more fits from most starts on
    tests/unit/analysis/test_evidence_search.py's problem: 4-7 where this takes 2-4.)"""
    g, gamma = fit.evidence_slope, fit.prior_gamma
    chi2_p = g + gamma
    step = 0.5 * math.log(chi2_p / gamma) if chi2_p > 0 and gamma > 0 else math.copysign(SMOOTHNESS_MAX_STEP, g)
    return x + float(np.clip(step, -SMOOTHNESS_MAX_STEP, SMOOTHNESS_MAX_STEP))


def apparent_field(problem: TwoBandProblem, eps: float, band: int = 0, t_grid=None) -> np.ndarray:
    """Window-shaped apparent temperature [K]: per FPA pixel, the uniform body temperature (this model, emissivity
    ``eps``) that reproduces the measured signal -- coverage, atmosphere and reflection accounted for, the spot's
    blur not (a start for :func:`fit_inverse`).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    eps : float
        Emissivity [1].
    band : int
        The band's index.
    t_grid : ndarray, optional
        Temperatures tried [K].

    Returns
    -------
    ndarray
        [K].
    """
    b = problem.bands[band]
    tg = np.geomspace(100.0, 3000.0, 48) if t_grid is None else np.asarray(t_grid, float)
    M = np.stack([b.model(np.full(len(b.geometry.pixel), t), eps, problem.eps0) for t in tg])  # (nT, *window)
    out = np.empty(b.data.shape)
    for idx in np.ndindex(b.data.shape):
        m = M[(slice(None),) + idx]
        out[idx] = np.interp(b.data[idx], m, tg) if m[-1] > m[0] else np.nan
    return out


def texel_start(problem: TwoBandProblem, grid: TexelGrid, t_body: float, eps: float) -> np.ndarray:
    """Start temperatures of the texels: the MWIR apparent temperature (:func:`apparent_field`) of the FPA pixel
    each texel's hits fall in most, floored at ``t_body``.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    grid : TexelGrid
        The texels.
    t_body : float
        [K].
    eps : float
        [1].

    Returns
    -------
    ndarray
        [K].
    """
    b = problem.bands[0]
    g, op = b.geometry, b.op
    app = apparent_field(problem, eps)
    idx = texel_index(problem, grid, g)
    x0, y0, w, h = g.crop
    r = ((g.pixel // w + y0 - op.shift) // op.os) - op.window[0]
    c = ((g.pixel % w + x0 - op.shift) // op.os) - op.window[2]
    t = np.full(len(grid.keys), float(t_body))
    ok = (idx >= 0) & (r >= 0) & (r < app.shape[0]) & (c >= 0) & (c < app.shape[1])
    vals = app[r[ok], c[ok]]
    s = np.bincount(idx[ok], weights=np.nan_to_num(vals, nan=t_body), minlength=len(t))
    n = np.bincount(idx[ok], minlength=len(t))
    t = np.where(n > 0, s / np.maximum(n, 1), t)
    return np.maximum(t, t_body)


def texel_truth(problem: TwoBandProblem, grid: TexelGrid, theta) -> np.ndarray:
    """Mean true temperature over each texel's hits (the piecewise-constant field's target value).

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    grid : TexelGrid
        The texels.
    theta : ndarray
        The true law's parameters [SI: K, m, 1 per parameter].

    Returns
    -------
    ndarray
        [K].
    """
    g = problem.bands[0].geometry
    idx = texel_index(problem, grid, g)
    t = problem.hotspot_temperature(g, theta)
    ok = idx >= 0
    s = np.bincount(idx[ok], weights=t[ok], minlength=len(grid.keys))
    c = np.bincount(idx[ok], minlength=len(grid.keys))
    return s / np.maximum(c, 1)


def texel_deficit(law, theta, texel_m: float, texel_lateral_m: float | None = None, n_offsets: int = 8,
                  n_points: int = 16) -> float:
    """How far the hottest texel's mean temperature [K] lies below the point peak of the spot law ``law``
    (:mod:`~mitsuba_ir.analysis.inversion.spots`) with parameters ``theta``, for texels of ``texel_m`` along and
    ``texel_lateral_m`` (default the same) across the axis [m] placed at random relative to the spot's centre.

    The expectation over the centre's position in a texel (``n_offsets`` x ``n_offsets`` offsets, each texel's mean
    by an ``n_points`` x ``n_points`` midpoint rule) of peak - max over the 3 x 3 texels about the centre. A bound on
    the inverse method's resolution error: its texels are uniform, so the data read the radiance-equivalent
    temperature of each texel, which (Planck's law being convex in T) is at least the texel's mean temperature.

    Parameters
    ----------
    law : SpotLaw
        The spot law.
    theta : ndarray
        Its parameters [SI: K, m, 1 per parameter].
    texel_m : float
        Texel side along the axis [m].
    texel_lateral_m : float, optional
        Across [m].
    n_offsets : int
        Grid offsets tried [1].
    n_points : int
        Points per texel and axis [1].

    Returns
    -------
    float
        [K].
    """
    hz = float(texel_m)
    hl = hz if texel_lateral_m is None else float(texel_lateral_m)
    if not (math.isfinite(hz) and hz > 0 and math.isfinite(hl) and hl > 0):
        raise ValueError(f"texel sizes must be finite and > 0 m, got {texel_m}, {texel_lateral_m}")
    th = np.asarray(theta, float)
    sub = (np.arange(n_points) + 0.5) / n_points - 0.5  # midpoints of one texel, in texel units
    off = (np.arange(n_offsets) + 0.5) / n_offsets - 0.5  # the centre's offset from the middle texel's centre
    k = np.arange(-1, 2)
    # points (offset_z, offset_l, texel_z, texel_l, point_z, point_l) relative to the spot's centre [m]
    dz = (k[None, :, None] + sub[None, None, :] - off[:, None, None]) * hz  # (offsets, texels, points)
    dl = (k[None, :, None] + sub[None, None, :] - off[:, None, None]) * hl
    w = law.weight(dz[:, None, :, None, :, None], dl[None, :, None, :, None, :], th)
    best = w.mean(axis=(4, 5)).max(axis=(2, 3))  # (offsets z, offsets l): the hottest texel's mean weight
    return float((th[0] - th[1]) * np.mean(1.0 - best))
