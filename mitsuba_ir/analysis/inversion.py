"""Hot-spot temperature retrieval with the optics in the forward model: estimators that work where the
thesis' per-pixel least squares fails (section 4.3).

The data are the two camera frames (MWIR InSb, LWIR HgCdTe) of one scene; the model of FPA pixel q in band b is
(:mod:`mitsuba_ir.analysis.forward`: the render's own geometry and the camera's own linear chain)::

    S_b,q(T, eps) = S_bg + O_b[ alpha (L_path,t - L_path,s) ]                     known atmosphere (case 3)
                  + (eps / eps0) O_b[ <eps'_k (tau B)_k(T(x_s))>_s ]              emission of the target
                  + ((1 - eps) / (1 - eps0)) O_b[ L_refl ]                        reflected environment

O_b the camera operator (blur, QE, FPA sum), eps' the scene's directional emissivity (eps0 its hemispherical
value at the scene's nominal material) scaled by eps / eps0, L_refl the render's reflection layers (the
environment and the lobe shape are known, the reflectance 1 - eps is not).  The misfit is noise-weighted: the
variance of pixel q is the camera's seven-term noise model at the measured signal (no truth used).

Estimators
----------
* :func:`fit_parametric` -- the scene's Gaussian hot spot, T = T_body + (T_peak - T_body) exp(-r^2 / 2 sigma^2),
  with free peak, body temperature, width, centre (along the axis and across it on the surface) and eps:
  six parameters by trust-region least squares (scipy); the covariance from the Jacobian (Fisher information).
* :func:`fit_inverse` -- a non-parametric temperature field: piecewise-constant texels in (axial position,
  azimuth) around the spot plus one temperature for the rest of the body, and eps; T = exp(u) keeps temperatures
  positive; a first-difference smoothness prior; Gauss-Newton with Levenberg damping on the exact Jacobian
  (a precomputed linear map texel -> FPA pixel per bin: the fixed-geometry alternative to AD).
* :func:`cramer_rao` -- the bound on the peak temperature from the Fisher information at the truth.

Units: K, m, s; signals in electrons.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from mitsuba_ir.analysis.forward import CameraOperator, TargetGeometry, crop_of, window_slices
from mitsuba_ir.config.scenario import BAND_DETECTOR
from mitsuba_ir.physics.hotspot import hotspot_temperature, hotspot_weight

PARAMS = ("peak_temperature_k", "body_temperature_k", "sigma_m", "center_axial_m", "center_lateral_m", "emissivity")


def refl_factor(eps: float, eps0: float) -> float:
    """Reflectance relative to the scene's: (1 - eps) / (1 - eps0); 0 for a black scene material (no lobe)."""
    return (1.0 - eps) / (1.0 - eps0) if eps0 < 1.0 else 0.0


@dataclass
class BandData:
    """One band's measured window and its model pieces (see the module docstring)."""

    band: str
    image: object
    geometry: TargetGeometry
    op: CameraOperator
    data: np.ndarray  # measured electrons (frame - mean dark charge), window
    var: np.ndarray  # noise variance [e-^2], window
    mask: np.ndarray  # pixels used (not saturated)
    s_const: np.ndarray  # background + path-radiance excess [e-], window
    s_refl: np.ndarray  # reflected environment at the scene's reflectance [e-], window
    signal_true: np.ndarray  # the camera's noise-free signal (for diagnostics and the CRB), window
    tau_scale: float = 1.0  # the estimator's assumed tau_atm / the true one (sensitivity studies)

    def model(self, t_hits, eps: float, eps0: float) -> np.ndarray:
        """Electrons in the window for per-hit temperatures [K] and emissivity eps."""
        e = self.op(self.geometry.emission(t_hits))
        return self.s_const + self.tau_scale * ((eps / eps0) * e + refl_factor(eps, eps0) * self.s_refl)


@dataclass
class TwoBandProblem:
    bands: list
    eps0: float
    integration_time_s: float
    seed: int
    noisy: bool
    meta: dict = field(default_factory=dict)

    @classmethod
    def from_images(cls, mwir_image, lwir_image, integration_time_s: float = 1.25e-4, seed: int = 0,
                    noisy: bool = True, scenario=None, n_sub: int = 2, margin: int = 8, defines=None,
                    frames=None, tau_scale: float = 1.0, path_scale: float = 1.0,
                    scene_xmls=None) -> TwoBandProblem:
        # size: the fields of a two-band problem, each a documented choice of the retrieval (RetrievalOptions passes
        #       them)
        """Simulate the two cameras on the renders (seeded noisy frames, as ``mitsuba-ir retrieve``; or the
        noise-free signal; or given ``frames`` (MWIR, LWIR) in electrons on the full FPA) and set up the model.
        ``tau_scale``, ``path_scale``: the estimator's atmosphere wrong by these factors (the observer-to-target
        transmission multiplies the target's terms; the path radiance over the target), for sensitivity studies.
        ``scene_xmls``: (MWIR, LWIR) scene files of the renders (default: the shipped scenes their headers name)."""
        from mitsuba_ir.camera.noise import noise_terms
        from mitsuba_ir.camera.pipeline import run_camera
        from mitsuba_ir.config.scenario import DEFAULT

        sc = scenario or DEFAULT
        out = []
        for i, (img, det) in enumerate(((mwir_image, BAND_DETECTOR["mwir"]), (lwir_image, BAND_DETECTOR["lwir"]))):
            cam = run_camera(img, det, integration_time_s, seed=seed + i, scenario=sc)
            g = TargetGeometry.from_image(img, scene_xml=scene_xmls[i] if scene_xmls else None, n_sub=n_sub,
                                          defines=defines)
            op = CameraOperator(img, det, integration_time_s, sc, margin=margin)
            rs, cs = window_slices(op)
            dark = float(cam.meta["dark_current_e_s"]) * integration_time_s
            raw = (np.asarray(frames[i], float) if frames is not None else (cam.frame if noisy else cam.signal_e + dark))
            d = raw[rs, cs] - dark
            var = noise_terms(np.maximum(d, 0.0), integration_time_s, op.det, sc)["total"] ** 2
            mask = np.isfinite(d) & ~cam.saturated[rs, cs]
            cov = g.coverage()
            lp_t = np.asarray(img.header.path_radiance_target, float)
            s_const = op.s_bg + op(cov[None] * (path_scale * lp_t - op.bg)[:, None, None])
            refl = crop_of(img, img.layers["diffuse"]).astype(float) + crop_of(img, img.layers["specular"])
            out.append(BandData(img.header.band or det, img, g, op, d, var, mask, s_const,
                                op(refl), cam.signal_e[rs, cs], float(tau_scale)))
        g0 = out[0].geometry
        eps0 = float(np.median(g0.eps))
        if not 0.0 < eps0 <= 1.0:
            raise ValueError(f"the scene's emissivity {eps0} must lie in (0, 1]")
        if g0.spot_center is None:
            raise ValueError("the scene's temperature texture is not a gaussian_hotspot: no spot frame to fit in")
        return cls(out, eps0, float(integration_time_s), int(seed), bool(noisy or frames is not None),
                   {"n_sub": n_sub, "margin": margin})

    def redraw(self, seed: int, scenario=None) -> TwoBandProblem:
        """The same problem with new seeded noisy frames (geometry and operators reused)."""
        import copy

        from mitsuba_ir.camera.noise import noise_terms
        from mitsuba_ir.camera.pipeline import run_camera
        from mitsuba_ir.config.scenario import DEFAULT

        sc = scenario or DEFAULT
        new = copy.copy(self)
        new.bands = []
        for i, (b, det) in enumerate(zip(self.bands, (BAND_DETECTOR["mwir"], BAND_DETECTOR["lwir"]))):
            cam = run_camera(b.image, det, self.integration_time_s, seed=seed + i, scenario=sc)
            rs, cs = window_slices(b.op)
            d = cam.frame[rs, cs] - float(cam.meta["dark_current_e_s"]) * self.integration_time_s
            var = noise_terms(np.maximum(d, 0.0), self.integration_time_s, b.op.det, sc)["total"] ** 2
            nb = copy.copy(b)
            nb.data, nb.var, nb.mask = d, var, np.isfinite(d) & ~cam.saturated[rs, cs]
            new.bands.append(nb)
        new.seed, new.noisy = int(seed), True
        return new

    # -- spot frame
    def spot_frame(self):
        g = self.bands[0].geometry
        n = g.spot_normal
        ax = g.axis - (g.axis @ n) * n
        ax /= np.linalg.norm(ax)
        lat = np.cross(n, ax)
        return g.spot_center, n, ax, lat

    def hotspot_temperature(self, g: TargetGeometry, theta) -> np.ndarray:
        """Per-hit temperature [K] of the Gaussian hot spot with parameters ``theta`` (see PARAMS); the same law
        as the ``gaussian_hotspot`` texture (one-sided: points whose normal faces the spot normal)."""
        tp, tb, sg, dz, dl = (float(v) for v in theta[:5])
        c, n, ax, lat = self.spot_frame()
        d = g.p - (c + dz * ax + dl * lat)
        along = d @ n
        r2 = np.maximum(np.einsum("ij,ij->i", d, d) - along * along, 0.0)
        w = hotspot_weight(r2, sg) * ((g.n @ n) > 0)
        return tb + (tp - tb) * w

    def residuals(self, theta) -> np.ndarray:
        """Noise-whitened residuals (model - data) / sigma over both bands' used pixels."""
        r = []
        for b in self.bands:
            m = b.model(self.hotspot_temperature(b.geometry, theta), float(theta[5]), self.eps0)
            r.append(((m - b.data) / np.sqrt(b.var))[b.mask])
        return np.concatenate(r)

    def initial_guess(self) -> np.ndarray:
        """Data-driven start: eps and the body temperature from a uniform-body fit (this model) to the pixels far
        from the brightest one (where the spot does not reach), the centre at the surface point the brightest MWIR pixel
        sees, the peak from that pixel's apparent temperature, sigma = 0.3 m.  (The thesis' two-band fit there
        is biased by the reflected sky it leaves out: eps 0.28 for 0.5 on the default scene.)"""
        from mitsuba_ir.analysis.retrieval import BandModel

        b1, b2 = self.bands
        models = [BandModel.from_image(b.image, b.op.det, self.integration_time_s) for b in self.bands]
        d1 = np.where(b1.mask, b1.data, -np.inf)
        q = np.unravel_index(int(np.argmax(d1)), d1.shape)
        # body: the covered FPA pixels farthest from the brightest, their signals averaged (uniform there, so
        # the blur does not matter), then the thesis' two-band fit once
        cov = _fpa_coverage(b1)
        rr, cc = np.nonzero((cov > 0.99) & b1.mask & b2.mask)
        far = np.argsort(-np.hypot(rr - q[0], cc - q[1]))[:max(20, len(rr) // 4)]
        from scipy.optimize import least_squares

        sel = np.zeros(b1.data.shape, bool)
        sel[rr[far], cc[far]] = True

        def res(p):  # a uniform body (T, eps) with this module's full model, on those pixels only
            out = []
            for b in self.bands:
                m = b.model(np.full(len(b.geometry.pixel), p[0]), p[1], self.eps0)
                out.append(((m - b.data) / np.sqrt(b.var))[sel])
            return np.concatenate(out)

        sol = least_squares(res, [300.0, 0.5], bounds=([60.0, 0.01], [3000.0, 1.0]), x_scale=[10.0, 0.05])
        tb, eps = float(sol.x[0]), float(sol.x[1])
        # centre: mean hit position under the brightest pixel
        g = b1.geometry
        os_, sh = b1.op.os, b1.op.shift
        r0, _, c0, _ = b1.op.window
        x0, y0, w, h = g.crop
        prow, pcol = g.pixel // w + y0, g.pixel % w + x0
        sel = ((prow - sh) // os_ == q[0] + r0) & ((pcol - sh) // os_ == q[1] + c0)
        c, n, ax, lat = self.spot_frame()
        p = g.p[sel].mean(axis=0) if np.any(sel) else c
        dz, dl = float((p - c) @ ax), float((p - c) @ lat)
        s = b1.data[q] - b1.s_const[q]
        tp = _solve_temperature(lambda t: eps * float(models[0].emission(t, 3)) / 1.0, s)
        tp = max(tp if np.isfinite(tp) else 2 * tb, tb + 50.0)
        return np.array([tp, tb, 0.3, dz, dl, eps])


def _solve_temperature(f, target):
    from scipy.optimize import brentq

    lo, hi = 50.0, 5000.0
    if not (f(lo) < target < f(hi)):
        return float("nan")
    return float(brentq(lambda t: f(t) - target, lo, hi))


def _fpa_coverage(b: BandData) -> np.ndarray:
    """Coverage of each window FPA pixel by the target (from the traced hits), window-shaped."""
    from mitsuba_ir.camera.pipeline import fpa_sum

    g, op = b.geometry, b.op
    x0, y0, w, h = g.crop
    H, W = b.image.radiance.shape[1:]
    full = np.zeros((H, W))
    full[y0:y0 + h, x0:x0 + w] = g.coverage()
    r0, r1, c0, c1 = op.window
    return fpa_sum(full, op.os, "det_center" if op.shift else "edge_center")[r0:r1, c0:c1] / op.os**2


# --------------------------------------------------------------------------- parametric
BOUNDS = ([60.0, 60.0, 0.02, -2.0, -1.0, 0.01], [5000.0, 3000.0, 2.0, 2.0, 1.0, 1.0])


def fit_parametric(problem: TwoBandProblem, x0=None, progress=None) -> dict:
    """Least-squares fit of the six hot-spot parameters (PARAMS) to both bands' frames.

    Returns {"theta": dict, "sigma": dict (1-sigma from the Fisher information at the optimum), "cov": (6, 6),
    "chi2", "dof", "nfev", "seconds", "x0"}."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    x0 = problem.initial_guess() if x0 is None else np.asarray(x0, float)
    x0 = np.clip(x0, np.asarray(BOUNDS[0]) + 1e-9, np.asarray(BOUNDS[1]) - 1e-9)
    n = [0]

    def fun(x):
        n[0] += 1
        if progress is not None:
            progress(n[0])
        return problem.residuals(x)

    sol = least_squares(fun, x0, bounds=BOUNDS, x_scale=[50.0, 5.0, 0.02, 0.02, 0.02, 0.01], method="trf",
                        xtol=1e-10, ftol=1e-12, gtol=1e-10, diff_step=1e-6, max_nfev=400)
    J = sol.jac
    cov = np.linalg.pinv(J.T @ J)
    chi2 = float(np.sum(sol.fun**2))
    dof = int(len(sol.fun) - len(x0))
    return {"theta": dict(zip(PARAMS, map(float, sol.x))), "sigma": dict(zip(PARAMS, map(float, np.sqrt(np.diag(cov))))),
            "cov": cov, "chi2": chi2, "dof": dof, "nfev": int(n[0]), "seconds": time.perf_counter() - t0,
            "x0": dict(zip(PARAMS, map(float, x0))), "success": bool(sol.success), "x": sol.x}


def fisher_information(problem: TwoBandProblem, theta) -> np.ndarray:
    """(6, 6) J^T J of the whitened residuals at ``theta`` (central differences); its inverse bounds the
    covariance of any unbiased estimator (Cramer-Rao) when ``theta`` is the truth and the variances the truth's."""
    x = np.asarray(theta, float)
    steps = np.array([0.05, 0.05, 1e-4, 1e-4, 1e-4, 1e-5])
    cols = []
    for i, h in enumerate(steps):
        e = np.zeros_like(x)
        e[i] = h
        cols.append((problem.residuals(x + e) - problem.residuals(x - e)) / (2 * h))
    J = np.stack(cols, axis=1)
    return J.T @ J


def truth_theta(problem: TwoBandProblem) -> np.ndarray:
    """The scene's own hot spot (its ``gaussian_hotspot`` values) in PARAMS order, centre offsets 0, eps0."""
    t = problem.bands[0].geometry.spot_truth
    if t is None:
        raise ValueError("the scene's temperature texture is not a gaussian_hotspot: no truth to compare with")
    return np.array([t["peak_temperature_k"], t["body_temperature_k"], t["sigma_m"], 0.0, 0.0, problem.eps0])


def cramer_rao(problem: TwoBandProblem, theta_true, scenario=None) -> dict:
    """1-sigma Cramer-Rao bounds of the six parameters at the truth, with the noise variances of the
    noise-free signal (the bound for the parametric model; a lower bound for any unbiased estimator that knows
    the spot is Gaussian)."""
    from mitsuba_ir.camera.noise import noise_terms
    from mitsuba_ir.config.scenario import DEFAULT

    sc = scenario or DEFAULT
    saved = [(b.var, b.data) for b in problem.bands]
    try:
        for b in problem.bands:
            b.var = noise_terms(b.signal_true, problem.integration_time_s, b.op.det, sc)["total"] ** 2
            b.data = b.signal_true
        F = fisher_information(problem, theta_true)
    finally:
        for b, (v, d) in zip(problem.bands, saved):
            b.var, b.data = v, d
    cov = np.linalg.inv(F)
    return dict(zip(PARAMS, map(float, np.sqrt(np.diag(cov)))))


# --------------------------------------------------------------------------- non-parametric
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


def texel_grid(problem: TwoBandProblem, texel_m: float | None = None, z_range=(-1.5, 3.5)) -> TexelGrid:
    """Texels of ``texel_m`` (default: one FPA pixel's footprint on the target) over ``z_range`` [m] and the
    azimuths the camera sees."""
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
    keys = np.unique(np.stack([iz[inr], ip[inr]], axis=1), axis=0)
    return TexelGrid(float(texel_m), float(dphi), r, tuple(z_range), z_range[0] + (keys[:, 0] + 0.5) * texel_m,
                     keys[:, 1] * dphi, keys)


def _texel_index(problem, grid: TexelGrid, g: TargetGeometry) -> np.ndarray:
    z, phi = _hit_coords(problem, g)
    iz = np.floor((z - grid.z_range[0]) / grid.dz).astype(int)
    ip = np.floor(phi / grid.dphi + 0.5).astype(int)
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    inr = (z >= grid.z_range[0]) & (z < grid.z_range[1])
    return np.array([lut.get((a_, b_), -1) if m else -1 for a_, b_, m in zip(iz, ip, inr)], int)


def texel_operator(problem: TwoBandProblem, grid: TexelGrid, chunk: int = 2048):
    """Per band: (G (K, n_window, n_texel), rest (K, n_window)) electrons per unit (tau B)_k in each texel, resp.
    in the rest of the body, at the scene's emissivity -- the exact linear map of the forward model for
    piecewise-constant temperatures (gathered from the camera operator's kernel)."""
    import scipy.sparse as sp

    out = []
    for b in problem.bands:
        g, op = b.geometry, b.op
        idx = _texel_index(problem, grid, g)
        x0, y0, w, h = g.crop
        K = g.eps.shape[0]
        S = g.samples_per_pixel
        npx = h * w
        rest = op.per_bin(g.pixel_mean(g.eps * (idx < 0)[None, :])).reshape(K, -1)
        inr = idx >= 0
        pix_used = np.unique(g.pixel[inr])
        pos = np.full(npx, -1)
        pos[pix_used] = np.arange(len(pix_used))
        G = np.zeros((K, int(np.prod(op.shape)), len(grid.keys)))
        for k in range(K):
            A = sp.csr_matrix((g.eps[k, inr] / S, (pos[g.pixel[inr]], idx[inr])), shape=(len(pix_used), len(grid.keys)))
            for s0 in range(0, len(pix_used), chunk):
                px = pix_used[s0:s0 + chunk]
                P = op.point_matrix(k, px // w, px % w)  # (n_window, chunk)
                G[k] += (A[s0:s0 + chunk].T @ P.T).T
        out.append((G, rest, idx))
    return out


def fit_inverse(problem: TwoBandProblem, texel_m: float | None = None, z_range=(-1.5, 3.5),
                smoothness_k: float = 40.0, max_iter: int = 40, progress=None, grid: TexelGrid | None = None,
                ops=None, start=None, jacobian: bool = False) -> dict:
    # size: one Gauss-Newton loop with its prior and diagnostics; the parameters are the inverse method's own options
    """Non-parametric retrieval: texel temperatures T = exp(u), the rest of the body's temperature and eps, by
    damped Gauss-Newton on the noise-weighted misfit plus a prior (T_i - T_j) / smoothness_k ~ N(0, 1) over
    neighbouring texels (axial and azimuthal).

    Returns {"grid", "t_texel_k", "sigma_texel_k" (posterior 1-sigma), "t_rest_k", "emissivity", "chi2",
    "iterations", "seconds", "peak_texel", "peak_temperature_k", "peak_sigma_k"}."""
    import scipy.linalg as sla

    t0 = time.perf_counter()
    if not (math.isfinite(smoothness_k) and smoothness_k > 0):
        raise ValueError(f"smoothness must be finite and > 0 K, got {smoothness_k}")
    grid = grid or texel_grid(problem, texel_m, z_range)
    ops = ops or texel_operator(problem, grid)
    n = len(grid.keys)
    x0 = problem.initial_guess()
    if start is None:
        u = np.log(texel_start(problem, grid, x0[1], x0[5]))
        u_rest, eps = math.log(max(x0[1], 100.0)), float(x0[5])
    else:
        u, u_rest, eps = np.log(np.asarray(start[0], float)), math.log(float(start[1])), float(start[2])
    # neighbour pairs
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    pairs = [(i, lut[(a + da, b + db)]) for i, (a, b) in enumerate(grid.keys) for da, db in ((1, 0), (0, 1))
             if (a + da, b + db) in lut]
    pi, pj = (np.array(v, int) for v in zip(*pairs)) if pairs else (np.zeros(0, int), np.zeros(0, int))
    planck = [b.geometry.planck for b in problem.bands]
    eps0 = problem.eps0
    ws = [1.0 / np.sqrt(b.var[b.mask]) for b in problem.bands]

    def evaluate(u, u_rest, eps, jac=False):
        T, Tr = np.exp(u), math.exp(u_rest)
        res, cols = [], []
        for bi, (b, (G, rest, _)) in enumerate(zip(problem.bands, ops)):
            B, dB = planck[bi](T, derivative=True)  # (K, n)
            Br, dBr = planck[bi](np.array([Tr]), derivative=True)
            em = np.einsum("kqn,kn->q", G, B) + rest.T @ Br[:, 0]
            ts = b.tau_scale
            m = b.s_const.ravel() + ts * ((eps / eps0) * em + refl_factor(eps, eps0) * b.s_refl.ravel())
            msk = b.mask.ravel()
            res.append((m - b.data.ravel())[msk] * ws[bi])
            if jac:
                Ju = ts * (eps / eps0) * np.einsum("kqn,kn->qn", G, dB * T[None, :])
                Jr = ts * (eps / eps0) * (rest.T @ (dBr[:, 0] * Tr))
                Je = ts * (em / eps0 - (b.s_refl.ravel() / (1 - eps0) if eps0 < 1.0 else 0.0))
                cols.append(np.column_stack([Ju, Jr, Je])[msk] * ws[bi][:, None])
        pr = (T[pi] - T[pj]) / smoothness_k
        r = np.concatenate(res + [pr])
        if not jac:
            return r
        Jp = np.zeros((len(pi), n + 2))
        Jp[np.arange(len(pi)), pi] = T[pi] / smoothness_k
        Jp[np.arange(len(pi)), pj] = -T[pj] / smoothness_k
        return r, np.vstack(cols + [Jp])

    lam = 1e-3
    r, J = evaluate(u, u_rest, eps, True)
    cost = float(r @ r)
    it = 0
    c_new = cost
    for it in range(1, max_iter + 1):
        H = J.T @ J
        gvec = J.T @ r
        while True:
            Hd = H + lam * np.diag(np.diag(H) + 1e-12)
            step = -sla.solve(Hd, gvec, assume_a="pos")
            step[:n + 1] = np.clip(step[:n + 1], -0.5, 0.5)  # at most a factor e^0.5 per iteration in T
            nu, nr, ne = u + step[:n], u_rest + step[n], float(np.clip(eps + step[n + 1], 0.01, 1.0))
            r_new = evaluate(nu, nr, ne)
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
        r, J = evaluate(u, u_rest, eps, True)
        cost = c_new
        if rel < 1e-7:
            break
    H = J.T @ J
    cov = np.linalg.inv(H)
    T = np.exp(u)
    sig_T = T * np.sqrt(np.clip(np.diag(cov)[:n], 0, None))
    ip = int(np.argmax(T))
    nd = sum(int(b.mask.sum()) for b in problem.bands)
    return {"grid": grid, "t_texel_k": T, "sigma_texel_k": sig_T, "t_rest_k": math.exp(u_rest), "emissivity": eps,
            "sigma_emissivity": float(math.sqrt(max(cov[n + 1, n + 1], 0.0))),
            "chi2": cost, "chi2_data": float(np.sum(r[:nd] ** 2)), "n_data": nd, "iterations": it,
            "seconds": time.perf_counter() - t0, "peak_texel": ip, "peak_temperature_k": float(T[ip]),
            "peak_sigma_k": float(sig_T[ip]), "smoothness_k": smoothness_k,
            **({"residuals": r, "jacobian": J} if jacobian else {})}


def apparent_field(problem: TwoBandProblem, eps: float, band: int = 0, t_grid=None) -> np.ndarray:
    """Window-shaped apparent temperature [K]: per FPA pixel, the uniform body temperature (this model, emissivity
    ``eps``) that reproduces the measured signal -- coverage, atmosphere and reflection accounted for, the spot's
    blur not (a start for :func:`fit_inverse`)."""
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
    each texel's hits fall in most, floored at ``t_body``."""
    b = problem.bands[0]
    g, op = b.geometry, b.op
    app = apparent_field(problem, eps)
    idx = _texel_index(problem, grid, g)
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
    """Mean true temperature over each texel's hits (the piecewise-constant field's target value)."""
    g = problem.bands[0].geometry
    idx = _texel_index(problem, grid, g)
    t = problem.hotspot_temperature(g, theta)
    ok = idx >= 0
    s = np.bincount(idx[ok], weights=t[ok], minlength=len(grid.keys))
    c = np.bincount(idx[ok], minlength=len(grid.keys))
    return s / np.maximum(c, 1)


# --------------------------------------------------------------------------- gradients by Mitsuba's AD
AD_PARAMS = ("peak_temperature", "body_temperature", "sigma")


def ad_misfit(problem: TwoBandProblem, values: dict | None = None, spp: int = 16, seed: int = 0,
              grad: bool = True) -> tuple:
    # size: one differentiable graph from the scene parameters through render and camera to the misfit
    """The whitened misfit sum_q r_q^2 of both bands with the target's emission *rendered by Mitsuba* (the
    render's own emission pass per bin on its crop, differentiable) through the camera operator
    (:meth:`CameraOperator.dr_apply`), and its gradient by Dr.Jit AD w.r.t. the scene's ``gaussian_hotspot``
    parameters (AD_PARAMS; kelvin, metres) -- the end-to-end chain temperature -> render -> camera -> misfit.
    ``values`` override the scene's parameters; eps stays the scene's.  Returns (misfit, {name: d misfit / d name}).
    Monte Carlo: seeded, so finite differences with the same seed see the same samples."""
    from mitsuba_ir.kernel.runtime import attach_scene, jit_backend
    from mitsuba_ir.kernel.runtime import mi as _mi
    from mitsuba_ir.kernel.sensors import make_sensor as _make_sensor
    from mitsuba_ir.kernel.sensors import sampler_spp
    from mitsuba_ir.kernel.sensors import sensor_transform as _sensor_transform
    from mitsuba_ir.physics.bins import Bins
    from mitsuba_ir.render.core import scene_atmosphere
    from mitsuba_ir.scene.builder import scene_info
    from mitsuba_ir.scene.shipped import HERE

    mi = _mi()
    dr, m = jit_backend()

    total, grads = 0.0, dict.fromkeys(AD_PARAMS, 0.0)
    for bi, b in enumerate(problem.bands):
        K, H, W = b.image.radiance.shape
        xml = HERE / str(b.image.header.scene)
        ov = b.image.header.defines_dict
        ov.setdefault("film_size", str(W))
        scene = mi.load_file(str(xml), parallel=False, **ov)
        attach_scene(scene)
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


# --------------------------------------------------------------------------- deconvolution baseline
def fpa_psf(b: BandData, center, temperature_k: float = 600.0) -> np.ndarray:
    """Window-shaped FPA-level point spread function of band ``b``: the camera's response to one FPA pixel
    (``center``, window indices) filled with a grey body of ``temperature_k`` [K] (its spectrum weights the bins),
    normalised to unit sum."""
    g, op = b.geometry, b.op
    x0, y0, w, h = g.crop
    r0, _, c0, _ = op.window
    ys = (center[0] + r0) * op.os + op.shift - y0
    xs = (center[1] + c0) * op.os + op.shift - x0
    src = np.zeros((op.K, h, w))
    if not (0 <= ys and ys + op.os <= h and 0 <= xs and xs + op.os <= w):
        raise ValueError("the PSF's source pixel lies outside the render crop")
    src[:, ys:ys + op.os, xs:xs + op.os] = g.planck(np.array([temperature_k]))[:, 0][:, None, None]
    psf = op(src)
    return psf / psf.sum()


def fit_deconvolve(problem: TwoBandProblem, nsr: float = 1e-2, case: int = 3) -> dict:
    """The cheap baseline: per-band Wiener deconvolution of the frames at FPA sampling (the FPA-level PSF from
    :func:`fpa_psf` at the brightest MWIR pixel; noise-to-signal ratio ``nsr``), then the thesis' two-band fit
    (eq. 4.4) per pixel.  Returns {"t_eff_k" (window), "eps" (window), "restored": [two windows]}."""
    from mitsuba_ir.analysis.retrieval import BandModel, fit_thesis

    t0 = time.perf_counter()
    if not (math.isfinite(nsr) and nsr > 0):
        raise ValueError(f"noise-to-signal ratio must be finite and > 0, got {nsr}")
    b1 = problem.bands[0]
    q = np.unravel_index(int(np.argmax(np.where(b1.mask, b1.data, -np.inf))), b1.data.shape)
    restored = []
    for b in problem.bands:
        psf = fpa_psf(b, q)
        shape = tuple(2 * n for n in psf.shape)
        k = np.zeros(shape)
        k[:psf.shape[0], :psf.shape[1]] = psf
        k = np.roll(k, (-int(q[0]), -int(q[1])), axis=(0, 1))  # the PSF's source at the origin
        y = np.zeros(shape)
        y[:psf.shape[0], :psf.shape[1]] = b.data - b.op.s_bg
        H = np.fft.rfft2(k)
        x = np.fft.irfft2(np.fft.rfft2(y) * np.conj(H) / (np.abs(H) ** 2 + nsr), s=shape)[:psf.shape[0], :psf.shape[1]]
        restored.append(x + b.op.s_bg)
    m1, m2 = (BandModel.from_image(b.image, b.op.det, problem.integration_time_s) for b in problem.bands)
    T, E = fit_thesis(np.maximum(restored[0], 1.0), np.maximum(restored[1], 1.0), m1, m2, case)
    return {"t_eff_k": T, "eps": E, "restored": restored, "nsr": nsr, "seconds": time.perf_counter() - t0}


# --------------------------------------------------------------------------- end to end
METHODS = ("parametric", "inverse", "deconvolve")


def profile_model(problem: TwoBandProblem, method: str, fit: dict, z_m) -> np.ndarray:
    """The retrieved temperature [K] on the surface line through the spot centre along the axis at ``z_m``."""
    z = np.asarray(z_m, float)
    if method == "parametric":
        th = fit["x"]
        r2 = (z - th[3]) ** 2 + th[4] ** 2
        return hotspot_temperature(r2, th[0], th[1], th[2])
    grid = fit["grid"]
    lut = {tuple(k): i for i, k in enumerate(grid.keys)}
    iz = np.floor((z - grid.z_range[0]) / grid.dz).astype(int)
    return np.array([fit["t_texel_k"][lut[(i, 0)]] if (i, 0) in lut else fit["t_rest_k"] for i in iz])


def hit_temperatures(problem: TwoBandProblem, method: str, fit: dict, band: int = 0):
    """Per-hit retrieved temperature [K] (and its 1-sigma for the inverse method, else None)."""
    g = problem.bands[band].geometry
    if method == "parametric":
        return problem.hotspot_temperature(g, fit["x"]), None
    if method == "deconvolve":  # each hit takes its FPA pixel's estimate
        op = problem.bands[band].op
        x0, y0, w, h = g.crop
        r = ((g.pixel // w + y0 - op.shift) // op.os) - op.window[0]
        c = ((g.pixel % w + x0 - op.shift) // op.os) - op.window[2]
        t = fit["t_eff_k"]
        ok = (r >= 0) & (r < t.shape[0]) & (c >= 0) & (c < t.shape[1])
        out = np.zeros(len(r))
        out[ok] = np.nan_to_num(t[r[ok], c[ok]], nan=0.0)
        return out, None
    idx = _texel_index(problem, fit["grid"], g)
    t = np.where(idx >= 0, fit["t_texel_k"][np.maximum(idx, 0)], fit["t_rest_k"])
    s = np.where(idx >= 0, fit["sigma_texel_k"][np.maximum(idx, 0)], 0.0)
    return t, s


@dataclass(frozen=True)
class RetrievalOptions:
    """How :func:`run` retrieves (besides the method and the integration time).

    ``seed``: of the simulated noisy frames; ``noisy``: False for the noise-free signal; ``frames``: measured frames
    (MWIR, LWIR) [e-] instead of simulated ones; ``smoothness_k``, ``texel_m``: the inverse method's prior [K] and
    texel size [m] (default: one FPA pixel's footprint); ``scenario``: default :data:`mitsuba_ir.config.scenario.DEFAULT`;
    ``tau_scale``, ``path_scale``: the atmosphere the estimators assume, relative to the render's
    (:meth:`TwoBandProblem.from_images`); ``crb``: also the Cramer-Rao bound at the truth; ``scene_xmls``: the
    renders' scene files where they are not the shipped ones."""

    seed: int = 0
    noisy: bool = True
    frames: object = None
    smoothness_k: float = 20.0
    texel_m: float | None = None
    scenario: object = None
    tau_scale: float = 1.0
    path_scale: float = 1.0
    crb: bool = True
    scene_xmls: object = None


_METHOD_TEXT = {"parametric": "parametric Gaussian hot spot (6 parameters), noise-weighted least squares "
                              "through the render's geometry and the camera's blur",
                "inverse": "non-parametric texel temperatures + eps, Gauss-Newton with a smoothness prior, "
                           "through the render's geometry and the camera's blur",
                "deconvolve": "per-band Wiener deconvolution at FPA sampling, then the thesis' two-band fit "
                              "(eq. 4.4) per pixel (a baseline)"}


def run(mwir_image, lwir_image, method: str = "parametric", integration_time_s: float = 1.25e-4,
        options: RetrievalOptions | None = None, progress=None, **option_values) -> dict:
    """Retrieve the hot spot from two rendered bands with ``method`` (METHODS) at ``integration_time_s`` [s]; the
    thesis' estimator on the same frames and pixels alongside (with the same assumed atmosphere).  ``options``: a
    :class:`RetrievalOptions`, or its fields as keywords (``seed=3, noisy=False``).  Returns {"problem", "fit",
    "z_m", "rows", "cols", "truth_k", "t_k", "thesis_t_eff_k", "summary"}."""
    from mitsuba_ir.analysis.retrieval import axis_profile

    if options is not None and option_values:
        raise TypeError("run: give options= or option keywords, not both")
    o = options if options is not None else RetrievalOptions(**option_values)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    P = TwoBandProblem.from_images(mwir_image, lwir_image, integration_time_s, o.seed, o.noisy, o.scenario,
                                   frames=o.frames, tau_scale=o.tau_scale, path_scale=o.path_scale,
                                   scene_xmls=o.scene_xmls)
    prof = axis_profile(mwir_image, scenario=o.scenario)
    if method == "parametric":
        fit = fit_parametric(P, progress=progress)
        peak, peak_sig = fit["theta"]["peak_temperature_k"], fit["sigma"]["peak_temperature_k"]
        eps, eps_sig = fit["theta"]["emissivity"], fit["sigma"]["emissivity"]
    elif method == "inverse":
        fit = fit_inverse(P, texel_m=o.texel_m, smoothness_k=o.smoothness_k, progress=progress)
        peak, peak_sig, eps, eps_sig = fit["peak_temperature_k"], fit["peak_sigma_k"], fit["emissivity"], \
            fit["sigma_emissivity"]
    if method == "deconvolve":
        fit = fit_deconvolve(P)
        t_model, e_ax = _on_axis(P, prof, fit["t_eff_k"]), _on_axis(P, prof, fit["eps"])
        i0 = int(np.nanargmax(t_model))
        peak, peak_sig, eps, eps_sig = float(t_model[i0]), float("nan"), float(e_ax[i0]), float("nan")
        fit["t_axis_k"] = t_model
    else:
        t_model = profile_model(P, method, fit, prof["z_m"])
    tt = truth = None
    if P.bands[0].geometry.spot_truth is not None:
        tt = truth_theta(P)
        truth = hotspot_temperature(np.asarray(prof["z_m"]) ** 2, tt[0], tt[1], tt[2])
    th = _thesis_on_axis(P, prof, integration_time_s, o)
    sm = {"method": _METHOD_TEXT[method], "method_name": method, "integration_time_s": integration_time_s,
          "noise": "given frames" if o.frames is not None else ("seeded noisy frames" if o.noisy else "none"),
          "seed": o.seed, "peak_temperature_k": float(peak),
          "peak_temperature_uncertainty_k": float(peak_sig) if math.isfinite(peak_sig) else None,
          "uncertainty_meaning": "1-sigma from the Fisher information (J^T J of the noise-whitened residuals) at the "
                                 "estimate" + ("" if method == "parametric" else ", posterior with the prior"),
          "emissivity": float(eps), "emissivity_uncertainty": float(eps_sig) if math.isfinite(eps_sig) else None,
          "thesis_peak_t_eff_k": float(np.nanmax(th)) if np.any(np.isfinite(th)) else None,
          "seconds": float(fit["seconds"])}
    sm.update(_method_summary(method, fit, o))
    if truth is not None:
        sm.update(_truth_summary(P, tt, truth, peak, t_model, th, o))
    return {"problem": P, "fit": fit, "method": method, "truth_theta": tt, "z_m": prof["z_m"], "rows": prof["rows"],
            "cols": prof["cols"], "truth_k": truth, "t_k": t_model, "thesis_t_eff_k": th, "summary": sm}


def _on_axis(P, prof, field: np.ndarray) -> np.ndarray:
    """A map over the first band's FPA window read at the axis profile's pixels (NaN outside the window)."""
    rr, cc = prof["rows"] - P.bands[0].op.window[0], prof["cols"] - P.bands[0].op.window[2]
    ok = (rr >= 0) & (rr < field.shape[0]) & (cc >= 0) & (cc < field.shape[1])
    out = np.full(len(rr), np.nan)
    out[ok] = field[rr[ok], cc[ok]]
    return out


def _thesis_on_axis(P, prof, integration_time_s: float, o: RetrievalOptions) -> np.ndarray:
    """The thesis' two-band estimator (case 3, with the same assumed atmosphere) on the problem's frames at the
    axis profile's pixels [K] (NaN outside the window)."""
    import dataclasses

    from mitsuba_ir.analysis.retrieval import BandModel, fit_thesis

    b1, b2 = P.bands
    r = prof["rows"] - b1.op.window[0]
    c = prof["cols"] - b1.op.window[2]
    inside = (r >= 0) & (r < b1.data.shape[0]) & (c >= 0) & (c < b1.data.shape[1])
    m1, m2 = (BandModel.from_image(b.image, b.op.det, integration_time_s, o.scenario) for b in (b1, b2))
    m1, m2 = (dataclasses.replace(m, tau_atm=m.tau_atm * o.tau_scale, path=m.path * o.path_scale) for m in (m1, m2))
    th = np.full(len(r), np.nan)
    if np.any(inside):
        th[inside] = fit_thesis(np.maximum(b1.data[r[inside], c[inside]], 1.0),
                                np.maximum(b2.data[r[inside], c[inside]], 1.0), m1, m2, 3)[0]
    return th


def _method_summary(method: str, fit: dict, o: RetrievalOptions) -> dict:
    if method == "parametric":
        return {"parameters": fit["theta"], "parameter_uncertainties": fit["sigma"],
                "chi2_per_dof": fit["chi2"] / max(fit["dof"], 1)}
    if method == "deconvolve":
        return {"noise_to_signal": fit["nsr"], "uncertainty_meaning": "none (a baseline)"}
    return {"texel_m": fit["grid"].dz, "texels": int(len(fit["grid"].keys)), "smoothness_k": o.smoothness_k,
            "rest_of_body_temperature_k": fit["t_rest_k"], "iterations": fit["iterations"],
            "chi2_data_per_pixel": fit["chi2_data"] / max(fit["n_data"], 1)}


def _truth_summary(P, tt, truth, peak, t_model, th, o: RetrievalOptions) -> dict:
    """Errors against the scene's true hot spot, and the Cramer-Rao bound of the true model (atmosphere known)."""
    sm = {"true_peak_temperature_k": float(tt[0]), "peak_error_k": float(peak - tt[0]),
          "rms_error_along_axis_k": float(np.sqrt(np.nanmean((t_model - truth) ** 2))),
          "thesis_rms_error_along_axis_k": float(np.sqrt(np.nanmean((th - truth) ** 2)))}
    if o.crb and o.tau_scale == 1.0 and o.path_scale == 1.0:  # the bound of the true model
        bound = cramer_rao(P, tt, o.scenario)
        sm["crb_peak_temperature_k"] = bound["peak_temperature_k"]
        sm["peak_error_over_crb"] = abs(sm["peak_error_k"]) / bound["peak_temperature_k"]
        sm["crb_meaning"] = ("Cramer-Rao bound of the peak for the 6-parameter Gaussian model at the truth (noise of the "
                             "noise-free signal); any unbiased estimator that knows less has a larger bound")
    return sm


def write(res: dict, out_dir) -> list:
    # size: writes the retrieval's files (maps EXR, profile CSV, summary JSON, figure) in one place
    """maps.exr (T_K, sigma_T_K, emissivity, A on the MWIR render grid), profile.csv, summary.json, profile.png."""
    import csv
    import io
    import json
    from pathlib import Path

    import OpenEXR

    from mitsuba_ir.analysis.retrieval import save_profile_figure
    from mitsuba_ir.io.figures import subplots
    from mitsuba_ir.io.files import atomic_output, require_finite, write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    P, method, fit = res["problem"], res["method"], res["fit"]
    b = P.bands[0]
    g = b.geometry
    t, s = hit_temperatures(P, method, fit)
    cov = g.coverage()
    H, W = b.image.radiance.shape[1:]
    x0, y0, w, h = g.crop
    maps = {k: np.zeros((H, W), np.float32) for k in ("T_K", "sigma_T_K", "emissivity", "A")}
    with np.errstate(invalid="ignore", divide="ignore"):
        tm = np.where(cov > 0, g.pixel_mean(t) / np.maximum(cov, 1e-12), 0.0)
        sg = np.where(cov > 0, g.pixel_mean(s) / np.maximum(cov, 1e-12), 0.0) if s is not None else np.zeros_like(cov)
    maps["T_K"][y0:y0 + h, x0:x0 + w] = tm
    maps["sigma_T_K"][y0:y0 + h, x0:x0 + w] = sg
    eps = res["summary"]["emissivity"]
    maps["emissivity"][y0:y0 + h, x0:x0 + w] = np.where(cov > 0, eps, 0.0)
    maps["A"][y0:y0 + h, x0:x0 + w] = cov
    for k, v in maps.items():
        require_finite(f"maps.exr: channel {k}", v)
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
           "mitsubaIR.retrievalMethod": method, "mitsubaIR.units": "T_K, sigma_T_K: kelvin; emissivity, A: 1",
           "mitsubaIR.peakTemperature_K": float(res["summary"]["peak_temperature_k"]),
           "mitsubaIR.grid": "MWIR render grid (deconvolve: each render pixel carries its FPA pixel's estimate)"}
    with atomic_output(out / "maps.exr", ".exr") as tmp:
        OpenEXR.File(hdr, {k: np.ascontiguousarray(v) for k, v in maps.items()}).write(str(tmp))
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(["z_m", "row", "col", "truth_k", f"{method}_k", "thesis_t_eff_k"])
    for i in range(len(res["z_m"])):
        vals = [res["z_m"][i], res["rows"][i], res["cols"][i],
                res["truth_k"][i] if res["truth_k"] is not None else float("nan"), res["t_k"][i], res["thesis_t_eff_k"][i]]
        wr.writerow(["" if isinstance(v, float) and not math.isfinite(v) else v for v in vals])
    paths = [out / "maps.exr", write_text(out / "profile.csv", buf.getvalue()),
             write_text(out / "summary.json", json.dumps(res["summary"], indent=1) + "\n")]
    fig, ax = subplots(figsize=(7, 4.2))
    z = res["z_m"]
    zf = np.linspace(float(np.min(z)), float(np.max(z)), 800)
    tt = res.get("truth_theta")
    if tt is not None:
        ax.plot(zf, hotspot_temperature(zf**2, tt[0], tt[1], tt[2]), "k-", lw=3, alpha=0.35,
                label="truth (the scene's gaussian_hotspot)")
    sig = res["summary"]["peak_temperature_uncertainty_k"]
    lab = f"{method} (peak {res['summary']['peak_temperature_k']:.1f}" + (f" +- {sig:.1f} K)" if sig else " K)")
    if method == "deconvolve":
        ax.plot(z, res["t_k"], "s-", ms=3, lw=1, label=lab + ", per FPA pixel")
    else:
        ax.plot(zf, profile_model(P, method, fit, zf), "-", lw=1.2, label=lab)
    ax.plot(z, res["thesis_t_eff_k"], "o", ms=3, label="thesis two-band LSQ T_eff (eq. 4.4), same frames, per FPA pixel")
    ax.set_title(f"hot-spot retrieval, {res['summary']['integration_time_s'] * 1e3:g} ms frames")
    return paths + [save_profile_figure(fig, ax, out / "profile.png")]


__all__ = ["TwoBandProblem", "BandData", "fit_parametric", "fisher_information", "cramer_rao", "truth_theta",
           "PARAMS", "TexelGrid", "texel_grid", "texel_operator", "fit_inverse", "texel_truth", "run", "write", "METHODS"]
