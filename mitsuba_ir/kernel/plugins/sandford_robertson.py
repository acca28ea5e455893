"""Sandford-Robertson BSDF (:monosp:`sandford_robertson`).

.. pluginparameters::

 * - emissivity
   - |spectrum| or |float|
   - Hemispherical emissivity eps(lambda) (dimensionless). (Default: 0.11, bare aluminium, thesis A)
   - |exposed|, |differentiable|
 * - diffuse_reflectivity
   - |spectrum| or |float|
   - Diffuse reflectivity rho_d(lambda) (dimensionless). (Default: 0.02)
   - |exposed|, |differentiable|
 * - specular_reflectivity
   - |float|
   - Instead of ``emissivity``: rho_spec of the fractional-specularity closure
     eps = 1 - rho_spec - rho_diff (thesis eq. 3.8).  At b = 0 it is the specular
     reflectivity at every angle. (Default: unused)
 * - b
   - |float|
   - Grazing-angle parameter, 0..1 (dimensionless). (Default: 0.05)
   - |exposed|
 * - e
   - |float|
   - Specular lobe width ("eccentricity"), > 0 (dimensionless). Below 1e-4 the lobe is a
     delta mirror. (Default: 0.0042)
   - |exposed|
 * - cutoff
   - |bool|
   - Multiply the specular lobe by d(b, theta_r) = g(b, theta_r) (eqs. A.14-A.15). (Default: true)

The model of Sandford and Robertson (1985) as written in appendix A of Orth (2007)::

    eps(theta)    = eps g(b, theta) / G(b)                         (A.1)
    f_d           = rho_d g(theta_i) g(theta_r) / (pi G(b)^2)        (A.5)
    rho_spec(th)  = 1 - rho_d g(theta)/G - eps g(theta)/G            (A.11)

with a **reciprocal** specular lobe that reflects exactly rho_spec(theta) from every
direction (erratum to A.10; derivation in :mod:`mitsuba_ir.physics.sandford_robertson` and
``docs/physics.md``)::

    f_s = D_GGX(m; alpha = e) G1(mu_i) G1(mu_o) Q(mu_i, mu_o) / (4 mu_i mu_o),   Q symmetric,

which equals the thesis' rho_spec h / (4 pi H cos theta_r) near the mirror direction of
a narrow lobe.  The cutoff (A.14) is applied as sqrt(g(b, mu_i) g(b, mu_o)); the
reflectance it removes is emitted by the ``thermal`` emitter of the same shape, whose
directional emissivity is 1 minus this BSDF's reflectance from that direction
(:meth:`SandfordRobertsonBSDF.directional_emissivity`).  f(w_i, w_o) = f(w_o, w_i), so
Radiance and Importance transport evaluate the same function.

**Errata implemented**: G(b) has the opposite sign on its log term to the printed
eq. A.3; the lobe of A.10 is replaced by the reciprocal one above (the printed A.10
with 1/cos(theta_i) does not even integrate to rho_spec).

Sampling: the specular lobe is h = (pi/e^2) D_GGX(alpha = e), sampled with
visible-normal GGX sampling from si.wi; the diffuse lobe with a cosine
hemisphere; the two are mixed by their albedos at si.wi.  Lobes that are zero for
the given constant parameters (e.g. rho_spec = 0 when eps + rho_d = 1, b = 0)
are not sampled at all.
"""
import drjit as dr
import mitsuba as mi
import numpy as np

from mitsuba_ir.kernel.drutil import (
    SR_DR,
    const_value,
    emissivity_texture,
    max_value,
    opaque,
    scalar,
    sr_device_table,
    sr_lobe_table,
)
from mitsuba_ir.physics import sandford_robertson as sr

_xp = SR_DR


class SandfordRobertsonBSDF(mi.BSDF):
    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.m_eps = emissivity_texture(props, "sandford_robertson", 0.11, 0.02)
        self.m_rho_d = props.get_unbounded_texture("diffuse_reflectivity", 0.02) if ("diffuse_reflectivity" in props) \
            else mi.load_dict({"type": "uniform", "value": 0.02}, parallel=False)
        self.m_b = mi.Float(float(props.get("b", 0.05)))
        self.m_e = mi.Float(float(props.get("e", sr.BARE_AL_LOBE_WIDTH)))
        self.m_cutoff = bool(props.get("cutoff", True))
        self._update()

    # -- parameters ---------------------------------------------------------
    def _update(self):
        b = scalar(self.m_b)
        e = scalar(self.m_e)
        eps_max = max_value(self.m_eps)
        rho_max = max_value(self.m_rho_d)
        self.G_b = sr.validate(eps_max if eps_max is not None else 0.0,
                               rho_max if rho_max is not None else 0.0, b, e)
        self.m_delta = e < sr.DELTA_E
        eps_c, rho_c = const_value(self.m_eps), const_value(self.m_rho_d)
        # skip lobes that are identically zero
        self.m_has_diffuse = not (rho_c is not None and rho_c == 0.0)
        self.m_has_specular = not (eps_c is not None and rho_c is not None and b == 0.0
                                   and eps_c + rho_c >= 1.0 - 1e-7)
        opaque(self.m_b)
        opaque(self.m_e)
        self.m_Gb = opaque(mi.Float(self.G_b))
        # tables of the reciprocal lobe (q1, q2, albedos A1, A2), [NX, 4] stored flat
        self.m_table = sr_device_table(np.zeros((sr.NX, 4)) if self.m_delta
                                       else sr_lobe_table(b, e, self.m_cutoff))
        flags = mi.BSDFFlags.FrontSide
        comps = []
        if self.m_has_diffuse:
            flags |= mi.BSDFFlags.DiffuseReflection
            comps.append(mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide)
        if self.m_has_specular:
            f = mi.BSDFFlags.DeltaReflection if self.m_delta else mi.BSDFFlags.GlossyReflection
            flags |= f
            comps.append(f | mi.BSDFFlags.FrontSide)
        if not comps:
            comps.append(mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide)
        self.m_flags = flags
        self.m_components = comps

    def traverse(self, cb):
        cb.put("emissivity", self.m_eps, mi.ParamFlags.Differentiable)
        cb.put("diffuse_reflectivity", self.m_rho_d, mi.ParamFlags.Differentiable)
        cb.put("b", self.m_b, mi.ParamFlags.NonDifferentiable)
        cb.put("e", self.m_e, mi.ParamFlags.NonDifferentiable)

    def parameters_changed(self, keys):
        self._update()

    # -- helpers ------------------------------------------------------------
    def _params(self, si, active):
        return self.m_eps.eval(si, active), self.m_rho_d.eval(si, active)

    def _lobe_prob(self, ctx, si, eps, rho_d, cos_wi):
        """Probability of choosing the specular lobe, from the lobe albedos at si.wi."""
        has_d = self.m_has_diffuse and ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 0)
        spec_flag = mi.BSDFFlags.DeltaReflection if self.m_delta else mi.BSDFFlags.GlossyReflection
        has_s = self.m_has_specular and ctx.is_enabled(spec_flag, 1 if self.m_has_diffuse else 0)
        if not has_s:
            return mi.Float(0.0), has_d, has_s
        if not has_d:
            return mi.Float(1.0), has_d, has_s
        ws = dr.mean(sr.rho_spec(_xp, eps, rho_d, self.m_b, self.m_Gb, cos_wi))
        wd = dr.mean(rho_d * sr.g(_xp, self.m_b, cos_wi) / self.m_Gb)
        tot = ws + wd
        return dr.select(tot > 0, ws / dr.select(tot > 0, tot, 1.0), 0.5), has_d, has_s

    def _distr(self):
        return mi.MicrofacetDistribution(mi.MicrofacetType.GGX, self.m_e, True)

    def _value(self, ctx, si, wo, eps, rho_d, has_d, has_s):
        """f(theta_i, theta_r) * cos(theta_wo), non-delta lobes only."""
        # reciprocal: the same function in Radiance and Importance mode
        cos_wi = mi.Frame3f.cos_theta(si.wi)
        cos_wo = mi.Frame3f.cos_theta(wo)
        val = dr.zeros(mi.UnpolarizedSpectrum)
        if has_d:
            val += sr.diffuse_brdf(_xp, rho_d, self.m_b, self.m_Gb, cos_wi, cos_wo)
        if has_s and not self.m_delta:
            m = dr.normalize(si.wi + wo)
            cos2 = m.z * m.z
            sin2 = m.x * m.x + m.y * m.y
            val += sr.reciprocal_specular_brdf(_xp, eps, rho_d, self.m_b, self.m_e, self.m_Gb, self.m_table,
                                               cos_wi, cos_wo, cos2, sin2, self.m_cutoff)
        return val * cos_wo

    def _pdf(self, si, wo, p_spec, has_d, has_s):
        cos_wo = mi.Frame3f.cos_theta(wo)
        pdf = mi.Float(0.0)
        if has_d:
            pdf += (1.0 - p_spec) * mi.warp.square_to_cosine_hemisphere_pdf(wo)
        if has_s and not self.m_delta:
            # visible-normal pdf G1(wi) (wi.m) D(m)/cos(theta_i) times the reflection Jacobian
            # 1/(4 wo.m); with m the half-vector wo.m = wi.m exactly, so the product is
            # G1(wi) D(m)/(4 cos theta_i), free of the ratio (wi.m)/(wo.m) that float32 loses at
            # grazing incidence (it made Importance-mode weights at cos = 1e-7 average 1.06).
            m = dr.normalize(si.wi + wo)
            D = sr.ggx_D(_xp, self.m_e, m.z * m.z, m.x * m.x + m.y * m.y)
            g1_over_mu = sr.smith_g1_over_mu(_xp, self.m_e, mi.Frame3f.cos_theta(si.wi))
            pdf += dr.select((dr.dot(si.wi, m) > 0) & (m.z > 0), p_spec * g1_over_mu * D * 0.25, 0.0)
        return dr.select(cos_wo > 0, pdf, 0.0)

    # -- BSDF interface -----------------------------------------------------
    def sample(self, ctx, si, sample1, sample2, active=True):
        cos_wi = mi.Frame3f.cos_theta(si.wi)
        active = mi.Bool(active) & (cos_wi > 0)
        eps, rho_d = self._params(si, active)
        p_spec, has_d, has_s = self._lobe_prob(ctx, si, eps, rho_d, cos_wi)
        bs = dr.zeros(mi.BSDFSample3f)
        bs.eta = 1.0
        choose_spec = active & (sample1 < p_spec)
        wo_d = mi.warp.square_to_cosine_hemisphere(sample2)
        if self.m_delta:
            wo_s = mi.reflect(si.wi)
        else:
            m, _ = self._distr().sample(si.wi, sample2)
            wo_s = mi.reflect(si.wi, m)
        bs.wo = dr.select(choose_spec, wo_s, wo_d)
        if self.m_delta:
            bs.sampled_type = dr.select(choose_spec, mi.UInt32(+mi.BSDFFlags.DeltaReflection),
                                        mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
            bs.sampled_component = dr.select(choose_spec, mi.UInt32(len(self.m_components) - 1), mi.UInt32(0))
            w_delta = sr.rho_spec(_xp, eps, rho_d, self.m_b, self.m_Gb, cos_wi)
            if self.m_cutoff:
                w_delta = w_delta * sr.g(_xp, self.m_b, cos_wi)
            pdf_d = mi.warp.square_to_cosine_hemisphere_pdf(wo_d)
            val_d = self._value(ctx, si, wo_d, eps, rho_d, has_d, False)
            bs.pdf = dr.select(choose_spec, p_spec, (1.0 - p_spec) * pdf_d)
            weight = dr.select(choose_spec, w_delta / dr.maximum(p_spec, 1e-30),
                               val_d / dr.maximum((1.0 - p_spec) * pdf_d, 1e-30))
            active &= mi.Frame3f.cos_theta(bs.wo) > 0
            return bs, dr.select(active & (bs.pdf > 0), weight, 0.0)
        bs.sampled_type = dr.select(choose_spec, mi.UInt32(+mi.BSDFFlags.GlossyReflection),
                                    mi.UInt32(+mi.BSDFFlags.DiffuseReflection))
        bs.sampled_component = dr.select(choose_spec, mi.UInt32(len(self.m_components) - 1), mi.UInt32(0))
        bs.pdf = self._pdf(si, bs.wo, p_spec, has_d, has_s)
        val = self._value(ctx, si, bs.wo, eps, rho_d, has_d, has_s)
        active &= (mi.Frame3f.cos_theta(bs.wo) > 0) & (bs.pdf > 0)
        return bs, dr.select(active, val / dr.select(active, bs.pdf, 1.0), 0.0)

    def eval(self, ctx, si, wo, active=True):
        cos_wi = mi.Frame3f.cos_theta(si.wi)
        cos_wo = mi.Frame3f.cos_theta(wo)
        active = mi.Bool(active) & (cos_wi > 0) & (cos_wo > 0)
        eps, rho_d = self._params(si, active)
        _, has_d, has_s = self._lobe_prob(ctx, si, eps, rho_d, cos_wi)
        val = self._value(ctx, si, wo, eps, rho_d, has_d, has_s)
        return dr.select(active, val, 0.0)

    def pdf(self, ctx, si, wo, active=True):
        cos_wi = mi.Frame3f.cos_theta(si.wi)
        active = mi.Bool(active) & (cos_wi > 0)
        eps, rho_d = self._params(si, active)
        p_spec, has_d, has_s = self._lobe_prob(ctx, si, eps, rho_d, cos_wi)
        return dr.select(active, self._pdf(si, wo, p_spec, has_d, has_s), 0.0)

    def eval_pdf(self, ctx, si, wo, active=True):
        # one texture lookup and one lobe-probability evaluation for both results
        cos_wi = mi.Frame3f.cos_theta(si.wi)
        active = mi.Bool(active) & (cos_wi > 0)
        eps, rho_d = self._params(si, active)
        p_spec, has_d, has_s = self._lobe_prob(ctx, si, eps, rho_d, cos_wi)
        val = self._value(ctx, si, wo, eps, rho_d, has_d, has_s)
        pdf = self._pdf(si, wo, p_spec, has_d, has_s)
        val_ok = active & (mi.Frame3f.cos_theta(wo) > 0)
        return dr.select(val_ok, val, 0.0), dr.select(active, pdf, 0.0)

    def directional_emissivity(self, si, active=True):
        """Kirchhoff emissivity towards si.wi (local): 1 - the reflectance of this BSDF seen from
        that direction, cutoff included (dimensionless, per wavelength of si)."""
        eps, rho_d = self._params(si, active)
        return sr.kirchhoff_emissivity(_xp, eps, rho_d, self.m_b, self.m_Gb, self.m_table,
                                       mi.Frame3f.cos_theta(si.wi), self.m_cutoff, self.m_delta)

    def eval_diffuse_reflectance(self, si, active=True):
        eps, rho_d = self._params(si, active)
        return rho_d * sr.g(_xp, self.m_b, mi.Frame3f.cos_theta(si.wi)) / self.m_Gb

    def to_string(self):
        return (f"SandfordRobertsonBSDF[b={scalar(self.m_b):g}, e={scalar(self.m_e):g}, "
                f"G(b)={self.G_b:.6g}, cutoff={self.m_cutoff}, emissivity={self.m_eps}, "
                f"diffuse_reflectivity={self.m_rho_d}]")


mi.register_bsdf("sandford_robertson", lambda props: SandfordRobertsonBSDF(props))
