"""The texel map of one band in spectral modes: the camera's per-bin kernels c_k h_k (:class:`CameraOperator`)
differ across a band's bins only by the PSF's slow change with wavelength, so the K per-bin texel maps
G_k (window pixel x texel) are, to the noise's precision, a few modes: G_k = sum_j U_kj Phi_j with U (K, p)
orthonormal (the kernels' own singular vectors) and Phi_j = sum_k U_kj G_k. The model's electrons for texel
temperatures T are sum_j Phi_j (U^T B(T))_j; the modes kept are the fewest whose truncation error on probe
temperature fields is at most ``tol_sigma`` of the noise in every window pixel (the data's variance plus the probe's
own shot noise, sigma^2 = var + S_probe in electrons; measured against the exact per-hit path, the render's own
forward model). Each mode is gathered once from its combined kernel over the used
crop pixels (one strided window per pixel phase, no index arithmetic per element), not K times.

A dense (K, q, n) map and its (K, K, n, n) Gram blocks were 17 GB on the default renders; the modes
are p arrays (q, n) float32 with p ~ 6-8 (0.4-0.5 GB for both bands).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.lib.stride_tricks import sliding_window_view

#: the modes' truncation error allowed on the probe fields, in units of each window pixel's noise sqrt(var + S) [1]
MODE_TOLERANCE_SIGMA = 1e-3
#: probe temperatures [K]: uniform fields, and random texel fields log-uniform over the range
PROBE_RANGE_K = (250.0, 2500.0)
_PROBE_REST_K = 300.0
_ROWS = 512  # window rows per block of the float64 products
#: the leading modes whose whitened Grams Phi_j^T W^2 Phi_l approximate J_u^T J_u in the iterations (the rest of the
#: modes' share of it, measured at the data-driven start: 4e-4 / 3e-5 of its Frobenius norm, MWIR / LWIR, on the
#: tests' reduced scene; 1.5e-2 with one mode)
GRAM_MODES = 2


@dataclass
class TexelOperator:
    """One band's linear map from texel (tau B)_k to window electrons, in spectral modes.

    Attributes
    ----------
    modes : tuple of p ndarray, shape (q, n), float32
        Phi_j: electrons per window pixel (row-major over the window) per unit mode coefficient
        [e- per (W m-2 sr-1 nm-1)].
    basis : ndarray, shape (K, p)
        U: orthonormal spectral vectors [1]; a texel's coefficients are U^T B(T).
    rest : ndarray, shape (K, q)
        Electrons per unit (tau B)_k of the rest of the body (exact, per bin) [e- per (W m-2 sr-1 nm-1)].
    index : ndarray of int, shape (Ns,)
        Each hit's texel (-1: the rest of the body).
    error_sigma : float
        The kept modes' largest truncation error on the probe fields over the noise, sqrt(var + S_probe) [1].
    """

    modes: np.ndarray
    basis: np.ndarray
    rest: np.ndarray
    index: np.ndarray
    error_sigma: float
    _grams: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_modes(self) -> int:
        """Modes kept [1]."""
        return len(self.modes)

    def _rows64(self):
        """(j, r0, r1, the float64 copy of mode j's rows r0:r1) over the row blocks and the modes, in one reused
        buffer (a fresh float64 array per block cost as much as the products: page faults of 8 MB each)."""
        q, n = self.modes[0].shape
        buf = np.empty((min(_ROWS, q), n))
        for r0 in range(0, q, _ROWS):
            r1 = min(r0 + _ROWS, q)
            x = buf[:r1 - r0]
            for j in range(self.n_modes):
                np.copyto(x, self.modes[j][r0:r1])
                yield j, r0, r1, x

    def coefficients(self, b_k) -> np.ndarray:
        """(p, n) mode coefficients U^T b of per-bin values.

        Parameters
        ----------
        b_k : ndarray, shape (K, n)
            Per-bin texel values [any unit].

        Returns
        -------
        ndarray, shape (p, n)
            [unit of b_k].
        """
        return self.basis.T @ np.asarray(b_k, float)

    def apply(self, b_k) -> np.ndarray:
        """(q,) electrons from per-bin texel values (the rest of the body not included).

        Parameters
        ----------
        b_k : ndarray, shape (K, n)
            Per-bin texel (tau B)_k [W m-2 sr-1 nm-1].

        Returns
        -------
        ndarray, shape (q,)
            [e-].
        """
        c = self.coefficients(b_k)
        out = np.zeros(self.modes[0].shape[0])
        for j, r0, r1, x in self._rows64():
            out[r0:r1] += x @ c[j]
        return out

    def transpose_apply(self, y) -> np.ndarray:
        """(p, n, m) Phi_j^T y for every mode j, in float64.

        Parameters
        ----------
        y : ndarray, shape (q, m)
            Per window pixel [any unit].

        Returns
        -------
        ndarray, shape (p, n, m)
            [e- per (W m-2 sr-1 nm-1) times the unit of y].
        """
        y = np.asarray(y, float)
        out = np.zeros((self.n_modes, self.modes[0].shape[1], y.shape[1]))
        for j, r0, r1, x in self._rows64():
            out[j] += x.T @ y[r0:r1]
        return out

    def grams(self, row_weight, n_modes: int = GRAM_MODES) -> dict:
        """{(j, l): Phi_j^T W^2 Phi_l (n, n) float32} for j <= l < ``n_modes`` (the leading modes), W = diag(row
        weights): J_u^T J_u of the whitened texel Jacobian is sum_jl diag(c_j) G_jl diag(c_l) with c = U^T a
        (:meth:`gram_hessian`). Kept on the operator for the same weights (one product of q n^2 per pair, once per
        retrieval instead of once per iteration).

        Parameters
        ----------
        row_weight : ndarray, shape (q,)
            Each window pixel's weight (the whitening) [1/e-].
        n_modes : int
            The leading modes [1].

        Returns
        -------
        dict
            [e-^2 per (W m-2 sr-1 nm-1)^2 times the weights' unit squared].
        """
        w = np.ascontiguousarray(row_weight, np.float32)
        p = min(int(n_modes), self.n_modes)
        key = (p, w.tobytes())
        if key not in self._grams:
            self._grams.clear()
            x = [self.modes[j] * w[:, None] for j in range(p)]
            self._grams[key] = {(j, k): x[j].T @ x[k] for j in range(p) for k in range(j, p)}
        return self._grams[key]

    def gram_hessian(self, a_k, row_weight, n_modes: int = GRAM_MODES) -> np.ndarray:
        """J_u^T J_u of the whitened texel Jacobian sum_k G_k diag(a_k) from the leading modes' Grams
        (:meth:`grams`): sum_jl diag(c_j) G_jl diag(c_l), c = U^T a; exact with every mode, the neglected modes'
        share (measured) otherwise.

        Parameters
        ----------
        a_k : ndarray, shape (K, n)
            Per-bin texel slopes [W m-2 sr-1 nm-1 per unit of the parameter].
        row_weight : ndarray, shape (q,)
            The whitening [1/e-].
        n_modes : int
            The leading modes [1].

        Returns
        -------
        ndarray, shape (n, n), float64
            [1 per unit of the parameter squared, for weights in 1/e-].
        """
        c = self.coefficients(a_k).astype(np.float32)
        h = np.zeros((c.shape[1], c.shape[1]), np.float32)
        for (j, k), g in self.grams(row_weight, n_modes).items():
            t = g * c[j][:, None]
            t *= c[k][None, :]
            h += t
            if j != k:
                h += t.T
        return h.astype(float)

    def apply_and_jacobian(self, b_k, a_k, row_weight=None) -> tuple:
        """:meth:`apply` of ``b_k`` and sum_k G_k diag(a_k), in one pass over the modes.

        Parameters
        ----------
        b_k : ndarray, shape (K, n)
            Per-bin texel (tau B)_k [W m-2 sr-1 nm-1].
        a_k : ndarray, shape (K, n)
            Per-bin texel slopes [W m-2 sr-1 nm-1 per unit of the parameter].
        row_weight : ndarray, shape (q,), optional
            Each window pixel's weight (the whitening) [1/e-].

        Returns
        -------
        em : ndarray, shape (q,)
            [e-].
        jac : ndarray, shape (q, n), float64
            [e- per unit of the parameter, times row_weight].
        """
        cb, ca = self.coefficients(b_k), self.coefficients(a_k)
        em = np.zeros(self.modes[0].shape[0])
        jac = np.zeros(self.modes[0].shape)
        for j, r0, r1, x in self._rows64():  # in row blocks: the float64 copies of the modes stay small
            em[r0:r1] += x @ cb[j]
            x *= ca[j][None, :]
            jac[r0:r1] += x
        if row_weight is not None:
            jac *= np.asarray(row_weight, float)[:, None]
        return em, jac


def spectral_basis(op) -> np.ndarray:
    """(K, K) orthonormal spectral vectors of a camera operator's per-bin kernels c_k h_k, by decreasing singular
    value (the eigenvectors of their K x K Gram).

    Parameters
    ----------
    op : CameraOperator
        The band's operator.

    Returns
    -------
    ndarray, shape (K, K)
        [1].
    """
    C = op.hbox.reshape(op.K, -1) * op.c[:, None]
    ev, U = np.linalg.eigh(C @ C.T)
    return U[:, np.argsort(ev)[::-1]]


class PixelPhases:
    """Crop pixels grouped by their phase (offset modulo the oversampling) in a camera operator's kernel, so that
    the window's columns of every pixel of a group are one strided window of one contiguous copy of the kernel
    (:meth:`CameraOperator.point_matrix`'s columns for any combined kernel, without index arithmetic per element).
    ``order``: the pixels' permutation that makes each group contiguous; ``groups``: (ry, rx, start, stop, sy, sx)
    per group, its kernel phase, its range in ``order`` and each pixel's window origin in the phase's kernel."""

    def __init__(self, op, rows, cols):
        r0, c0, os_ = op.window[0], op.window[2], op.os
        ty = op.shift - (op.crop[1] + np.asarray(rows)) - op._d0[0]  # kernel row of window row r: r * os + ty
        tx = op.shift - (op.crop[0] + np.asarray(cols)) - op._d0[1]
        phase = (ty % os_) * os_ + tx % os_
        self.order = np.argsort(phase, kind="stable")
        self.op = op
        self.groups = []
        start = 0
        for ph in range(os_ * os_):
            sel = self.order[start:start + int(np.sum(phase == ph))]
            if sel.size:
                ry, rx = divmod(ph, os_)
                self.groups.append((ry, rx, start, start + sel.size, r0 + (ty[sel] - ry) // os_,
                                    c0 + (tx[sel] - rx) // os_))
            start += sel.size

    def blocks(self, kernel: np.ndarray, chunk: int = 2048):
        """The window's columns of the pixels, group by group in blocks.

        Parameters
        ----------
        kernel : ndarray, shape op.hbox.shape[1:]
            A combined kernel, ``c_k`` included [e- per (W m-2 sr-1 nm-1)].
        chunk : int
            Pixels per block [1].

        Yields
        ------
        tuple
            (start, stop, columns (stop - start, q)) over ``order``.
        """
        r0, r1, c0, c1 = self.op.window
        os_ = self.op.os
        for ry, rx, start, stop, sy, sx in self.groups:
            win = sliding_window_view(np.ascontiguousarray(kernel[ry::os_, rx::os_]), (r1 - r0, c1 - c0))
            for s0 in range(0, stop - start, chunk):
                s1 = min(s0 + chunk, stop - start)
                yield start + s0, start + s1, win[sy[s0:s1], sx[s0:s1]].reshape(s1 - s0, -1)


def _emissivity_factors(eps: np.ndarray, rtol: float = 1e-12):
    """eps (K, Ns) = E (K, r) @ e (r, Ns) with r the emissivity's spectral rank (1 for a grey body)."""
    u, s, vt = np.linalg.svd(eps, full_matrices=False)
    r = max(1, int(np.sum(s > rtol * s[0])))
    return u[:, :r] * s[:r], vt[:r]


def band_operator(b, index: np.ndarray, n_texels: int, tol_sigma: float = MODE_TOLERANCE_SIGMA,
                  chunk: int = 2048, seed: int = 0) -> TexelOperator:
    # size: the band, its hits' texels, and the modes' tolerance, block size and probes' seed
    """One band's texel map in spectral modes (see the module docstring).

    Parameters
    ----------
    b : BandData
        The band (geometry, camera operator, noise variance).
    index : ndarray of int, shape (Ns,)
        Each hit's texel (-1: rest of the body).
    n_texels : int
        Texels [1].
    tol_sigma : float
        Truncation error allowed on the probe fields [noise sigma].
    chunk : int
        Crop pixels per block [1].
    seed : int
        The random probe fields' seed.

    Returns
    -------
    TexelOperator
    """
    g, op = b.geometry, b.op
    K = g.eps.shape[0]
    w = g.crop[2]
    rest = op.per_bin(g.pixel_mean(g.eps * (index < 0)[None, :])).reshape(K, -1)
    inr = index >= 0
    pix_used, pos = np.unique(g.pixel[inr], return_inverse=True)
    phases = PixelPhases(op, pix_used // w, pix_used % w)
    rank = np.empty(len(pix_used), int)
    rank[phases.order] = np.arange(len(pix_used))
    E, e = _emissivity_factors(g.eps[:, inr])
    A = [sp.csc_matrix((e[m] * g.weight[inr], (index[inr], rank[pos])), shape=(n_texels, len(pix_used)))
         for m in range(len(e))]  # (n, n_pix) per emissivity factor, pixels in the phases' order
    U = spectral_basis(op)
    kern = op.hbox * op.c[:, None, None]
    sigma = np.sqrt(np.asarray(b.var, float).ravel())
    msk = np.asarray(b.mask, bool).ravel() & np.isfinite(sigma) & (sigma > 0)
    probes = _probe_fields(g, index, n_texels, seed)
    b_rest = rest.T @ g.planck(np.array([_PROBE_REST_K]))[:, 0]
    exact = np.stack([op(g.emission(t)).ravel() - b_rest for t in probes["hit"]], axis=1)  # (q, n_probes)
    noise = np.sqrt(sigma[msk, None] ** 2 + np.abs(exact + b_rest[:, None])[msk])
    b_probe = np.stack([g.planck(t) for t in probes["texel"]], axis=2)  # (K, n, n_probes)
    approx = np.zeros_like(exact)
    modes, err = [], np.inf
    for j in range(K):
        phi = np.zeros((n_texels, op.shape[0] * op.shape[1]))
        for m in range(len(A)):
            for s0, s1, cols in phases.blocks(np.tensordot(U[:, j] * E[:, m], kern, axes=1)):
                phi += A[m][:, s0:s1] @ cols
        modes.append(np.ascontiguousarray(phi.T, np.float32))
        del phi
        approx += modes[-1].astype(float) @ np.tensordot(U[:, j], b_probe, axes=1)
        err = float(np.max(np.abs(approx - exact)[msk] / noise))
        if err <= tol_sigma:
            break
    return TexelOperator(tuple(modes), U[:, :len(modes)], rest, index, err)


def _probe_fields(g, index: np.ndarray, n_texels: int, seed: int) -> dict:
    """Probe temperature fields: uniform at five temperatures over PROBE_RANGE_K and three random texel fields
    log-uniform over it; per field the texels' (n,) and the hits' (Ns,) temperatures (the rest of the body at
    300 K, exact on both paths)."""
    lo, hi = PROBE_RANGE_K
    rng = np.random.default_rng(seed)
    fields = [np.full(n_texels, t) for t in np.geomspace(lo, hi, 5)]
    fields += [np.exp(rng.uniform(np.log(lo), np.log(hi), n_texels)) for _ in range(3)]
    return {"texel": fields, "hit": [np.where(index >= 0, f[np.maximum(index, 0)], _PROBE_REST_K) for f in fields]}
