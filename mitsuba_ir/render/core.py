"""Render a scene to at-aperture spectral radiance in a spectral EXR (scene -> render stage).

For each wavelength bin k of the band [lo, hi] (K equal bins), the render records

    S0_k = tau_k * L_target,k + alpha L_path,target,k + (1 - alpha) L_path,space,k   [W/(m^2 sr nm)]

per pixel, where alpha is the pixel's geometric coverage by the target and the
target term is split by source into the layers ``emission``, ``diffuse`` and
``specular`` (each already attenuated by the atmosphere, so the four layers sum
to S0).  ``tau L`` is rendered exactly: the film channel of bin k has the
spectral response w_k(lambda) tau_atm(lambda), so the product is integrated
per wavelength, not as a product of bin means.

Bin responses w_k: unit boxes of width Delta = (hi - lo)/K whose edges are
linear ramps +-Delta/(2 M) wide (M = 32 sub-intervals per bin), a partition of
unity over the band (sum_k w_k = 1), so that every bin's film has the same
structure and **one kernel compile per pass serves all bins**.  Bin values are
means over w_k: S0_k = int w_k S0 dlambda / int w_k dlambda.

Passes (each a :monosp:`target_path` render of the target only; the background
is analytic path radiance):
- ``emission``  -- first-hit self-emission (max_depth 1, cheap);
- ``diffuse``   -- background reflected by the diffuse lobes;
- ``specular``  -- background reflected by the glossy/delta lobes;
- ``solar``     -- the scene's sun (a ``directional`` emitter) reflected by every lobe, shadowed
  (only in scenes with a sun: an engagement with a date and time, in daylight);
- ``coverage``  -- alpha, once for all bins.
Work the scene does not need is skipped: no specular pass when no BSDF has a
specular lobe (rho_spec = 0 at b = 0), no diffuse pass when rho_diff = 0, no
reflection passes when the environment is black in the band and the target is a
single convex mesh, and only the crop window around the target (plus a
2-FPA-pixel margin) is rendered.
"""
from __future__ import annotations

import contextlib
import math
import re
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mitsuba_ir.io import interrupt as _interrupt
from mitsuba_ir.io.atmospheres import atmosphere_for
from mitsuba_ir.io.header import RenderHeader
from mitsuba_ir.io.interrupt import SIGNALS
from mitsuba_ir.io.provenance import provenance
from mitsuba_ir.io.spectral_exr import SpectralImage, lazy_layers, windowed_layer
from mitsuba_ir.kernel.inspect import env_is_black, geometry_key, has_sun, scene_flags, single_convex, suns, trace_crop
from mitsuba_ir.kernel.runtime import KernelCompiles, default_variant, load_scene
from mitsuba_ir.kernel.runtime import mi as mi_
from mitsuba_ir.kernel.sensors import (
    SAMPLER,
    SAMPLERS,
    make_sensor,
    named_film_positions,
    render_launches,
    sampler_spp,
    sensor_transform,
)
from mitsuba_ir.physics import atmosphere as atm_mod
from mitsuba_ir.physics.bins import DEFAULT_BINS, Bins
from mitsuba_ir.render import diffuse as diffuse_mod
from mitsuba_ir.render import specular as specular_mod
from mitsuba_ir.scene.info import SceneError, SceneInfo, check_overrides, scene_info


class RenderError(ValueError):
    """Bad render input (one line naming the problem)."""


def scene_atmosphere(info: SceneInfo) -> atm_mod.Atmosphere:
    """The atmosphere a scene names (``<default name="atmosphere">``: a shipped table's name or a folder of CSV
    tables with ``atmosphere_tag``), from its source (:mod:`mitsuba_ir.io.atmospheres`).

    Parameters
    ----------
    info : SceneInfo
        The scene's metadata.

    Returns
    -------
    Atmosphere
    """
    spec = info.atmosphere
    if spec in atm_mod.SHIPPED_TABLES:
        return atmosphere_for("shipped", table=spec)
    return atmosphere_for("tables", directory=spec, tag=info.atmosphere_tag)


class _Interrupt:
    """Ctrl-C (or SIGTERM, SIGHUP) during a render.  Mitsuba's own SIGINT handler cancels the running ``mi.render``
    (which then returns a partial image) and re-raises the signal to the previous handler; a Python exception raised
    inside the traced Python integrator is lost.  So while rendering, the previous handler of each signal is this
    one: it only records the signal, and :meth:`check` raises its exception (KeyboardInterrupt, or
    :class:`~mitsuba_ir.io.interrupt.Terminated`) from our own code after each launch, so a partial image is never
    used."""

    def __init__(self):
        self.hit = False
        self._prev = {}

    def __enter__(self):

        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                if signal.getsignal(s) is signal.SIG_IGN and s != signal.SIGINT:
                    continue  # (nohup)
                self._prev[s] = signal.signal(s, self._handler)
        return self

    def _handler(self, signum, frame):
        self.hit = True
        _interrupt.request(signum)  # (which keeps a SIGTERM over a later SIGINT)

    def check(self):

        if self.hit:
            _interrupt.check()
            raise _interrupt.exception(_interrupt.last_signal() or signal.SIGINT)

    def __exit__(self, *exc):
        for s, prev in self._prev.items():
            if prev is not None:
                signal.signal(s, prev)
        return False


def _crop_window(cov, margin, size):
    ys, xs = np.nonzero(cov > 0)
    if len(xs) == 0:
        return None
    x0, x1 = max(xs.min() - margin, 0), min(xs.max() + margin + 1, size)
    y0, y1 = max(ys.min() - margin, 0), min(ys.max() + margin + 1, size)
    return (int(x0), int(y0), int(x1 - x0), int(y1 - y0))


# --------------------------------------------------------------------------- main entry
@dataclass
class RenderResult:
    path: Path | None
    image: SpectralImage
    info: SceneInfo
    seconds: dict = field(default_factory=dict)
    passes: list = field(default_factory=list)
    skipped: dict = field(default_factory=dict)
    crop: tuple | None = None
    #: Dr.Jit kernels of this render: {"compiled": not in the kernel cache, "compile_s": their compile time [s],
    #: "launched": JIT kernels run}
    kernels: dict = field(default_factory=dict)


def _portable(text: str) -> str:
    """``text`` with absolute local paths cut to their last folder and file (no local paths in output files)."""
    return " ".join(f"{Path(t).parent.name}/{Path(t).name}" if t.startswith(("/", "\\")) or (len(t) > 2 and t[1] == ":")
                    else t for t in str(text).split(" "))


#: seeds of render_scene are < this (each Mitsuba launch gets seed x 1000 + launch index, a 32-bit value)
MAX_SEED = 4_000_000


@dataclass(frozen=True)
class RenderOptions:
    """How :func:`render_scene` renders (everything but the scene and its -D values).

    ``variant``: Mitsuba variant (default: :func:`~mitsuba_ir.kernel.runtime.default_variant`); ``spp``: samples per
    pixel per pass (default: the scene's); ``bins``: K wavelength bins; ``atmosphere``: overrides the scene's
    ``atmosphere`` default; ``seed``: in [0, MAX_SEED); ``max_depth``: overrides the scene's; ``allocate``: split the
    passes' samples by a pilot estimate of each pass's contribution to the relative pixel variance per unit cost
    (:func:`allocate_spp`) at the cost of ``spp`` for every pass; ``closed_form_diffuse``: the diffuse layer from
    :mod:`mitsuba_ir.render.diffuse` instead of a rendered pass where it holds (single convex mesh, banded_sky,
    b = 0, constant rho_d; else the pass is rendered and the header says why); ``closed_form_specular``: the specular
    layer from the lobe table of :mod:`mitsuba_ir.render.specular` where it holds (single convex mesh, banded_sky
    interpolating its profiles, constant eps and rho_d, a glossy lobe; else the pass is rendered and the header says
    why); ``sampler``: Mitsuba's sampler of
    every pass (:data:`mitsuba_ir.kernel.sensors.SAMPLER`, the correlated multi-jittered one, by default)."""

    variant: str | None = None
    spp: int | None = None
    bins: int = DEFAULT_BINS
    atmosphere: atm_mod.Atmosphere | None = None
    seed: int = 0
    max_depth: int | None = None
    allocate: bool = False
    closed_form_diffuse: bool = False
    closed_form_specular: bool = False
    sampler: str = SAMPLER

    def validate(self) -> None:
        """RenderError naming the first bad option."""
        if self.sampler not in SAMPLERS:
            raise RenderError(f"sampler must be one of {', '.join(SAMPLERS)}, got {self.sampler!r}")
        if not (isinstance(self.seed, (int, np.integer)) and 0 <= int(self.seed) < MAX_SEED):
            raise RenderError(f"seed must be an integer in [0, {MAX_SEED}), got {self.seed!r} (Mitsuba's seeds are "
                              "32-bit; each launch uses seed x 1000 + its index)")
        if self.spp is not None and int(self.spp) < 1:
            raise RenderError(f"spp must be >= 1, got {self.spp}")
        if int(self.bins) < 1:
            raise RenderError(f"bins must be >= 1, got {self.bins}")


def render_scene(xml_path, out_path=None, overrides: dict | None = None, options: RenderOptions | None = None,
                 progress=None, **option_values) -> RenderResult:
    """Render ``xml_path`` to at-aperture spectral radiance [W/(m^2 sr nm)]; write a spectral EXR to ``out_path``
    (if given).  Ctrl-C raises KeyboardInterrupt and writes nothing.  ``overrides``: XML ``<default>`` values
    (``-D``), as strings or numbers.  ``options``: a :class:`RenderOptions`, or its fields as keywords
    (``spp=16, bins=4, seed=3``).  ``progress(advance, description)`` is called after each pass and bin.
    Returns a :class:`RenderResult`.

    Parameters
    ----------
    xml_path : path-like
        The scene.
    out_path : path-like, optional
        The spectral EXR to write.
    overrides : dict, optional
        ``-D`` values.
    options : RenderOptions, optional
        The render's options.
    progress : callable, optional
        ``progress(advance, description)``.
    **option_values
        :class:`RenderOptions` fields as keywords.

    Returns
    -------
    RenderResult
    """
    if options is not None and option_values:
        raise TypeError("render_scene: give options= or option keywords, not both")
    opts = options if options is not None else RenderOptions(**option_values)
    opts.validate()
    with _Interrupt() as intr, KernelCompiles() as jit:
        res = _render_scene(Path(xml_path), out_path, overrides, opts, progress, intr.check)
    res.kernels = {"compiled": jit.n, "compile_s": jit.seconds, "launched": jit.launches}
    return res


#: CPU cost per sample of each pass relative to the emission pass, for the allocation: fixed measured ratios (not
#: the pilot's clock, so that a seeded render is reproducible; docs/benchmarks.md, "Constants and the measurements
#: behind them")
PASS_COST = {"emission": 1.0, "diffuse": 3.5, "specular": 3.4, "solar": 1.6}


def allocate_spp(var_per_sample: dict, cost_per_sample: dict, spp: int, lo: int = 1, hi_factor: int = 16) -> dict:
    """Samples per pixel for each pass minimising sum_i v_i / n_i at the cost of ``spp`` samples in every pass
    (sum_i c_i n_i = spp sum_i c_i): Neyman's n_i proportional to sqrt(v_i / c_i), rounded, clamped to
    [lo, hi_factor x spp].  v_i: per-sample variance (any common unit), c_i: seconds per sample.

    Parameters
    ----------
    var_per_sample : dict of str to float
        Per-sample variance per pass [any common unit].
    cost_per_sample : dict of str to float
        Seconds per sample per pass [s].
    spp : int
        The budget per pass [1].
    lo : int
        The least [1].
    hi_factor : int
        The most, in units of ``spp`` [1].

    Returns
    -------
    dict of str to int
        Samples per pixel per pass.
    """
    names = list(var_per_sample)
    v = np.array([max(float(var_per_sample[n]), 0.0) for n in names])
    c = np.array([max(float(cost_per_sample[n]), 1e-12) for n in names])
    if not np.all(np.isfinite(v)) or v.sum() == 0:
        return dict.fromkeys(names, int(spp))
    budget = spp * c.sum()
    w = np.sqrt(v / c)
    n = budget * w / np.sum(w * c)
    n = np.clip(np.rint(n), lo, hi_factor * spp).astype(int)
    return dict(zip(names, map(int, n)))


def _load_scene(xml_path: Path, overrides: dict, opts: RenderOptions):
    """(mi, scene, info, atmosphere, bins) of a render: the variant set, the -D values checked, the scene loaded
    (a Mitsuba error as one line naming the file)."""
    if not xml_path.is_file():
        raise RenderError(f"scene file not found: {xml_path}")
    check_overrides(xml_path, overrides)  # only names the scene's objects use (one line listing them)
    info = scene_info(xml_path, overrides)
    atmosphere = opts.atmosphere if opts.atmosphere is not None else scene_atmosphere(info)
    B = Bins(info.lo_m, info.hi_m, int(opts.bins))
    mi = mi_()
    want = opts.variant or default_variant()
    if want not in mi.variants():
        raise RenderError(f"unknown Mitsuba variant {want!r}; available: {', '.join(mi.variants())}")
    if "spectral" not in want:
        raise RenderError(f"variant {want!r} is not spectral; mitsuba-ir needs a *_spectral variant")
    mi.set_variant(want)
    try:
        scene = load_scene(mi, xml_path, **overrides)  # a signal during the load raises as itself
    except Exception as exc:
        # Mitsuba's messages span lines ("[parser.cpp:111] Found unused parameters:\n  - $x=1"): keep them all,
        # on one line, without the source-location prefixes
        text = str(exc).strip()
        head, tb, _ = text.partition("Traceback (most recent call last):")
        lines = [re.sub(r"^\[[^\]]*\]\s*", "", ln).strip() for ln in head.splitlines()]
        if tb:  # a plugin's Python exception: where it happened, then its last line (the exception), no stack
            lines.append(text.splitlines()[-1].strip())
        msg = " ".join(ln for ln in lines if ln) or repr(exc)
        raise RenderError(f"{xml_path}: {msg}") from None
    return mi, scene, info, atmosphere, B


@dataclass
class _Frame:
    """What every pass of one render shares: the loaded scene, its sensor frame, the bins' film responses."""

    mi: object
    scene: object
    base: object  # the sensor's to-world transform
    size: int  # film side [render pixels]
    B: Bins
    tau_grid: np.ndarray  # tau_atm on the bin grid
    seed: int
    sampler: str = SAMPLER
    check: object = None  # called after every launch: raises KeyboardInterrupt on Ctrl-C (render_scene's _Interrupt)
    near: float = 0.5
    far: float = 1e4

    @property
    def grid_nm(self):
        return self.B.grid_m * 1e9

    def sensor(self, crop, response, spp):
        """An orthographic sensor of the scene's frame over ``crop`` (None: the full film) whose film channel has
        the spectral ``response`` on the bin grid."""
        return make_sensor(self.mi, self.base, self.size, crop, self.grid_nm, response, spp, self.near, self.far,
                           self.sampler)

    def launch(self, sensor, integrator, spp, seed, groups: int = 1):
        """:func:`~mitsuba_ir.kernel.sensors.render_launches` of this scene, Ctrl-C checked after every launch."""
        return render_launches(self.mi, self.scene, sensor, integrator, spp, seed, check=self.check, groups=groups)

    def integrator(self, props):
        return self.mi.load_dict({"type": "target_path", **props}, parallel=False)


def _plan(fr: _Frame, depth: int) -> list:
    """[(pass, target_path properties, run?, why not)] for emission, diffuse, specular and (in a scene with a sun)
    solar: work the scene does not need is skipped (no emitter, no lobe, a black environment around one convex
    target, max_depth < 2)."""
    mi, scene = fr.mi, fr.scene
    has_em, has_d, has_s = scene_flags(mi, scene)
    black = env_is_black(mi, scene, fr.grid_nm[0], fr.grid_nm[-1])
    convex = single_convex(mi, scene)
    refl_ok = not (black and convex)
    if convex:  # a ray leaving one convex body never meets it again: the second bounce adds exactly nothing
        depth = min(depth, 2)
    plan = [("emission", {"mode": "emission", "max_depth": 1}, has_em, "no shape emits"),
            ("diffuse", {"mode": "reflection", "lobes": "diffuse", "max_depth": depth}, has_d and refl_ok and depth >= 2,
             "no diffuse lobe" if not has_d else ("black environment, convex target" if not refl_ok else "max_depth < 2")),
            ("specular", {"mode": "reflection", "lobes": "specular", "max_depth": depth}, has_s and refl_ok and depth >= 2,
             "no specular lobe (rho_spec = 0)" if not has_s else ("black environment, convex target" if not refl_ok else "max_depth < 2"))]
    if has_sun(mi, scene):
        plan.append(("solar", {"mode": "solar"}, (has_d or has_s) and depth >= 2,
                     "no reflecting lobe" if not (has_d or has_s) else "max_depth < 2"))
    return plan


def _pilot_allocation(fr: _Frame, plan, crop, alpha_c, spp: int) -> dict:
    """Samples per pixel of each pass from a pilot: two independent 4-spp renders of each pass in the middle bin;
    per-sample variance of the pixel value relative to the pixel's total (covered pixels); the cost per sample from
    PASS_COST (a measured ratio, not this run's clock, so that a seeded render is reproducible)."""
    km, npil = fr.B.k // 2, 4
    s = fr.sensor(crop, fr.B.weights[km] * fr.tau_grid, npil)
    pil, var, cost = {}, {}, {}
    for name, props, run, _ in plan:
        if not run:
            continue
        integ = fr.integrator(props)
        a = fr.launch(s, integ, npil, fr.seed + 5)
        b = fr.launch(s, integ, npil, fr.seed + 7)
        cost[name] = PASS_COST[name]
        pil[name] = (a, b)
    tot = sum(0.5 * (a + b) for a, b in pil.values())
    cov = alpha_c > 0.5
    for name, (a, b) in pil.items():
        rel = ((a - b) ** 2 / 2 * npil)[cov] / np.maximum(tot[cov], 1e-30) ** 2
        var[name] = float(np.mean(rel)) if rel.size else 0.0
    return {k: sampler_spp(v, fr.sampler) for k, v in allocate_spp(var, cost, spp).items()}


def _render_passes(fr: _Frame, info, opts: RenderOptions, probe, crop, alpha_c, tick):
    """Render (or compute in closed form) the target's layers in ``crop``: returns ({pass: (K, h, w) radiance per
    nm}, passes done, {pass: why skipped}, {pass: spp}, {layer: how it was made} of the layers with a closed form)."""
    B = fr.B
    depth = int(opts.max_depth if opts.max_depth is not None else info.max_depth)
    plan = _plan(fr, depth)
    out, how = _closed_forms(fr, opts, plan, probe, crop)
    passes, skipped, variances = ["coverage"], {}, {}
    pass_spp = {name: sampler_spp(info.spp, fr.sampler) for name, _, run, _ in plan if run}
    if opts.allocate and len(pass_spp) > 1:
        pass_spp = _pilot_allocation(fr, plan, crop, alpha_c, info.spp)
    delta_nm = B.width_m * 1e9
    for name, props, run, why in plan:
        if not run:
            if name in out:  # computed in closed form
                passes.append(f"{name} (closed form)")
            else:
                skipped[name] = why
            for _ in range(B.k):
                tick(f"{name} ({why})" if name in out else f"{name} (skipped)")
            continue
        integ = fr.integrator(props)
        cube = np.empty((B.k, crop[3], crop[2]))
        n_pass = pass_spp[name]
        # the emission pass twice (it is the cheapest; the retrieval's model replaces it, so its Monte Carlo error
        # is what a retrieval inherits): its pixels' variance from the two renders' difference
        groups = VARIANCE_RENDERS if name == "emission" else 1
        var = np.zeros_like(cube) if groups > 1 else None
        for k in range(B.k):
            s = fr.sensor(crop, B.weights[k] * fr.tau_grid, n_pass)
            r = fr.launch(s, integ, n_pass, fr.seed + 17 * (k + 1) + len(passes) * 1009, groups)
            if var is None:
                cube[k] = r / delta_nm
            else:
                cube[k], var[k] = r[0] / delta_nm, r[1] / delta_nm**2
            tick(f"{name} bin {k + 1}/{B.k}")
        out[name] = cube
        if var is not None:
            variances[name] = var
        passes.append(name)
    return out, passes, skipped, pass_spp, how, variances


#: the layers that have a closed form: (layer, its index in _plan, the module with applicable() and <layer>_layer())
CLOSED_FORMS = (("diffuse", 1, diffuse_mod), ("specular", 2, specular_mod))


def _closed_forms(fr: _Frame, opts: RenderOptions, plan, probe, crop) -> tuple:
    """({layer: (K, h, w)} the layers computed in closed form, {layer: how it was made}); ``plan``'s entries of the
    computed layers are marked not to run.  The crop's rays are traced once for all of them."""
    want = {"diffuse": opts.closed_form_diffuse, "specular": opts.closed_form_specular}
    out, how, use = {}, {name: "rendered" for name, _, _ in CLOSED_FORMS}, []
    for name, i, mod in CLOSED_FORMS:
        if not (want[name] and plan[i][2]):
            continue
        why_not = mod.applicable(fr.mi, fr.scene)
        if why_not is not None:
            how[name] = f"rendered (closed form not applicable: {why_not})"
        else:
            use.append((name, i, mod))
    if not use:
        return out, how
    traced = _traced_crop(fr, probe, crop, frames=any(name == "specular" for name, _, _ in use))
    for name, i, mod in use:
        out[name] = getattr(mod, f"{name}_layer")(fr.mi, fr.scene, probe, crop, fr.size, fr.B, fr.tau_grid,
                                                  traced=traced)
        plan[i] = (name, plan[i][1], False, "closed form")
        how[name] = f"closed form (mitsuba_ir.render.{name})"
    return out, how


#: rays per pixel and axis of the closed-form layers (inside the body; the outline gets the finer net)
CLOSED_FORM_SUBPIXELS = 8

#: within :func:`reuse_traces`: the last traced crop, {key: TracedCrop}, until a render of the same geometry takes it
_TRACES: dict | None = None


@contextlib.contextmanager
def reuse_traces():
    """Within the block, a render whose geometry, film and crop are those of the render before it (the other band of
    a study or a demo: one geometry, other spectra) takes that render's traced rays for its
    closed-form layers instead of tracing them again (the trace is ~1.3 of a render's ~5.6 CPU s; the same hits, so
    the same layers). One traced crop is held at a time (~250 MB at the default 1024^2 film) and dropped when the
    block ends.

    Yields
    ------
    None
    """
    global _TRACES
    outer, _TRACES = _TRACES, {}
    try:
        yield
    finally:
        _TRACES = outer


def _traced_crop(fr: _Frame, probe, crop, frames: bool):
    """The crop's rays for the closed-form layers: :func:`~mitsuba_ir.kernel.inspect.trace_crop`, or the last
    render's within :func:`reuse_traces` where its geometry key, film, crop and frames are this one's."""
    if _TRACES is None:
        return trace_crop(fr.mi, fr.scene, probe, crop, fr.size, CLOSED_FORM_SUBPIXELS, frames=frames)
    key = (geometry_key(fr.mi, fr.scene, probe), tuple(int(v) for v in crop), int(fr.size), CLOSED_FORM_SUBPIXELS,
           bool(frames))
    traced = _TRACES.pop(key, None)
    _TRACES.clear()  # one held at a time
    if traced is None:
        traced = trace_crop(fr.mi, fr.scene, probe, crop, fr.size, CLOSED_FORM_SUBPIXELS, frames=frames)
    _TRACES[key] = traced
    return traced


#: independent renders of the emission pass (each at the pass's spp) whose scatter measures its pixels' variance
VARIANCE_RENDERS = 2


def _composite(B: Bins, size: int, crop, alpha_c, layers_c: dict, lp_t, lp_s, variances=None):
    # size: the film, its crop and every layer and term of the composite, each needed once
    """(total (K, N, N), {layer: (K, N, N), kept on the crop (:func:`~mitsuba_ir.io.spectral_exr.windowed_layer`)},
    alpha (N, N)) float32 on the full film: S0 = the target layers +
    alpha L_path,target + (1 - alpha) L_path,space, computed in float64 inside the crop (outside it the target
    layers are 0 and the radiance is the space path radiance: the same numbers, 2 CPU s less at 1024^2).
    ``variances`` ({"emission": (K, h, w)} on the crop, the Monte Carlo variance of the emission layer's pixels):
    the layer ``emission_variance`` [(W/(m^2 sr nm))^2]."""
    alpha = np.zeros((size, size), np.float32)
    names = ("emission", "diffuse", "specular", *(("solar",) if "solar" in layers_c else ()))
    variances = variances or {}
    if "emission" in variances:
        names = names + ("emission_variance",)
        layers_c = {**layers_c, "emission_variance": variances["emission"]}
    total = np.empty((B.k, size, size), np.float32)
    total[:] = lp_s.astype(np.float32)[:, None, None]
    x0, y0, w, h = crop if crop is not None else (0, 0, 0, 0)
    rows, cols = slice(y0, y0 + h), slice(x0, x0 + w)
    # the target layers are zero outside the crop: kept on it (a whole frame each when first read)
    layers = {n: windowed_layer(np.zeros((B.k, h, w), np.float32) if layers_c.get(n) is None else layers_c[n],
                                rows, cols, (size, size)) for n in names}
    if crop is not None:
        alpha[rows, cols] = alpha_c
        a64 = np.asarray(alpha_c, np.float64)[None]
        tot = a64 * lp_t[:, None, None] + (1 - a64) * lp_s[:, None, None]
        for n in names:
            c = layers_c.get(n)
            if c is not None and n != "emission_variance":
                tot = tot + c
        total[:, rows, cols] = tot
    return total, layers, alpha


def _provenance_fields() -> dict:
    """The render header's provenance fields (:func:`mitsuba_ir.io.provenance.provenance`), local paths cut."""
    p = provenance()
    return {"software": p["software"], "created_utc": p["created_utc"], "command": _portable(p["command"]),
            "host_cpu": p["host_cpu"]}


def _render_scene(xml_path: Path, out_path, overrides, opts: RenderOptions, progress, check=None):
    # size: the render's stages in order (load, coverage, passes, composite, header); each is its own function
    t_start = time.perf_counter()
    overrides = {k: str(v) for k, v in (overrides or {}).items()}
    if opts.spp is not None:
        overrides["spp"] = str(int(opts.spp))
    mi, scene, info, atmosphere, B = _load_scene(xml_path, overrides, opts)
    sensor0 = scene.sensors()[0]
    fr = _Frame(mi, scene, sensor_transform(mi, sensor0), info.film_size, B, atmosphere.transmittance(B.grid_m),
                opts.seed, opts.sampler, check)
    size, W = fr.size, B.weights
    t_load = time.perf_counter()

    def tick(desc):
        if progress is not None:
            progress(1, desc)

    # coverage: a 1-spp probe of the full film finds the crop window, then alpha in the crop
    cov_int = fr.integrator({"mode": "coverage"})
    probe = fr.sensor(None, W[0], 1)
    cov_probe = fr.launch(probe, cov_int, 1, fr.seed)
    margin = int(max(2, math.ceil(2 * info.oversampling)))
    crop = _crop_window(cov_probe, margin, size)
    layers_c, passes, skipped, pass_spp, how, alpha_c, variances = {}, [], {}, {}, {}, None, {}
    if crop is not None:
        cs = fr.sensor(crop, W[0], info.spp)
        alpha_c = np.clip(fr.launch(cs, cov_int, sampler_spp(max(4 * info.spp, 64), fr.sampler), fr.seed + 1) /
                          (np.trapezoid(W[0], fr.grid_nm)), 0.0, 1.0)
        tick("coverage")
        layers_c, passes, skipped, pass_spp, how, variances = _render_passes(fr, info, opts, probe, crop, alpha_c,
                                                                             tick)
    else:
        skipped["all"] = "target not in the field of view"
    t_render = time.perf_counter()

    lp_t = B.mean(lambda l: atm_mod.per_nm(atmosphere.path_radiance(l, "target")))
    lp_s = B.mean(lambda l: atm_mod.per_nm(atmosphere.path_radiance(l, "space")))
    tau_b = B.mean(atmosphere.transmittance)
    if info.has_sun and "solar" not in layers_c and "solar" not in skipped:  # (no target in view)
        skipped["solar"] = "target not in the field of view"
    total, layers, alpha = _composite(B, size, crop, alpha_c, layers_c, lp_t, lp_s, variances)
    sun_list = suns(mi, scene)
    e_sun = None
    sun_text = None
    if sun_list:
        d, lam_nm, e_nm = sun_list[0]
        e_sun = tuple(B.mean(lambda l: np.interp(l * 1e9, lam_nm, e_nm, left=0.0, right=0.0)))
        zen = math.degrees(math.acos(max(-1.0, min(1.0, d[2]))))
        az = math.degrees(math.atan2(d[0], d[1])) % 360.0
        sun_text = (f"directional emitter towards zenith {zen:.3f} deg, azimuth {az:.3f} deg from the scene's +Y "
                    f"towards +X; solar pass {'rendered' if 'solar' in passes else 'skipped: ' + skipped.get('solar', '')}")
    named = named_film_positions(mi, sensor0, info, size)
    header = RenderHeader(
        band=info.band, band_lo_m=float(info.lo_m), band_hi_m=float(info.hi_m),
        bins=int(B.k), bin_edges_nm=tuple(B.edges_m * 1e9),
        bin_response=f"trapezoid boxes, ramps +-width/{2 * B.m}, partition of unity",
        range_m=float(info.range_m), focal_length_m=float(info.focal_length_m),
        fpa_pixel_pitch_m=float(info.pixel_pitch_m), fpa_pixels=int(info.fpa_pixels),
        oversampling=float(info.oversampling), image_plane_pixel_m=float(info.pixel_pitch_m / info.oversampling),
        object_plane_pixel_m=float(info.pixel_pitch_m / info.focal_length_m * info.range_m / info.oversampling),
        spp=int(info.spp), variant=mi.variant(),
        pass_spp=",".join(f"{n}={v * (VARIANCE_RENDERS if n == 'emission' else 1)}" for n, v in pass_spp.items()),
        diffuse_layer=how.get("diffuse", "none"), specular_layer=how.get("specular", "none"),
        tau_atm=tuple(tau_b), path_radiance_target=tuple(lp_t), path_radiance_space=tuple(lp_s),
        atmosphere=_portable(atmosphere.source), scene=str(xml_path.name), solar_irradiance=e_sun, sun=sun_text,
        # the -D values of this render (spp aside), so that later stages can rebuild its scene (retrieval)
        defines=";".join(f"{k}={_portable(v)}" for k, v in sorted(overrides.items()) if k != "spp"),
        layers="S0 = emission + diffuse + specular [+ solar] + alpha*pathTarget + (1-alpha)*pathSpace; "
               "target layers are at-aperture (x tau_atm); emission_variance: the Monte Carlo variance of the "
               "emission layer's pixel values [(W m-2 sr-1 nm-1)^2], from two independent renders of the pass "
               "(their mean is the layer)",
        passes=",".join(passes), crop=tuple(crop) if crop else (0, 0, 0, 0),
        hotspot_film_px=named.get("hotspot_film_px"), body_film_px=named.get("body_film_px"),
        body_meaning=named.get("body_meaning"), sampler=opts.sampler, **_provenance_fields())
    img = SpectralImage(B.centers_m, lazy_layers({"": total, **layers}), {"A": alpha}, header.to_attrs())
    path = img.write(out_path) if out_path is not None else None
    t_end = time.perf_counter()
    return RenderResult(path, img, info, {"load": t_load - t_start, "render": t_render - t_load,
                                          "write": t_end - t_render, "total": t_end - t_start},
                        passes, skipped, crop)


def n_steps(bins: int, sun: bool = False) -> int:
    """Progress steps of one render: coverage + 3 passes x bins (4 with a sun: :attr:`SceneInfo.has_sun`).

    Parameters
    ----------
    bins : int
        Wavelength bins [1].
    sun : bool
        With a solar pass.

    Returns
    -------
    int
    """
    return 1 + (4 if sun else 3) * bins


__all__ = ["RenderOptions", "render_scene", "scene_atmosphere", "allocate_spp", "RenderResult", "RenderError", "SceneError", "n_steps"]
