"""The band-Planck table: bin means of the Planck radiance as a render's film channels weigh them, fast in T.

(tau B)_k(T) = sum_i q_ki B(lambda_i, T) [W/(m^2 sr nm)], q from :meth:`mitsuba_ir.physics.bins.Bins.quadrature`
(optionally with the atmospheric transmission tau inside), tabulated in u = 1/T (ln B is nearly linear in 1/T) and
interpolated linearly in ln B: < 5e-6 relative up to 3000 K on the default 20000 nodes over 20-6000 K (tested
against direct quadrature), exact at the nodes.  The one table of the package: the retrievals' forward models and
the thesis-method baseline use it.
"""
from __future__ import annotations

import numpy as np

from mitsuba_ir.physics.bins import Bins
from mitsuba_ir.physics.radiometry import K_B, C, H, planck

#: temperature range [K] of the default table
T_TABLE_K = (20.0, 6000.0)
_BLOCK = 256  # table nodes per block of the build


class BandPlanck:
    """Bin means of the Planck radiance over K equal bins of lo_m..hi_m [m] (the render's responses w_k), with the
    transmission ``tau`` (a function of wavelength [m]) inside when given: (tau B)_k(T) = int w_k tau B dlambda /
    int w_k dlambda [W/(m^2 sr nm)] -- what the render's film channel k integrates -- and d/dT.  ``t_range_k``: the
    table's temperature range [K]; ``n_table`` nodes in 1/T."""

    def __init__(self, lo_m: float, hi_m: float, k: int, tau=None, n_table: int = 20000, t_range_k=T_TABLE_K):
        b = Bins(float(lo_m), float(hi_m), int(k))
        fine, q = b.quadrature(tau(b.grid_m) if tau is not None else None)  # (K, n_fine), the render's film weights
        self._build(fine, q, n_table, t_range_k)
        self.centers_m = b.centers_m

    @classmethod
    def from_quadrature(cls, fine_m, q, n_table: int = 20000, t_range_k=T_TABLE_K) -> BandPlanck:
        """The table of the bin means sum_i q_ki B(fine_i, T) for given quadrature nodes ``fine_m`` [m] and weights
        ``q`` (K, n) [nm per m of the Planck function's wavelength axis: q includes the 1/width of the bin].

        Parameters
        ----------
        fine_m : ndarray, shape (n,)
            The quadrature nodes [m].
        q : ndarray, shape (K, n)
            The weights [nm per m of the Planck function's wavelength axis].
        n_table : int
            Temperature nodes of the table [1].
        t_range_k : tuple of float
            The table's temperature range [K].

        Returns
        -------
        BandPlanck
        """
        self = cls.__new__(cls)
        self._build(np.asarray(fine_m, float), np.asarray(q, float), n_table, t_range_k)
        self.centers_m = None
        return self

    def _build(self, fine, q, n_table, t_range_k):
        self.t_range_k = (float(t_range_k[0]), float(t_range_k[1]))
        self.u = np.linspace(1.0 / self.t_range_k[1], 1.0 / self.t_range_k[0], int(n_table))  # 1/T [1/K]
        # (K, n) per nm, in blocks of nodes: the full (n_fine, n) Planck grid of a 16-bin band on 20000 nodes was
        # 0.66 GB an array and its temporaries 4.6 GB of peak memory
        # B(lambda, T) = (c1 / lambda^5) / (exp(c2 / (lambda T)) - 1): the prefactor folded into q, the exponent an
        # outer product in 1/T, computed in place (a few passes a block instead of planck()'s checks and broadcasts;
        # exp - 1 rather than expm1, twice as fast: c2 / (lambda T) >= 0.17 up to 14 um at 6000 K, where the
        # difference loses < 1e-15; equal to planck() to rounding at the nodes, tested)
        if np.any(fine <= 0) or not np.all(np.isfinite(fine)):
            raise ValueError("band Planck table: quadrature wavelengths must be finite and > 0 m")
        qp = q * (2.0 * H * C ** 2 / fine ** 5)[None, :] * 1e-9  # c1 / lambda^5 per nm
        a = H * C / (K_B * fine)  # c2 / lambda
        tb = np.empty((len(q), len(self.u)))
        with np.errstate(over="ignore"):  # exp(x) overflows where B < 1e-300 of its peak: 1 / inf = 0, as planck()
            for j in range(0, len(self.u), _BLOCK):
                x = np.outer(a, self.u[j:j + _BLOCK])
                np.exp(x, out=x)
                x -= 1.0
                np.reciprocal(x, out=x)
                tb[:, j:j + _BLOCK] = qp @ x
        self.lnb = np.log(np.maximum(tb, 1e-300))
        self.k = len(q)
        self._q, self._fine = q, fine

    def direct(self, temperature_k):
        """The same bin means by direct quadrature (K, n_T) [W/(m^2 sr nm)] (for the tests).

        Parameters
        ----------
        temperature_k : float or ndarray
            Temperature(s) [K].

        Returns
        -------
        ndarray, shape (K, n_T)
            The bin means [W m-2 sr-1 nm-1].
        """
        t = np.atleast_1d(np.asarray(temperature_k, float))
        return self._q @ planck(self._fine[:, None], t[None, :]) * 1e-9

    def __call__(self, temperature_k, derivative: bool = False):
        """(K, *T.shape) B_k(T) [W/(m^2 sr nm)]; with ``derivative`` also dB_k/dT [W/(m^2 sr nm K)].  Raises
        ValueError for a temperature outside the table's range or not finite."""
        t = np.asarray(temperature_k, float)
        lo, hi = self.t_range_k
        if np.any(~np.isfinite(t)) or np.any(t < lo) or np.any(t > hi):
            raise ValueError(f"temperature outside {self.t_range_k} K (or not finite): {t.min()} .. {t.max()}")
        u = (1.0 / t).ravel()
        du = self.u[1] - self.u[0]
        x = (u - self.u[0]) / du
        i = np.clip(np.floor(x).astype(np.int64), 0, len(self.u) - 2)
        f = x - i
        lb = self.lnb[:, i] * (1 - f) + self.lnb[:, i + 1] * f
        b = np.exp(lb)
        if not derivative:
            return b.reshape((self.k, *t.shape))
        dlnb_du = (self.lnb[:, i + 1] - self.lnb[:, i]) / du
        db = b * dlnb_du * (-(u * u))  # d/dT = d/du * (-1/T^2)
        return b.reshape((self.k, *t.shape)), db.reshape((self.k, *t.shape))
