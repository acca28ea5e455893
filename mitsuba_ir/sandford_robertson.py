"""Sandford-Robertson surface model (thesis appendix A), self-consistent form.

The same formulas serve the Mitsuba plugins (Dr.Jit, float32, inside the render
kernel) and the analytic reference (NumPy, float64): each function takes the
array namespace ``xp`` -- :data:`NP` or :data:`DR` -- as its first argument.

Angles enter as cosines (dimensionless); ``b`` (grazing parameter, 0..1) and
``e`` (specular lobe width, > 0) are dimensionless.

Errata against the thesis as printed (both checked numerically in the tests):

* **eq. A.3**: G(b) = (1 - b^2 + b^2 ln b^2) / (1 - b^2)^2.  The printed sign of
  the log term is wrong; with it the hemispherical emissivity
  (1/pi) int eps g/G cos dw does not return eps.
* **eq. A.10**: the specular lobe is
  f_s = rho_spec(theta_i) h(e, beta) / (4 pi H(e, theta_i) cos theta_r) -- cos of
  the *reflected* (view) angle, not theta_i.  With it int f_s cos theta_r dw_r =
  rho_spec(theta_i) exactly.

Useful identities used here:

* g(b, theta) = 1/(1 + b^2 tan^2 theta) = c^2/(c^2 + b^2 s^2) (no tan; g(0, .) = 1);
* h(e, beta) = (pi/e^2) D_GGX(beta; alpha=e), so with H~ = e^2 H,
  f_s = rho_spec D_GGX / (4 H~ cos theta_r), which never overflows (D <= 1/(pi e^2));
* H~(e, theta_i) = int D(m) (w_i . m) dw_m over the half-vectors whose mirror
  direction is above the horizon; H~ -> cos theta_i as e -> 0 and = e/2 at
  theta_i = 90 deg.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

#: Lobe widths below this are treated as a perfect (delta) mirror.
DELTA_E = 1e-4


def G(b: float) -> float:
    """Normalisation G(b) of the angular distribution g (corrected eq. A.3), float64.

    G(0) = 1, G(1) = 1/2; a series in a = 1 - b^2 near b = 1:
    G = sum_{k>=0} a^k / ((k + 1)(k + 2)).
    """
    b = float(b)
    if not 0.0 <= b <= 1.0:
        raise ValueError(f"b (grazing parameter) must be in [0, 1], got {b}")
    b2 = b * b
    a = 1.0 - b2
    if b2 == 0.0:
        return 1.0
    if a < 0.05:
        return sum(a**k / ((k + 1) * (k + 2)) for k in range(40))
    return (a + b2 * math.log(b2)) / (a * a)


def G_printed(b: float) -> float:
    """G(b) exactly as printed in the thesis (eq. A.3), kept to document the erratum."""
    b2 = b * b
    return 1.0 / (1.0 - b2) * (1.0 - b2 * math.log(b2) / (1.0 - b2))


def _np_ns():
    return SimpleNamespace(sqrt=np.sqrt, select=np.where, maximum=np.maximum, minimum=np.minimum,
                           abs=np.abs, pi=np.pi)


def _dr_ns():
    import drjit as dr

    return SimpleNamespace(sqrt=dr.sqrt, select=dr.select, maximum=dr.maximum, minimum=dr.minimum,
                           abs=dr.abs, pi=dr.pi)


NP = _np_ns()


class _LazyDR:
    _ns = None

    def __getattr__(self, name):
        if _LazyDR._ns is None:
            _LazyDR._ns = _dr_ns()
        return getattr(_LazyDR._ns, name)


DR = _LazyDR()


def g(xp, b, cos_t):
    """Angular distribution g(b, theta) (eq. A.2) = c^2/(c^2 + b^2 s^2); 1 where b = 0."""
    c2 = cos_t * cos_t
    s2 = xp.maximum(1.0 - c2, 0.0)
    den = c2 + b * b * s2
    return xp.select(den > 0, c2 / xp.select(den > 0, den, 1.0), 1.0)


def H_tilde(xp, e, cos_i):
    """e^2 H(e, theta_i) (eq. A.13), evaluated without cancellation for any e > 0.

    With A = (1 - e^2) c and S = sqrt(A^2 + 4 e^2):
    e^2 H = (A S + 2 e^2 + A^2) / (2 S)   for A >= 0,
          = 4 e^4 / (S (S - A)^2)          for A < 0 (e > 1), the same value.
    """
    e2 = e * e
    A = (1.0 - e2) * cos_i
    S = xp.sqrt(A * A + 4.0 * e2)
    pos = (A * S + 2.0 * e2 + A * A) / (2.0 * S)
    SmA = S - A
    neg = 4.0 * e2 * e2 / (S * SmA * SmA)
    return xp.select(A >= 0, pos, neg)


def H_printed(e, cos_i):
    """H(e, theta_i) as printed (eq. A.13), float64 NumPy; for cross-checks."""
    e2 = e * e
    c = cos_i
    return 1.0 / (2 * e2) * ((1 - e2) * c + (2 * e2 + (1 - e2) ** 2 * c**2) / np.sqrt((1 - e2) ** 2 * c**2 + 4 * e2))


def ggx_D(xp, e, cos2_m, sin2_m):
    """GGX/Trowbridge-Reitz NDF with alpha = e, from cos^2 and sin^2 of the half-vector
    angle beta: alpha^2 / (pi (alpha^2 cos^2 + sin^2)^2).  h(e, beta) = (pi/e^2) D."""
    a2 = e * e
    t = a2 * cos2_m + sin2_m
    return a2 / (xp.pi * t * t)


def rho_spec(xp, eps, rho_d, b, G_b, cos_i):
    """Directional specular reflectivity (eq. A.11): 1 - (eps + rho_d) g(b, theta_i)/G(b), >= 0."""
    return xp.maximum(1.0 - (eps + rho_d) * g(xp, b, cos_i) / G_b, 0.0)


def directional_emissivity(xp, eps, b, G_b, cos_t):
    """eps(theta) = eps g(b, theta)/G(b) (eq. A.1)."""
    return eps * g(xp, b, cos_t) / G_b


def diffuse_brdf(xp, rho_d, b, G_b, cos_i, cos_r):
    """f_d = rho_d g(theta_i) g(theta_r) / (pi G^2) [1/sr] (eq. A.5)."""
    return rho_d * g(xp, b, cos_i) * g(xp, b, cos_r) / (xp.pi * G_b * G_b)


def specular_brdf(xp, eps, rho_d, b, e, G_b, cos_i, cos_r, cos2_m, sin2_m, cutoff=True):
    """f_s = rho_spec(theta_i) D_GGX / (4 H~(theta_i) cos theta_r) [1/sr] (corrected A.10),
    times d(b, theta_r) = g(b, theta_r) (A.14) when ``cutoff``."""
    f = rho_spec(xp, eps, rho_d, b, G_b, cos_i) * ggx_D(xp, e, cos2_m, sin2_m) / (
        4.0 * H_tilde(xp, e, cos_i) * xp.maximum(cos_r, 1e-30))
    if cutoff:
        f = f * g(xp, b, cos_r)
    return f


def validate(eps: float, rho_d: float, b: float, e: float) -> float:
    """Check a parameter set against the physical box; return G(b).

    Raises ValueError naming the offending parameter.
    """
    for name, v in (("emissivity", eps), ("diffuse_reflectivity", rho_d), ("b", b), ("e", e)):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"sandford_robertson: {name} must be finite and >= 0, got {v}")
    if b > 1:
        raise ValueError(f"sandford_robertson: b must be in [0, 1], got {b}")
    if e <= 0:
        raise ValueError(f"sandford_robertson: e (specular lobe width) must be > 0, got {e}")
    Gb = G(b)
    if eps + rho_d > Gb * (1 + 1e-6):
        raise ValueError(
            f"sandford_robertson: emissivity + diffuse_reflectivity = {eps + rho_d:g} exceeds G(b={b:g}) = {Gb:.6g}; "
            "the specular reflectivity would be negative at normal incidence (a blackbody, emissivity 1, exists only at b = 0)")
    return Gb


def closure_emissivity(rho_spec: float, rho_diff: float) -> float:
    """Emissivity from the fractional-specularity closure eps = 1 - rho_spec - rho_diff
    (thesis eq. 3.8; dimensionless).  Raises ValueError naming the parameters when the
    reflectivities are negative or sum above 1."""
    for name, v in (("specular_reflectivity", rho_spec), ("diffuse_reflectivity", rho_diff)):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"sandford_robertson: {name} must be finite and >= 0, got {v}")
    eps = 1.0 - rho_spec - rho_diff
    if eps < -1e-12:
        raise ValueError(f"sandford_robertson: specular_reflectivity + diffuse_reflectivity = {rho_spec + rho_diff:g} > 1")
    return max(eps, 0.0)


def emissivity_from_props(props, plugin: str, default: float):
    """Emissivity for a plugin's Properties: ``emissivity`` as given, or the eq. 3.8 closure
    from ``specular_reflectivity`` and ``diffuse_reflectivity`` (floats).  Returns a float
    when it comes from the closure, else None (the caller reads the texture)."""
    if "specular_reflectivity" not in props:
        return None
    if "emissivity" in props:
        raise ValueError(f"{plugin}: give emissivity or specular_reflectivity, not both")
    try:
        rho_s = float(props["specular_reflectivity"])
        rho_d = float(props["diffuse_reflectivity"]) if "diffuse_reflectivity" in props else default
    except (TypeError, ValueError):
        raise ValueError(f"{plugin}: specular_reflectivity and diffuse_reflectivity must be numbers "
                         "to form eps = 1 - rho_spec - rho_diff (eq. 3.8)") from None
    return closure_emissivity(rho_s, rho_d)
