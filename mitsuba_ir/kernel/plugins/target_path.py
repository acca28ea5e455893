"""Target-only path tracer that splits radiance by source (:monosp:`target_path`).

.. pluginparameters::

 * - mode
   - |string|
   - ``"all"``: emitted + reflected radiance of the surfaces the camera sees;
     ``"emission"``: radiance emitted at the first hit only (no reflection);
     ``"reflection"``: reflected radiance only (everything a path brings back after
     at least one bounce, with MIS between BSDF and emitter sampling);
     ``"coverage"``: 1 where the camera ray hits a shape, else 0 (the pixel's
     geometric coverage, alpha, once averaged over the pixel);
     ``"solar"``: the light of the scene's directional emitters (the sun) reflected
     once by every lobe at the first hit, shadowed where the scene blocks the ray
     towards it (one shadow ray per sample, no Monte Carlo in direction: a delta
     light). The other reflection modes leave such emitters out when their
     ``sampling_weight`` is 0 (how mitsuba-ir scenes declare their sun), so the
     sun is counted once, in this mode. (Default: "all")
 * - lobes
   - |string|
   - Which BSDF components the *first* bounce may use: ``"all"``, ``"diffuse"``
     (diffuse reflection) or ``"specular"`` (glossy and delta reflection); later
     bounces use every component.  With ``mode="reflection"`` this splits the
     reflected background into its diffuse and specular parts, which sum to the
     whole. (Default: "all")
 * - max_depth
   - |int|
   - Longest path, in segments, as Mitsuba's ``path``: 1 = what the camera sees
     directly, 2 = one reflection (enough for a convex target under a sky).
     (Default: 3)

Unlike Mitsuba's ``path`` integrator, rays that miss every shape return **0**
(the environment is never seen directly) while the target's own emission stays
visible (``hide_emitters`` in ``path`` makes emitting shapes transparent to
camera rays, which hides a thermal target entirely).  The background of an
infrared image is path radiance, which :mod:`mitsuba_ir.render.core` composites by
coverage; this integrator renders only the target.

Radiance units are the scene's: W/(m^2 sr nm) per wavelength in mitsuba-ir scenes.
"""
import drjit as dr
import mitsuba as mi

_MODES = ("all", "emission", "reflection", "coverage", "solar")
_LOBES = ("all", "diffuse", "specular")


def _mis(a, b):
    """Power heuristic (beta = 2) weight of a against b."""
    a2, b2 = a * a, b * b
    return dr.select(a2 + b2 > 0, a2 / (a2 + b2), 0.0)


class TargetPath(mi.SamplingIntegrator):
    def __init__(self, props):
        mi.SamplingIntegrator.__init__(self, props)
        self.m_mode = str(props.get("mode", "all"))
        if self.m_mode not in _MODES:
            raise ValueError(f"target_path: mode must be one of {_MODES}, got {self.m_mode!r}")
        self.m_lobes = str(props.get("lobes", "all"))
        if self.m_lobes not in _LOBES:
            raise ValueError(f"target_path: lobes must be one of {_LOBES}, got {self.m_lobes!r}")
        self.m_max_depth = int(props.get("max_depth", 3))
        if self.m_max_depth < 1:
            raise ValueError(f"target_path: max_depth must be >= 1, got {self.m_max_depth}")

    def _first_mask(self):
        if self.m_lobes == "diffuse":
            return +mi.BSDFFlags.DiffuseReflection
        if self.m_lobes == "specular":
            return +(mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.DeltaReflection)
        return +mi.BSDFFlags.All

    def sample(self, scene, sampler, ray, medium=None, active=True):
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        si = scene.ray_intersect(ray, active)
        hit = active & si.is_valid()
        L = dr.zeros(mi.Spectrum)
        if self.m_mode == "coverage":
            return dr.select(hit, mi.Spectrum(1.0), 0.0), hit, []
        if self.m_mode == "solar":
            return self._solar(scene, sampler, si, ray, hit), hit, []
        if self.m_mode in ("all", "emission"):
            L += dr.select(hit, si.emitter(scene, hit).eval(si, hit), 0.0)
        if self.m_mode == "emission" or self.m_max_depth < 2:
            return L, hit, []

        throughput = mi.Spectrum(1.0)
        act = mi.Bool(hit)
        for depth in range(self.m_max_depth - 1):
            ctx = mi.BSDFContext()
            if depth == 0:
                ctx.type_mask = self._first_mask()
            bsdf = si.bsdf(ray)
            # emitter sampling
            act_em = act & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            ds, em_w = scene.sample_emitter_direction(si, sampler.next_2d(act), True, act_em)
            act_em &= ds.pdf != 0
            wo = si.to_local(ds.d)
            f_val, f_pdf = bsdf.eval_pdf(ctx, si, wo, act_em)
            w_em = dr.select(ds.delta, 1.0, _mis(ds.pdf, f_pdf))
            L += dr.select(act_em, throughput * em_w * f_val * w_em, 0.0)
            # BSDF sampling
            bs, bsdf_w = bsdf.sample(ctx, si, sampler.next_1d(act), sampler.next_2d(act), act)
            act &= bs.pdf > 0
            throughput = dr.select(act, throughput * bsdf_w, 0.0)
            ray = si.spawn_ray(si.to_world(bs.wo))
            si_next = scene.ray_intersect(ray, act)
            emitter = si_next.emitter(scene, act)
            act_hit_em = act & (emitter != None)  # noqa: E711 (Dr.Jit pointer comparison)
            is_delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            ds2 = mi.DirectionSample3f(scene, si_next, si)
            em_pdf = dr.select(is_delta, 0.0, scene.pdf_emitter_direction(si, ds2, act_hit_em & ~is_delta))
            Le = emitter.eval(si_next, act_hit_em)
            L += dr.select(act_hit_em, throughput * Le * _mis(bs.pdf, em_pdf), 0.0)
            si = si_next
            act &= si.is_valid()
        return L, hit, []

    def _solar(self, scene, sampler, si, ray, hit):
        """Directional emitters reflected at the first hit: f(wi, wo_sun) cos(theta_sun) E_sun where unshadowed."""
        L = dr.zeros(mi.Spectrum)
        bsdf = si.bsdf(ray)
        ctx = mi.BSDFContext()
        for em in scene.emitters():
            if not mi.has_flag(em.flags(), mi.EmitterFlags.DeltaDirection):
                continue
            ds, e_w = em.sample_direction(si, sampler.next_2d(hit), hit)
            act = hit & (ds.pdf != 0) & (dr.dot(ds.d, si.n) > 0)
            act &= ~scene.ray_test(si.spawn_ray(ds.d), act)
            f_val = bsdf.eval(ctx, si, si.to_local(ds.d), act)
            L += dr.select(act, f_val * e_w, 0.0)
        return L

    def aov_names(self):
        return []

    def to_string(self):
        return f"TargetPath[mode={self.m_mode}, lobes={self.m_lobes}, max_depth={self.m_max_depth}]"


mi.register_integrator("target_path", lambda props: TargetPath(props))
