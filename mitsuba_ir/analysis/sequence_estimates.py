"""Per-frame retrievals of a sequence (:mod:`mitsuba_ir.analysis.sequence`): the parametric Gaussian hot spot and the
non-parametric texel field (:mod:`mitsuba_ir.analysis.inversion`) on each chosen noisy frame, with their 1-sigma.

Every frame of a sequence shares one geometry and one camera operator per band, so the retrieval problem is built
once (:func:`sequence_problem`: the render's hits with the spot frame of the heating model's beam, the window's
constant and reflected parts) and each frame only swaps its data and noise variances in (:func:`with_frame`). The
parametric fit of a frame starts from the previous frame's estimate; the texel map of the inverse method is built
once and reused.

With line-of-sight jitter (the image moves on the focal plane from frame to frame) the parametric fit of a frame
is **registered**: the frame's offset (rows, columns) is two more parameters of the same least-squares fit, shared by
both bands (one line of sight), the model moved by the camera operator's phase ramp exactly as the frames are
(:class:`RegisteredProblem`), started from the offset of whole FPA pixels that best explains the frame at the
start's spot; the fitted offsets are in the outputs. Without it (``register_frames: false``) the
fit assumes the render's line of sight and the offsets bias it. The inverse method is registered with the parametric fit's offsets: each frame's texel map is
built for the camera operator with the offset in its kernel (:func:`shifted_problem`; once for the render's line of
sight without jitter).

The heated spot is not a Gaussian (conduction and the beam's obliquity shape it): the parametric method fits the
heated-spot law (:data:`mitsuba_ir.analysis.inversion.spots.HEATED`: two widths and the flanks' shape besides the
Gaussian's six parameters), its 1-sigma the camera noise inflated by the misfit where chi^2/dof > 1
(:func:`~mitsuba_ir.analysis.inversion.uncertainty.stated_uncertainty`; the frames are the forward model's own, so
neither the render's Monte Carlo noise nor the quadrature enters); the inverse method's texels carry no shape
assumption (their 1-sigma: the posterior with the data-chosen smoothness,
:func:`mitsuba_ir.analysis.inversion.texels.choose_smoothness`).

Units: K, m, s; signals in electrons per FPA pixel.
"""
from __future__ import annotations

import copy
import dataclasses
import time
import warnings

import numpy as np

from mitsuba_ir.analysis.inversion.parametric import BOUNDS, fit_parametric
from mitsuba_ir.analysis.inversion.problem import BandData, TwoBandProblem, refl_factor
from mitsuba_ir.analysis.inversion.spots import HEATED, SpotLaw
from mitsuba_ir.analysis.inversion.texels import choose_smoothness, texel_deficit, texel_grid, texel_operator
from mitsuba_ir.analysis.inversion.uncertainty import stated_uncertainty
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.scene.builder import named_points

ESTIMATE_METHODS = ("parametric", "inverse")
#: the registered fit's two extra parameters: the frame's line-of-sight offset along FPA rows and columns [render px]
REGISTRATION_PARAMS = ("los_row_px", "los_col_px")
#: the registered fit's offsets stay within +- this many FPA pixels (the start's search covers them) [FPA px]
REGISTRATION_LIMIT_FPA_PX = 4


def registered_law(law: SpotLaw, oversampling: float) -> SpotLaw:
    """``law`` with the frame's line-of-sight offset (:data:`REGISTRATION_PARAMS`, render pixels) appended: bounds
    +- :data:`REGISTRATION_LIMIT_FPA_PX` FPA pixels, x_scale a quarter of an FPA pixel, Fisher steps 1e-3 render px.

    Parameters
    ----------
    law : SpotLaw
        The spot law.
    oversampling : float
        Render pixels per FPA pixel [1].

    Returns
    -------
    SpotLaw
    """
    lim = float(REGISTRATION_LIMIT_FPA_PX) * float(oversampling)
    lo, hi = law.bounds
    return SpotLaw(f"{law.name}+los", law.params + REGISTRATION_PARAMS, (list(lo) + [-lim, -lim], list(hi) + [lim, lim]),
                   tuple(law.x_scale) + (0.25 * oversampling,) * 2, tuple(law.steps) + (1e-3, 1e-3))


@dataclasses.dataclass
class RegisteredProblem(TwoBandProblem):
    """A frame's two-band problem whose model is moved on the focal plane by the last two parameters (the line of
    sight's offset [render px], the same in both bands): per band S = S_bg + O_shift[P + tau ((eps / eps0) E(T) +
    r(eps) R)] (P the target's path-radiance excess and R its reflections on the crop, ``fields``: (S_bg, P, R) per
    band), which at zero offset is :meth:`BandData.model` and at the frame's offset is how the sequence made it."""

    fields: tuple = ()

    def residuals(self, theta) -> np.ndarray:
        """Noise-whitened residuals over both bands' used pixels; ``theta``: the spot law's parameters, then the
        offset (rows, cols) [render px].

        Parameters
        ----------
        theta : ndarray
            [SI: K, m, 1 per parameter; render px].

        Returns
        -------
        ndarray
            [1].
        """
        theta = np.asarray(theta, float)
        shift = (float(theta[-2]), float(theta[-1]))
        eps = float(theta[5])
        r = []
        for b, (s_bg, p_f, r_f) in zip(self.bands, self.fields):
            e = b.geometry.emission(self.hotspot_temperature(b.geometry, theta))
            field = p_f + b.tau_scale * ((eps / self.eps0) * e + refl_factor(eps, self.eps0) * r_f)
            m = s_bg + b.op(field, shift_px=shift)
            r.append(((m - b.data) / np.sqrt(b.var))[b.mask])
        return np.concatenate(r)

    def coarse_offset(self, theta, oversampling: float) -> tuple:
        """The whole-FPA-pixel offset within +- :data:`REGISTRATION_LIMIT_FPA_PX` whose model at the spot ``theta``
        (the law's parameters) explains the frame best (least chi^2) [render px]: the registered fit's start.

        Parameters
        ----------
        theta : ndarray
            The law's parameters [SI: K, m, 1 per parameter].
        oversampling : float
            Render pixels per FPA pixel [1].

        Returns
        -------
        tuple of float
            (rows, cols) [render px].
        """
        n = int(REGISTRATION_LIMIT_FPA_PX)
        best, arg = np.inf, (0.0, 0.0)
        for dr in range(-n, n + 1):
            for dc in range(-n, n + 1):
                sh = (dr * float(oversampling), dc * float(oversampling))
                c = float(np.sum(self.residuals(np.concatenate([theta, sh])) ** 2))
                if c < best:
                    best, arg = c, sh
        return arg


@dataclasses.dataclass
class FrameEstimates:
    """The per-frame retrievals of a sequence (:func:`estimate_frames`).

    Attributes
    ----------
    frames : list of int
        The estimated frames' indices.
    time_s : list of float
        Their times [s].
    cpu_s : dict of str to float
        CPU time per method [s].
    parametric, inverse : dict of str to list, optional
        Each method's columns, one value per estimated frame: ``peak_temperature_k``, ``peak_sigma_k`` [K],
        ``emissivity``, ``emissivity_sigma`` [1], and the method's own (the parametric fit's ``chi2_per_dof``,
        ``sigma_m`` [m] ...; registered, the fitted line-of-sight offset ``los_row_fpa_px``, ``los_col_fpa_px`` [FPA
        px]; the inverse method's ``smoothness_k`` [K], ``chi2_data_per_pixel``,
        ``resolution_deficit_k`` [K] with both methods, and its ``texel_m`` [m]); None where the method did not run.
    """

    frames: list
    time_s: list
    cpu_s: dict
    parametric: dict | None = None
    inverse: dict | None = None

    def method(self, name: str) -> dict | None:
        """One method's columns.

        Parameters
        ----------
        name : str
            A name of :data:`ESTIMATE_METHODS`.

        Returns
        -------
        dict or None
            Its columns, or None where it did not run.
        """
        if name not in ESTIMATE_METHODS:
            raise ValueError(f"per-frame methods are {ESTIMATE_METHODS}, got {name!r}")
        return getattr(self, name)

    @property
    def methods(self) -> list:
        """The methods that ran, in :data:`ESTIMATE_METHODS`' order."""
        return [m for m in ESTIMATE_METHODS if getattr(self, m)]


def sequence_problem(res, scenario=None, registered: bool = False):
    """A :class:`~mitsuba_ir.analysis.inversion.problem.TwoBandProblem` on the sequence's renders (both bands, MWIR
    first), with the first frame as its data. The spot frame is the beam's aim point: the side wall facing the
    observer at the hot-spot height (:func:`mitsuba_ir.scene.builder.named_points`), normal -Y.

    Parameters
    ----------
    res : SequenceResult
        The sequence's set-up.
    scenario : Scenario, optional
        The scenario.
    registered : bool
        A :class:`RegisteredProblem` (the frame's line-of-sight offset two more parameters).

    Returns
    -------
    TwoBandProblem
    """
    sc = scenario or DEFAULT
    bands = res.bands
    if set(bands) != {"mwir", "lwir"}:
        raise ValueError("per-frame retrievals need both bands (mwir, lwir) in the sequence")
    out = []
    for band in ("mwir", "lwir"):
        b = bands[band]
        g = dataclasses.replace(b.g, spot_center=np.asarray(named_points(sc)["hotspot_center"], float),
                                spot_normal=np.array([0.0, -1.0, 0.0]))
        f = res.frames[band]
        out.append(BandData(band, b.img, g, b.op, np.zeros(b.op.shape), np.ones(b.op.shape),
                            np.ones(b.op.shape, bool), b.s_const, b.s_refl, f.signal[0]))
    eps0 = float(np.median(out[0].geometry.eps))
    args = (out, eps0, float(res.integration_time_s), 0, True, {"n_sub": out[0].geometry.n_sub})
    if registered:
        fields = tuple((bands[band].op.s_bg, bands[band].f0 - bands[band].refl, bands[band].refl)
                       for band in ("mwir", "lwir"))
        os_ = float(bands["mwir"].img.header.oversampling)
        P = RegisteredProblem(*args, law=registered_law(HEATED, os_), fields=fields)
    else:
        P = TwoBandProblem(*args, law=HEATED)
    return with_frame(P, res, 0)


def with_frame(problem, res: dict, i: int):
    """``problem`` with frame ``i``'s noisy data (frame - mean dark charge), its noise variances (each band's camera
    model at the measured signal, as :meth:`TwoBandProblem.from_images`) and unsaturated pixels.

    Parameters
    ----------
    problem : TwoBandProblem
        The problem.
    res : SequenceResult
        The sequence.
    i : int
        The frame.

    Returns
    -------
    TwoBandProblem
    """
    def frame_band(b, nb):
        f = res.frames[b.band]
        d = f.frame[i] - f.dark_e
        var = b.op.model.noise(np.maximum(d, 0.0))["total"] ** 2
        mask = np.isfinite(d) & ~f.saturated[i]
        if f.conversion_var is not None:  # a real array's: what its codes' conversion leaves, its trusted pixels
            var, mask = var + f.conversion_var[i], mask & f.good
        nb.data, nb.var, nb.mask, nb.signal_true = d, var, mask, f.signal[i]

    new = _per_band(problem, frame_band)
    new.seed = i
    return new


def _per_band(problem, change):
    """A shallow copy of ``problem`` whose bands are copies that ``change(band, its copy)`` has set."""
    new = copy.copy(problem)
    new.bands = []
    for b in problem.bands:
        nb = copy.copy(b)
        change(b, nb)
        new.bands.append(nb)
    return new


def estimate_frames(res, spec, methods=ESTIMATE_METHODS, scenario=None, progress=None, frames=None) -> FrameEstimates:
    """Peak temperature [K], emissivity and their 1-sigma per chosen frame (``spec.estimate_every``: every n-th frame
    and the last) by each of ``methods``; with both methods the inverse method's ``resolution_deficit_k`` (:func:`~mitsuba_ir.analysis.inversion.texels.texel_deficit` of the spot the
    parametric fit found).

    Parameters
    ----------
    res : SequenceResult
        The sequence.
    spec : SequenceSpec
        Its spec.
    methods : sequence of str
        The methods.
    scenario : Scenario, optional
        The scenario.
    progress : callable, optional
        ``progress(advance, description)``.
    frames : sequence of int, optional
        The frames (default ``spec.estimated_frames()``).

    Returns
    -------
    FrameEstimates
    """
    bad = [m for m in methods if m not in ESTIMATE_METHODS]
    if bad:
        raise ValueError(f"per-frame methods must be among {ESTIMATE_METHODS}, got {bad}")
    idx = spec.estimated_frames() if frames is None else [int(i) for i in frames]
    P0 = sequence_problem(res, scenario)
    out = FrameEstimates(idx, [float(res.times_s[i]) for i in idx], {})
    tick = progress or (lambda a, d: None)
    thetas = None
    register = res.los_shift_px is not None and spec.register_frames
    os_ = float(res.bands["mwir"].img.header.oversampling)
    reach = float(np.max(np.abs(res.los_shift_px))) / os_ if register else 0.0
    if reach > REGISTRATION_LIMIT_FPA_PX:  # the simulated offsets, which the retrieval does not use
        warnings.warn(f"the frames' line-of-sight offsets reach {reach:.1f} FPA pixels, beyond the registered "
                      f"retrieval's +-{REGISTRATION_LIMIT_FPA_PX} FPA pixel search: those frames' retrievals are "
                      "not trustworthy", RuntimeWarning, stacklevel=2)
    failed = {}  # frame -> why its retrieval failed (a frame whose fit fails is left out, not the sequence's)
    par = inv = None
    if "parametric" in methods:
        t0 = time.process_time()
        par, thetas = _parametric_rows(sequence_problem(res, scenario, True) if register else P0, res, idx, tick,
                                       failed)
        out.cpu_s["parametric"] = time.process_time() - t0
    if "inverse" in methods:
        t0 = time.process_time()
        offsets = None
        if register:  # each frame's offset: the registered parametric fit's (made here if the method did not run)
            rows = par if par is not None else \
                _parametric_rows(sequence_problem(res, scenario, True), res, idx, tick, failed)[0]
            offsets = [None if r is None else (r["los_row_fpa_px"] * os_, r["los_col_fpa_px"] * os_) for r in rows]
        inv, texel_m = _inverse_rows(P0, res, spec, idx, float((scenario or DEFAULT).target_radius_m), thetas, tick,
                                     offsets, failed)
        out.cpu_s["inverse"] = time.process_time() - t0
    keep = [j for j, i in enumerate(idx) if i not in failed]
    if failed and not keep:
        raise ValueError(f"every estimated frame's retrieval failed; frame {next(iter(failed))}: "
                         f"{next(iter(failed.values()))}")
    for i, why in failed.items():
        warnings.warn(f"frame {i} ({float(res.times_s[i]):g} s): {why}; its retrievals are left out of the estimates",
                      RuntimeWarning, stacklevel=2)
    out.frames, out.time_s = [idx[j] for j in keep], [out.time_s[j] for j in keep]
    if par is not None:
        out.parametric = _columns([par[j] for j in keep])
    if inv is not None:
        out.inverse = {**_columns([inv[j] for j in keep]), "texel_m": texel_m}
    return out


def shifted_problem(problem, res, shift_px):
    """``problem`` (a sequence's, :func:`sequence_problem`) with every band's camera operator moved by ``shift_px``
    (rows, cols) [render px] in its kernel (:meth:`~mitsuba_ir.analysis.forward.CameraOperator.shifted`) and its
    constant and reflected parts moved with it: the problem of a frame seen with that line-of-sight offset.

    Parameters
    ----------
    problem : TwoBandProblem
        The sequence's problem.
    res : SequenceResult
        The sequence.
    shift_px : tuple of float
        (rows, cols) [render px].

    Returns
    -------
    TwoBandProblem
    """
    def move(b, nb):
        setup, op = res.bands[b.band], b.op.shifted(shift_px)
        nb.op, nb.s_const, nb.s_refl = op, op.s_bg + op(setup.f0 - setup.refl), op(setup.refl)

    return _per_band(problem, move)


def _columns(rows: list) -> dict:
    return {k: [r[k] for r in rows] for k in rows[0]} if rows else {}


#: what a frame's fit raises when it cannot be made (a temperature outside the radiance tables, a singular system):
#: that frame is left out of the estimates (:func:`estimate_frames`)
FIT_FAILURES = (ValueError, np.linalg.LinAlgError)


def _parametric_rows(P0, res, idx, tick, failed: dict) -> tuple:
    """(the parametric method's row per frame, each frame's parameters in the law's order); None for a frame whose
    fit failed (its reason into ``failed``)."""
    rows, prev, thetas = [], None, []
    reg = isinstance(P0, RegisteredProblem)
    os_ = float(P0.bands[0].image.header.oversampling)
    n_law = len(P0.law.params) - (len(REGISTRATION_PARAMS) if reg else 0)
    for i in idx:
        try:
            row, fit = _parametric_row(P0, res, i, prev, reg, os_, n_law)
        except FIT_FAILURES as exc:
            failed.setdefault(i, f"parametric retrieval failed ({str(exc).splitlines()[0]})")
            rows.append(None)
            thetas.append(None)
            prev = None
        else:
            ok = fit.success and fit.x[0] > fit.x[1] + 1.0 and fit.x[0] > BOUNDS[0][0] + 1.0
            prev = fit.x if ok else None
            rows.append(row)
            thetas.append([fit.theta[k] for k in P0.law.params[:n_law]])
        tick(1, f"parametric fit, frame {i}")
    return rows, thetas


def _parametric_row(P0, res, i, prev, reg, os_, n_law) -> tuple:
    """(frame ``i``'s parametric row, its fit), started from ``prev`` (the previous frame's estimate) if any."""
    P = with_frame(P0, res, i)
    # start: the previous frame's estimate where it found a spot, else the data-driven guess centred on the
    # beam's aim point (the brightest pixel of a faint early spot can be a reflection elsewhere)
    x0 = None if prev is None else prev[:n_law]
    if x0 is None:
        x0 = P.initial_guess()
        x0[3] = x0[4] = 0.0
    if reg:  # the frame's own offset, not the previous frame's (the jitter is independent per frame)
        x0 = np.concatenate([x0, P.coarse_offset(x0, os_)])
    fit = fit_parametric(P, x0=x0)
    th, sg = fit.theta, stated_uncertainty(P, fit, None, render_noise=False)["total"]
    row = {"peak_temperature_k": th["peak_temperature_k"], "peak_sigma_k": sg["peak_temperature_k"],
           "peak_camera_sigma_k": fit.sigma["peak_temperature_k"],
           "emissivity": th["emissivity"], "emissivity_sigma": sg["emissivity"], "sigma_m": th["sigma_m"],
           "sigma_lateral_m": th["sigma_lateral_m"], "kappa": float(np.exp(th["log_kappa"])),
           "chi2_per_dof": fit.chi2_per_dof}
    if reg:  # the fitted line-of-sight offset [FPA px] (no 1-sigma stated: the camera noise's, 1e-3 FPA px,
        # is below the spot law's own misfit, measured 2e-3; docs/heating.md)
        for k, ax in zip(REGISTRATION_PARAMS, ("row", "col")):
            row[f"los_{ax}_fpa_px"] = th[k] / os_
    return row, fit


def _inverse_rows(P0, res, spec, idx, radius_m: float, thetas, tick, offsets, failed: dict) -> tuple:
    # size: the problem, the sequence and its spec, the frames, what the parametric fits found (spot, offsets), failures
    """(the inverse method's row per frame, the texel size [m]) (texels on the heated stretch, the smoothness by the
    evidence, warm-started from the previous frame); with the parametric fits' ``thetas``, the texels' resolution
    bound per frame; with ``offsets`` (per frame, (rows, cols) [render px]) each frame registered: its texel map built
    for the shifted operator (:func:`shifted_problem`). None for a frame whose fit failed, or whose offset is
    unknown (its registering fit failed); the reason into ``failed``."""
    half = 0.5 * spec.length_m + 2 * spec.spacing_m  # texels on the heated stretch; the rest is one temperature
    grid = texel_grid(P0, spec.texel_m, (-half, half), phi_max_rad=half / radius_m)
    ops = texel_operator(P0, grid) if offsets is None else None
    rows, start = [], None
    for j, i in enumerate(idx):
        if offsets is not None and offsets[j] is None:
            rows.append(None)
            tick(1, f"inverse fit, frame {i}")
            continue
        try:
            if offsets is None:
                P, ops_i = with_frame(P0, res, i), ops
            else:
                P = with_frame(shifted_problem(P0, res, offsets[j]), res, i)
                ops_i = texel_operator(P, grid)
            fit = choose_smoothness(P, grid=grid, ops=ops_i, start=start)
        except FIT_FAILURES as exc:
            failed.setdefault(i, f"inverse retrieval failed ({str(exc).splitlines()[0]})")
            rows.append(None)
            tick(1, f"inverse fit, frame {i}")
            continue
        start = (fit.t_texel_k, fit.t_rest_k, fit.emissivity)
        rows.append({"peak_temperature_k": fit.peak_temperature_k, "peak_sigma_k": fit.peak_sigma_k,
                     "emissivity": fit.emissivity, "emissivity_sigma": fit.sigma_emissivity,
                     "smoothness_k": fit.smoothness_k, "chi2_data_per_pixel": fit.chi2_data / fit.n_data})
        if thetas is not None and thetas[j] is not None:  # the texels' resolution, for the spot the fit found
            rows[-1]["resolution_deficit_k"] = texel_deficit(P0.law, thetas[j], grid.dz, grid.dphi * grid.radius_m)
        tick(1, f"inverse fit, frame {i}")
    return rows, float(grid.dz)
