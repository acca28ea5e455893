"""Gaussian hot-spot temperature texture (:monosp:`gaussian_hotspot`).

.. pluginparameters::

 * - peak_temperature
   - |float|
   - Temperature at the spot centre, **K**. (Default: 800)
   - |exposed|, |differentiable|
 * - body_temperature
   - |float|
   - Temperature far from the spot, **K**. (Default: 300)
   - |exposed|, |differentiable|
 * - sigma
   - |float|
   - Gaussian standard deviation in the scene's length unit (**m** in mitsuba-ir scenes). (Default: 0.2)
   - |exposed|, |differentiable|
 * - center
   - |point|
   - Spot centre on the surface, world space (m). (Default: 0, 0, 0)
 * - normal
   - |vector|
   - Surface normal at the spot centre, world space (normalised here). (Default: 0, 0, 1)
 * - one_sided
   - |bool|
   - Heat only surface points whose normal faces the spot normal (n . n_spot > 0), i.e. the
     half of a convex body the laser illuminates. (Default: true)

Thesis section 3.2.2: the temperature is a Gaussian *in the plane normal to the
surface normal at the spot centre*, projected onto the body along that normal::

    T(x) = T_body + (T_peak - T_body) exp(-r^2 / (2 sigma^2)),
    r^2  = |x - c|^2 - ((x - c) . n)^2

It is evaluated in 3D world space (``si.p``), so it has no UV distortion and
works on any mesh.  Returned by ``eval_1`` in kelvin; differentiable in the
temperatures and sigma.
"""
import math

import drjit as dr
import mitsuba as mi

from mitsuba_ir.kernel.drutil import opaque, scalar
from mitsuba_ir.physics.hotspot import hotspot_weight


class GaussianHotspot(mi.Texture):
    def __init__(self, props):
        mi.Texture.__init__(self, props)
        self.m_peak = mi.Float(float(props.get("peak_temperature", 800.0)))
        self.m_body = mi.Float(float(props.get("body_temperature", 300.0)))
        self.m_sigma = mi.Float(float(props.get("sigma", 0.2)))
        c = props.get("center", mi.ScalarPoint3f(0, 0, 0))
        n = props.get("normal", mi.ScalarVector3f(0, 0, 1))
        self.m_center = mi.Point3f(c)
        self.m_normal = dr.normalize(mi.Vector3f(n))
        self.m_one_sided = bool(props.get("one_sided", True))
        self._check()
        for _v in (self.m_peak, self.m_body, self.m_sigma, self.m_center, self.m_normal):
            opaque(_v)

    def _check(self):
        pk, bd, sg = (scalar(v) for v in (self.m_peak, self.m_body, self.m_sigma))
        if not (0 <= pk < math.inf and 0 <= bd < math.inf):
            raise ValueError(f"gaussian_hotspot: temperatures must be finite and >= 0 K (peak {pk}, body {bd})")
        if not 0 < sg < math.inf:
            raise ValueError(f"gaussian_hotspot: sigma must be finite and > 0 m, got {sg}")

    def traverse(self, cb):
        cb.put("peak_temperature", self.m_peak, mi.ParamFlags.Differentiable)
        cb.put("body_temperature", self.m_body, mi.ParamFlags.Differentiable)
        cb.put("sigma", self.m_sigma, mi.ParamFlags.Differentiable)
        cb.put("center", self.m_center, mi.ParamFlags.NonDifferentiable)
        cb.put("normal", self.m_normal, mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys):
        self._check()
        self.m_normal = dr.normalize(self.m_normal)
        for _v in (self.m_peak, self.m_body, self.m_sigma, self.m_center, self.m_normal):
            opaque(_v)

    def eval_1(self, si, active=True):
        d = si.p - self.m_center
        along = dr.dot(d, self.m_normal)
        r2 = dr.maximum(dr.squared_norm(d) - along * along, 0.0)
        w = hotspot_weight(r2, self.m_sigma, dr)
        if self.m_one_sided:  # the back side is at T_body (a select on w keeps the gradients finite there)
            w = dr.select(dr.dot(si.n, self.m_normal) > 0, w, 0.0)
        return self.m_body + (self.m_peak - self.m_body) * w

    def eval(self, si, active=True):
        return dr.full(mi.UnpolarizedSpectrum, 0.0) + self.eval_1(si, active)

    def mean(self):
        return scalar(self.m_peak)  # an upper bound, used only for sampling weights

    def max(self):
        return scalar(self.m_peak)

    def is_spatially_varying(self):
        return True

    def to_string(self):
        return (f"GaussianHotspot[peak={scalar(self.m_peak):g} K, body={scalar(self.m_body):g} K, "
                f"sigma={scalar(self.m_sigma):g}]")


mi.register_texture("gaussian_hotspot", lambda props: GaussianHotspot(props))
