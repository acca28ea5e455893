"""Thermal area emitter (:monosp:`thermal`).

.. pluginparameters::

 * - temperature
   - |float| or |texture|
   - Surface temperature T(x) in **kelvin**: a constant, or a texture evaluated with
     ``eval_1`` (e.g. :monosp:`gaussian_hotspot`, :monosp:`temperature_map`). (Default: 300)
   - |exposed|, |differentiable|
 * - emissivity
   - |spectrum| or |float|
   - Hemispherical emissivity eps(lambda), the same parameter as the
     :monosp:`sandford_robertson` BSDF's. (Default: 1)
   - |exposed|, |differentiable|
 * - specular_reflectivity, diffuse_reflectivity
   - |float|
   - Instead of ``emissivity``: eps = 1 - rho_spec - rho_diff (thesis eq. 3.8), the
     same closure the :monosp:`sandford_robertson` BSDF accepts. (Default: unused)
 * - b, e, cutoff
   - |float|, |float|, |bool|
   - Sandford-Robertson grazing parameter (0..1), lobe width and cutoff, as the BSDF's.
     Used only when the shape's BSDF is not ``sandford_robertson``. (Default: 0, 0.0042, true)
   - |exposed| (b)
 * - wavelength_min, wavelength_max
   - |float|
   - Wavelength range in **nm** used only when the emitter samples wavelengths itself
     (light tracing). (Default: 1000, 15000)

Emitted spectral radiance, W/(m^2 sr nm) (Mitsuba works in nm)::

    L(lambda, x, theta) = eps'(lambda, x, theta) B(lambda, T(x))

with B Planck's law (thesis eq. 2.12) per nm and eps' Kirchhoff's directional
emissivity: 1 minus the reflectance, seen from theta, of the shape's
``sandford_robertson`` BSDF (its parameters are read from the BSDF itself, so the pair
is in radiative equilibrium with an isothermal enclosure by construction).  Without
the cutoff eps' = eps g(b, theta)/G(b) (thesis eq. A.1); the cutoff's lost reflectance
is emitted.  On a shape with another BSDF (or none) the emitter's own ``emissivity``,
``diffuse_reflectivity``, ``b``, ``e`` and ``cutoff`` describe the Sandford-Robertson
surface.  Parameters given to both the emitter and the shape's BSDF must agree (checked
at the first evaluation).

T = 0 K emits exactly 0.  The radiance is differentiable in T and eps.
"""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
from scipy import constants as _c

from mitsuba_ir.kernel.drutil import SR_DR, emissivity_texture, opaque, scalar, sr_device_table, sr_lobe_table
from mitsuba_ir.physics import sandford_robertson as sr

_xp = SR_DR

# Planck constants folded for wavelength in nm and radiance per nm (float64 -> float32 safe):
# B = 2 h c^2 / lam_m^5 / expm1(h c/(lam_m k T)) [W/(m^2 sr m)];  lam_m = 1e-9 lam_nm; per nm: x 1e-9
_C1_NM = 2.0 * _c.h * _c.c**2 * 1e45 * 1e-9  # W nm^4 / (m^2 sr)
_C2_NM = _c.h * _c.c / _c.k * 1e9  # nm K


def planck_nm(lam_nm, temperature_k):
    """Planck spectral radiance [W/(m^2 sr nm)] at wavelength [nm], temperature [K] (Dr.Jit).

    Exactly 0 at T <= 0 and where h c/(lambda k T) > 80 (radiance < 1e-34 of its peak there).
    """
    t_ok = temperature_k > 0
    t = dr.select(t_ok, temperature_k, 1.0)
    x = _C2_NM / (lam_nm * t)
    # expm1: Taylor series below 0.1 (float32 exp(x) - 1 would lose digits there)
    series = x * (1.0 + x * (1.0 / 2.0 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x / 120.0))))
    em1 = dr.select(x < 0.1, series, dr.exp(dr.minimum(x, 80.0)) - 1.0)
    lam2 = lam_nm * lam_nm
    val = _C1_NM / (lam2 * lam2 * lam_nm) / em1
    return dr.select(t_ok & (x < 80.0), val, 0.0)


class ThermalEmitter(mi.Emitter):
    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        if ("temperature" in props):
            self.m_temperature = props.get_unbounded_texture("temperature", 300.0) \
                if not isinstance(props["temperature"], (int, float)) else None
            self.m_t_const = mi.Float(float(props["temperature"])) if self.m_temperature is None else None
        else:
            self.m_temperature, self.m_t_const = None, mi.Float(300.0)
        if self.m_t_const is not None and not 0 <= scalar(self.m_t_const) < float("inf"):
            raise ValueError(f"thermal: temperature must be finite and >= 0 K, got {scalar(self.m_t_const)}")
        self.m_given = {k for k in ("emissivity", "specular_reflectivity", "diffuse_reflectivity", "b", "e",
                                    "cutoff") if k in props}
        self.m_eps = emissivity_texture(props, "thermal", 1.0, 0.0)
        self.m_rho_d = props.get_unbounded_texture("diffuse_reflectivity", 0.0) if "diffuse_reflectivity" in props \
            else mi.load_dict({"type": "uniform", "value": 0.0}, parallel=False)
        self.m_b = mi.Float(float(props.get("b", 0.0)))
        self.m_e = float(props.get("e", sr.BARE_AL_LOBE_WIDTH))
        self.m_cutoff = bool(props.get("cutoff", True))
        self.m_surface_checked = False
        self.m_lmin = float(props.get("wavelength_min", 1000.0))
        self.m_lmax = float(props.get("wavelength_max", 15000.0))
        if not 0 < self.m_lmin < self.m_lmax:
            raise ValueError("thermal: need 0 < wavelength_min < wavelength_max (nm)")
        self.m_flags = mi.EmitterFlags.Surface | mi.EmitterFlags.SpatiallyVarying
        self._update()

    def _update(self):
        b = scalar(self.m_b)
        self.G_b = sr.G(b)
        self.m_Gb = opaque(mi.Float(self.G_b))
        if not (math.isfinite(self.m_e) and self.m_e > 0):
            raise ValueError(f"thermal: e (specular lobe width) must be > 0, got {self.m_e}")
        self.m_delta = self.m_e < sr.DELTA_E
        sr.validate(0.0, 0.0, b, self.m_e)  # ranges of b, e; eps + rho_d <= G(b) when used standalone
        self.m_standalone_checked = False
        self.m_table = sr_device_table(np.zeros((sr.NX, 4)) if self.m_delta
                                       else sr_lobe_table(b, self.m_e, self.m_cutoff))
        opaque(self.m_b)
        if self.m_t_const is not None:
            opaque(self.m_t_const)

    def traverse(self, cb):
        if self.m_temperature is not None:
            cb.put("temperature", self.m_temperature, mi.ParamFlags.Differentiable)
        else:
            cb.put("temperature", self.m_t_const, mi.ParamFlags.Differentiable)
        cb.put("emissivity", self.m_eps, mi.ParamFlags.Differentiable)
        cb.put("b", self.m_b, mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys):
        self._update()

    # -- radiance -----------------------------------------------------------
    def temperature(self, si, active=True):
        """Temperature [K] at the surface interaction."""
        if self.m_temperature is not None:
            return self.m_temperature.eval_1(si, active)
        return dr.full(mi.Float, 0.0, dr.width(si.p)) + self.m_t_const

    def _surface(self):
        """The shape's ``sandford_robertson`` BSDF, or None; checks once that parameters given to
        both agree."""
        # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
        from mitsuba_ir.kernel.drutil import const_value

        # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
        from mitsuba_ir.kernel.plugins.sandford_robertson import SandfordRobertsonBSDF

        shape = self.get_shape()
        bsdf = shape.bsdf() if shape is not None else None
        if not isinstance(bsdf, SandfordRobertsonBSDF):
            return None
        if not self.m_surface_checked:
            pairs = [("b", scalar(self.m_b), scalar(bsdf.m_b), "b" in self.m_given),
                     ("e", self.m_e, scalar(bsdf.m_e), "e" in self.m_given),
                     ("cutoff", float(self.m_cutoff), float(bsdf.m_cutoff), "cutoff" in self.m_given),
                     ("emissivity", const_value(self.m_eps), const_value(bsdf.m_eps),
                      bool({"emissivity", "specular_reflectivity"} & self.m_given)),
                     ("diffuse_reflectivity", const_value(self.m_rho_d), const_value(bsdf.m_rho_d),
                      "diffuse_reflectivity" in self.m_given)]
            for name, mine, theirs, given in pairs:
                if given and mine is not None and theirs is not None and abs(mine - theirs) > 1e-6 * max(1.0, abs(theirs)):
                    raise ValueError(f"thermal: {name} = {mine:g} differs from the shape's sandford_robertson "
                                     f"{name} = {theirs:g}; leave it out of the emitter (its emissivity is "
                                     "1 - the BSDF's reflectance) or make them equal")
            self.m_surface_checked = True
        return bsdf

    def directional_emissivity(self, si, active=True):
        """Kirchhoff directional emissivity towards si.wi (local), dimensionless."""
        bsdf = self._surface()
        if bsdf is not None:
            return bsdf.directional_emissivity(si, active)
        if not self.m_standalone_checked:
            # lazy: Dr.Jit/Mitsuba load after kernel.runtime locates libLLVM
            from mitsuba_ir.kernel.drutil import max_value

            sr.validate(max_value(self.m_eps) or 0.0, max_value(self.m_rho_d) or 0.0, scalar(self.m_b), self.m_e)
            self.m_standalone_checked = True
        return sr.kirchhoff_emissivity(_xp, self.m_eps.eval(si, active), self.m_rho_d.eval(si, active),
                                       self.m_b, self.m_Gb, self.m_table, mi.Frame3f.cos_theta(si.wi),
                                       self.m_cutoff, self.m_delta)

    def _radiance(self, si, active):
        cos_t = mi.Frame3f.cos_theta(si.wi)
        e_dir = self.directional_emissivity(si, active)
        val = e_dir * planck_nm(si.wavelengths, self.temperature(si, active))
        return dr.select(active & (cos_t > 0), val, 0.0)

    def eval(self, si, active=True):
        return self._radiance(si, mi.Bool(active))

    def sample_direction(self, it, sample, active=True):
        active = mi.Bool(active)
        ds = self.get_shape().sample_direction(it, sample, active)
        active &= (dr.dot(ds.d, ds.n) < 0) & (ds.pdf != 0)
        si = mi.SurfaceInteraction3f(ds, it.wavelengths)
        si.wi = si.to_local(-ds.d)
        val = self._radiance(si, active)
        ds.emitter = mi.EmitterPtr(self) if hasattr(mi, "EmitterPtr") else self
        return ds, dr.select(active, val / dr.select(active, ds.pdf, 1.0), 0.0)

    def pdf_direction(self, it, ds, active=True):
        active = mi.Bool(active) & (dr.dot(ds.d, ds.n) < 0)
        return dr.select(active, self.get_shape().pdf_direction(it, ds, active), 0.0)

    def eval_direction(self, it, ds, active=True):
        active = mi.Bool(active) & (dr.dot(ds.d, ds.n) < 0)
        si = mi.SurfaceInteraction3f(ds, it.wavelengths)
        si.wi = si.to_local(-ds.d)
        return self._radiance(si, active)

    def sample_position(self, time, sample, active=True):
        ps = self.get_shape().sample_position(time, sample, active)
        return ps, dr.select(ps.pdf > 0, 1.0 / ps.pdf, 0.0)

    def pdf_position(self, ps, active=True):
        return self.get_shape().pdf_position(ps, active)

    def _sample_lambda(self, sample):
        """Uniform wavelengths [nm] in [wavelength_min, wavelength_max] and 1/pdf."""
        lam = self.m_lmin + (self.m_lmax - self.m_lmin) * sample
        return lam, self.m_lmax - self.m_lmin

    def sample_wavelengths(self, si, sample, active=True):
        """Wavelengths for light tracing; weight = L(lambda, x, direction) / pdf(lambda), as
        Mitsuba's area emitter returns.  ``si.wi`` is taken as the *world-space* direction
        towards the observer (Mitsuba's ptracer sets it so before calling); where it is
        zero the surface normal is used."""
        lam, inv_pdf = self._sample_lambda(sample)
        si2 = mi.SurfaceInteraction3f(si)
        si2.wavelengths = lam
        given = dr.squared_norm(si.wi) > 0
        si2.wi = dr.select(given, si.to_local(dr.normalize(si.wi)), mi.Vector3f(0.0, 0.0, 1.0))
        return lam, self._radiance(si2, mi.Bool(active)) * inv_pdf

    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        active = mi.Bool(active)
        ps = self.get_shape().sample_position(time, sample2, active)
        si = mi.SurfaceInteraction3f(ps, dr.zeros(mi.Spectrum))
        lam, inv_pdf = self._sample_lambda(mi.sample_shifted(sample1))
        si.wavelengths = lam
        local = mi.warp.square_to_cosine_hemisphere(sample3)
        si.wi = local
        val = self._radiance(si, active)
        ray = mi.Ray3f(si.spawn_ray(si.to_world(local)))
        ray.time = time
        ray.wavelengths = lam
        # weight = L cos / (pdf_pos pdf_dir pdf_lam), pdf_dir = cos/pi
        weight = val * dr.pi * inv_pdf / dr.select(ps.pdf > 0, ps.pdf, 1.0)
        return ray, dr.select(active & (ps.pdf > 0), weight, 0.0)

    def bbox(self):
        return self.get_shape().bbox()

    def to_string(self):
        t = self.m_temperature if self.m_temperature is not None else f"{scalar(self.m_t_const):g} K"
        return f"ThermalEmitter[temperature={t}, emissivity={self.m_eps}, b={scalar(self.m_b):g}]"


mi.register_emitter("thermal", lambda props: ThermalEmitter(props))
