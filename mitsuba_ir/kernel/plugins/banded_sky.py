"""Zenith-banded sky/earthshine environment emitter (:monosp:`banded_sky`).

.. pluginparameters::

 * - edges
   - |string|
   - Zenith-angle borders between bands, **degrees**, increasing, inside (0, 180).
     (Default: "22.5, 67.5, 112.5, 157.5": the thesis' five bands about 0, 45, 90, 135, 180 deg)
 * - band_0 ... band_N
   - |spectrum|
   - Spectral radiance of each band, W/(m^2 sr nm): any Mitsuba spectrum (``uniform``,
     ``regular``, ``irregular`` from tabulated data).  N = number of edges.
   - |exposed|, |differentiable|
 * - interpolate
   - |bool|
   - If true, the band spectra are profiles at the zenith angles ``profile_zenith`` and the
     radiance is interpolated linearly in zenith angle between them (clamped outside).
     (Default: false: flat bands)
 * - profile_zenith
   - |string|
   - Zenith angles of the profiles (degrees) when interpolating. (Default: band centres,
     "0, 45, 90, 135, 180" for the default edges)
 * - to_world
   - |transform|
   - Orientation; the zenith is the local +Z axis. (Default: identity, zenith = +Z)
 * - scene_radius, scene_center
   - |float|, |point|
   - Bounding sphere of the scene, needed only for ``sample_ray`` (light tracing); set
     automatically by :func:`mitsuba_ir.attach_scene`. (Default: 1e4 m about the origin)

The radiance depends only on the zenith angle of the direction towards the sky.
Directions are importance-sampled by band power (solid angle x mean radiance):
a band is chosen with probability P_k, then a direction uniformly in its zone,
so ``pdf_direction`` = P_k / Omega_k exactly, Omega_k = 2 pi (cos z_k - cos z_{k+1}).

Geometry to know: a vertical surface (horizontal normal) under zenith bands
sees the band [z1, z2] with projected solid angle [z - sin z cos z]_{z1}^{z2}
(0.0391, 0.7854, 1.4925, 0.7854, 0.0391 sr for the default edges), not the
thesis' eq. 3.24 weights, which belong to bands concentric about the normal.
"""
import math

import drjit as dr
import mitsuba as mi

from mitsuba_ir.kernel.drutil import scalar


def _floats(s, name):
    try:
        return [float(x) for x in str(s).replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"banded_sky: {name} must be a list of numbers, got {s!r}") from None


def _check_band(tex, key):
    """Raise unless the band's radiance is finite and >= 0 at 512 wavelengths over its range (a negative or NaN
    band makes the band-sampling probabilities NaN)."""
    import numpy as np  # lazy: loads NumPy only where it is used

    lo, hi = (float(v) for v in tex.wavelength_range())
    lo, hi = max(lo, 1.0), min(hi, 1e6)
    lam = np.linspace(lo, hi, 512).reshape(-1, 4).T  # 4 wavelengths per lane
    si = dr.zeros(mi.SurfaceInteraction3f, lam.shape[1])
    si.wavelengths = mi.Spectrum(lam) if dr.is_jit_v(mi.Float) else si.wavelengths
    vals = []
    if dr.is_jit_v(mi.Float):
        vals = np.array(tex.eval(si)).ravel()
    else:
        for col in lam.T:
            si1 = dr.zeros(mi.SurfaceInteraction3f)
            si1.wavelengths = mi.Spectrum(*col)
            vals.extend(float(v) for v in tex.eval(si1))
        vals = np.array(vals)
    mean = scalar(tex.mean())
    if not (np.all(np.isfinite(vals)) and math.isfinite(mean)) or np.any(vals < 0):
        raise ValueError(f"banded_sky: {key} must be finite and >= 0 W/(m^2 sr nm) at every wavelength")


class BandedSky(mi.Emitter):
    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        edges = _floats(props.get("edges", "22.5, 67.5, 112.5, 157.5"), "edges")
        if not edges:
            raise ValueError("banded_sky: edges must list at least one zenith angle in degrees (a sky without "
                             "bands is Mitsuba's 'constant' emitter)")
        if any(not 0 < e < 180 for e in edges) or any(b <= a for a, b in zip(edges, edges[1:])):
            raise ValueError(f"banded_sky: edges must increase strictly inside (0, 180) degrees, got {edges}")
        self.m_edges_deg = edges
        n = len(edges) + 1
        self.m_bands = []
        for k in range(n):
            key = f"band_{k}"
            if key not in props:
                raise ValueError(f"banded_sky: missing spectrum {key} ({n} bands for {len(edges)} edges)")
            self.m_bands.append(props.get_unbounded_texture(key))
            _check_band(self.m_bands[-1], key)
        extra = [k for k in props.keys() if k.startswith("band_") and k not in {f"band_{i}" for i in range(n)}]
        if extra:
            raise ValueError(f"banded_sky: {extra} given but only band_0..band_{n - 1} fit {len(edges)} edges")
        self.m_interp = bool(props.get("interpolate", False))
        full = [0.0] + edges + [180.0]
        if ("profile_zenith" in props):
            pz = _floats(props["profile_zenith"], "profile_zenith")
        else:
            pz = [0.0] + [0.5 * (a + b) for a, b in zip(edges, edges[1:])] + [180.0]
        if len(pz) != n or any(b <= a for a, b in zip(pz, pz[1:])):
            raise ValueError(f"banded_sky: profile_zenith needs {n} increasing angles, got {pz}")
        self.m_profile_zenith = pz
        self.m_cos_edges = [math.cos(math.radians(z)) for z in full]  # decreasing, 1 .. -1
        tw = props.get("to_world", None) if ("to_world" in props) else None
        self.m_to_world = mi.Transform4f(mi.Matrix4f(tw.matrix)) if tw is not None else mi.Transform4f()
        self.m_radius = float(props.get("scene_radius", 1e4))
        c = props.get("scene_center", mi.ScalarPoint3f(0, 0, 0))
        self.m_center = mi.ScalarPoint3f(c)
        self.m_flags = mi.EmitterFlags.Infinite | mi.EmitterFlags.SpatiallyVarying
        lo = min(float(t.wavelength_range()[0]) for t in self.m_bands)
        hi = max(float(t.wavelength_range()[1]) for t in self.m_bands)
        self.m_lrange = (lo, hi)
        self._update()

    # -- parameters ---------------------------------------------------------
    def _update(self):
        omegas = [2 * math.pi * (a - b) for a, b in zip(self.m_cos_edges, self.m_cos_edges[1:])]
        means = [max(scalar(t.mean()), 0.0) for t in self.m_bands]
        if self.m_interp:  # band k also carries radiance interpolated from its neighbours' profiles
            last = len(means) - 1
            means = [0.5 * means[k] + 0.25 * (means[max(k - 1, 0)] + means[min(k + 1, last)])
                     for k in range(len(means))]
        power = [o * m for o, m in zip(omegas, means)]
        tot = sum(power)
        self.black = tot == 0.0
        probs = [p / tot for p in power] if tot > 0 else [o / (4 * math.pi) for o in omegas]
        self.m_omegas = omegas
        self.m_probs = probs
        cdf = [0.0]
        for p in probs:
            cdf.append(cdf[-1] + p)
        cdf[-1] = 1.0
        self.m_cdf = cdf
        self.m_pdf_dir = [p / o for p, o in zip(probs, omegas)]
        self.m_packed = self._pack()

    def _pack(self):
        """(wavelengths [nm], table [node * bands + band]) when every band is an ``irregular`` spectrum on the same
        wavelength nodes and none carries gradients: one search for the wavelength interval then serves all bands
        (the six texture evaluations -- six searches per lane, at every sky lookup -- were half of a specular
        pass).  Same piecewise-linear values, zero outside the nodes, as Mitsuba's ``irregular`` spectrum.
        ``None`` otherwise (the bands are then evaluated one by one)."""
        import numpy as np  # lazy: loads NumPy only where it is used

        from mitsuba_ir.kernel.hostmem import host_array  # lazy: loads NumPy only where it is used

        wl, vals = None, []
        for t in self.m_bands:
            p = mi.traverse(t)
            if "wavelengths" not in p or "values" not in p or dr.grad_enabled(p["values"]):
                return None
            w = np.array(p["wavelengths"], np.float64)
            if wl is None:
                wl = w
            elif w.shape != wl.shape or not np.array_equal(w, wl):
                return None
            vals.append(np.array(p["values"], np.float64))
        if wl is None or wl.size < 2 or np.any(np.diff(wl) <= 0):
            return None
        table = np.stack(vals, axis=1)  # (nodes, bands)
        return mi.Float(host_array(wl)), mi.Float(host_array(table.ravel())), int(wl.size)

    def traverse(self, cb):
        for k, t in enumerate(self.m_bands):
            cb.put(f"band_{k}", t, mi.ParamFlags.Differentiable)

    def parameters_changed(self, keys):
        self._update()

    def attach_scene(self, scene):
        """Take the scene's bounding sphere (for sample_ray)."""
        bs = scene.bbox().bounding_sphere()
        self.m_center = mi.ScalarPoint3f(bs.center)
        self.m_radius = max(float(bs.radius), 1e-3)

    # -- helpers ------------------------------------------------------------
    def _local(self, d_world):
        return self.m_to_world.inverse() @ d_world

    def _band_index(self, cos_z):
        idx = mi.UInt32(0)
        for ce in self.m_cos_edges[1:-1]:
            idx += mi.UInt32(cos_z < ce)
        return idx

    def _radiance_packed(self, v, wavelengths, active):
        """:meth:`_radiance_local` from the packed table (:meth:`_pack`): per wavelength lane one interval search,
        then the bracketing bands' values -- two (flat bands) or four (interpolated) gathers."""
        wl, table, n = self.m_packed
        nb = len(self.m_bands)
        cos_z = dr.clip(v.z, -1.0, 1.0)
        if self.m_interp:
            z = dr.acos(cos_z) * (180.0 / math.pi)
            pz = self.m_profile_zenith
            j = mi.UInt32(0)
            for zk in pz[1:-1]:
                j += mi.UInt32(z > zk)
            z0 = mi.Float(pz[0])
            z1 = mi.Float(pz[1])
            for k in range(1, nb - 1):
                z0 = dr.select(j == k, pz[k], z0)
                z1 = dr.select(j == k, pz[k + 1], z1)
            wz = dr.clip((z - z0) / (z1 - z0), 0.0, 1.0)
        else:
            j, wz = self._band_index(cos_z), mi.Float(0.0)
        j1 = dr.minimum(j + 1, nb - 1)
        out = []
        for c in range(len(wavelengths)):
            x = wavelengths[c]
            ok = active & (x >= dr.gather(mi.Float, wl, 0)) & (x <= dr.gather(mi.Float, wl, n - 1))
            first = dr.binary_search(0, n - 1, lambda i: dr.gather(mi.Float, wl, i) <= x)
            i0 = mi.UInt32(dr.minimum(dr.maximum(mi.Int32(first) - 1, 0), n - 2))
            w0, w1 = dr.gather(mi.Float, wl, i0, ok), dr.gather(mi.Float, wl, i0 + 1, ok)
            t = dr.clip((x - w0) / dr.select(w1 > w0, w1 - w0, 1.0), 0.0, 1.0)
            a0 = dr.gather(mi.Float, table, i0 * nb + j, ok)
            b0 = dr.gather(mi.Float, table, (i0 + 1) * nb + j, ok)
            lo = a0 + (b0 - a0) * t
            if self.m_interp:
                a1 = dr.gather(mi.Float, table, i0 * nb + j1, ok)
                b1 = dr.gather(mi.Float, table, (i0 + 1) * nb + j1, ok)
                lo = lo + (a1 + (b1 - a1) * t - lo) * wz
            out.append(dr.select(ok, lo, 0.0))
        return mi.UnpolarizedSpectrum(*out)

    def _radiance_local(self, v, wavelengths, active):
        if self.m_packed is not None:
            return self._radiance_packed(v, wavelengths, active)
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wavelengths = wavelengths
        cos_z = dr.clip(v.z, -1.0, 1.0)
        if not self.m_interp:
            idx = self._band_index(cos_z)
            val = dr.zeros(mi.UnpolarizedSpectrum)
            for k, t in enumerate(self.m_bands):
                val = dr.select(idx == k, t.eval(si, active), val)
            return val
        z = dr.acos(cos_z) * (180.0 / math.pi)
        pz = self.m_profile_zenith
        vals = [t.eval(si, active) for t in self.m_bands]
        val = dr.select(z <= pz[0], vals[0], vals[-1])
        for k in range(len(pz) - 1):
            w = (z - pz[k]) / (pz[k + 1] - pz[k])
            seg = vals[k] * (1.0 - w) + vals[k + 1] * w
            val = dr.select((z > pz[k]) & (z <= pz[k + 1]), seg, val)
        return val

    def _pdf_local(self, cos_z):
        idx = self._band_index(cos_z)
        pdf = mi.Float(0.0)
        for k, p in enumerate(self.m_pdf_dir):
            pdf = dr.select(idx == k, p, pdf)
        return pdf

    def _sample_local(self, sample):
        u = sample.x
        idx = mi.UInt32(0)
        for c in self.m_cdf[1:-1]:
            idx += mi.UInt32(u >= c)
        lo, p, c_hi, c_lo = mi.Float(0.0), mi.Float(1.0), mi.Float(1.0), mi.Float(-1.0)
        for k in range(len(self.m_probs)):
            sel = idx == k
            lo = dr.select(sel, self.m_cdf[k], lo)
            p = dr.select(sel, self.m_probs[k], p)
            c_hi = dr.select(sel, self.m_cos_edges[k], c_hi)
            c_lo = dr.select(sel, self.m_cos_edges[k + 1], c_lo)
        t = dr.clip((u - lo) / dr.maximum(p, 1e-30), 0.0, 1.0)
        cos_z = c_hi + (c_lo - c_hi) * t
        sin_z = dr.safe_sqrt(1.0 - cos_z * cos_z)
        s, c = dr.sincos(2.0 * dr.pi * sample.y)
        return mi.Vector3f(c * sin_z, s * sin_z, cos_z)

    # -- Emitter interface ---------------------------------------------------
    def eval(self, si, active=True):
        v = dr.normalize(self._local(-si.wi))
        return self._radiance_local(v, si.wavelengths, mi.Bool(active))

    def sample_direction(self, it, sample, active=True):
        v = self._sample_local(sample)
        d = dr.normalize(self.m_to_world @ v)
        dist = 2.0 * self.m_radius + dr.norm(it.p - mi.Point3f(self.m_center))
        ds = mi.DirectionSample3f() if not dr.is_jit_v(mi.Float) else dr.zeros(mi.DirectionSample3f)
        ds.p = it.p + d * dist
        ds.n = -d
        ds.d = d
        ds.dist = dist
        ds.time = it.time
        ds.delta = False
        ds.pdf = self._pdf_local(v.z)
        ds.emitter = mi.EmitterPtr(self) if hasattr(mi, "EmitterPtr") else self
        val = self._radiance_local(v, it.wavelengths, mi.Bool(active))
        return ds, dr.select(ds.pdf > 0, val / dr.select(ds.pdf > 0, ds.pdf, 1.0), 0.0)

    def pdf_direction(self, it, ds, active=True):
        v = dr.normalize(self._local(ds.d))
        return self._pdf_local(v.z)

    def eval_direction(self, it, ds, active=True):
        v = dr.normalize(self._local(ds.d))
        return self._radiance_local(v, it.wavelengths, mi.Bool(active))

    def sample_position(self, time, sample, active=True):
        # an environment has no position to sample; integrators that ask (ptracer, in a
        # vectorised call over all emitters) get a zero-weight sample
        ps = dr.zeros(mi.PositionSample3f) if dr.is_jit_v(mi.Float) else mi.PositionSample3f()
        return ps, mi.Float(0.0)

    def pdf_position(self, ps, active=True):
        return mi.Float(0.0)

    def sample_wavelengths(self, si, sample, active=True):
        lo, hi = self.m_lrange
        lam = lo + (hi - lo) * sample
        return lam, dr.full(mi.UnpolarizedSpectrum, hi - lo)

    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        # direction towards the sky, then a point on the disk facing it
        lam, w_lam = self.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f), mi.sample_shifted(sample1), active)
        v = self._sample_local(sample2)
        d = dr.normalize(self.m_to_world @ v)
        pdf_dir = self._pdf_local(v.z)
        frame = mi.Frame3f(-d)
        disk = mi.warp.square_to_uniform_disk_concentric(sample3)
        r = self.m_radius
        origin = mi.Point3f(self.m_center) + d * r + frame.to_world(mi.Vector3f(disk.x, disk.y, 0.0)) * r
        ray = mi.Ray3f(origin, -d, time, lam)
        val = self._radiance_local(v, lam, mi.Bool(active))
        weight = val * w_lam * (dr.pi * r * r) / dr.select(pdf_dir > 0, pdf_dir, 1.0)
        return ray, dr.select(pdf_dir > 0, weight, 0.0)

    def bbox(self):
        return mi.ScalarBoundingBox3f()

    def to_string(self):
        return (f"BandedSky[edges={self.m_edges_deg} deg, bands={len(self.m_bands)}, interpolate={self.m_interp}, "
                f"probs={[round(p, 4) for p in self.m_probs]}]")


mi.register_emitter("banded_sky", lambda props: BandedSky(props))
