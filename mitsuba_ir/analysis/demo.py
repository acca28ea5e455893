"""The demo's workflow: the default scenario (thesis Table 4.1) end to end -- its in-band blackbody radiances, both
bands' shipped scenes rendered, then the camera for each band and integration time. ``mitsuba-ir demo`` is this call,
then :func:`mitsuba_ir.report.demo.write_demo`, then the printed tables."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mitsuba_ir.camera.pipeline import CameraResult, run_camera
from mitsuba_ir.camera.pixels import film_pixel, named_pixels
from mitsuba_ir.config.scenario import BAND_DETECTOR, DEFAULT, Scenario
from mitsuba_ir.io.spectral_exr import read
from mitsuba_ir.physics.radiometry import band_radiance
from mitsuba_ir.render.core import RenderResult, n_steps, render_scene, reuse_traces
from mitsuba_ir.scene.shipped import path as scene_path

#: the demo's bands, in the order it renders them
DEMO_BANDS = ("mwir", "lwir")


def radiometry_summary(scenario: Scenario | None = None) -> list[dict]:
    """In-band blackbody radiances (thesis eq. 2.14) of the scenario's peak and body temperatures in both bands.

    Parameters
    ----------
    scenario : Scenario, optional
        The scenario (default: Table 4.1).

    Returns
    -------
    list of dict
        One row per (band, temperature): ``band``, ``lo_m`` and ``hi_m`` [m], ``detector``, ``what`` (peak or body),
        ``temperature_k`` [K], ``radiance_w`` [W m-2 sr-1], ``radiance_q`` [photons s-1 m-2 sr-1].
    """
    sc = scenario or DEFAULT
    rows = []
    for band in sc.bands.values():
        for label, t in (("peak", sc.peak_temperature_k), ("body", sc.body_temperature_k)):
            rows.append(dict(band=band.name, lo_m=band.lo_m, hi_m=band.hi_m, detector=band.detector,
                             what=label, temperature_k=t,
                             radiance_w=band_radiance(t, band.lo_m, band.hi_m),
                             radiance_q=band_radiance(t, band.lo_m, band.hi_m, photon=True)))
    return rows


def scenario_rows(sc: Scenario = DEFAULT) -> list[dict]:
    """The scenario's parameters beside the thesis' Table 4.1, as text for a table.

    Parameters
    ----------
    sc : Scenario
        The scenario.

    Returns
    -------
    list of dict
        ``parameter`` (with its unit), ``value`` (formatted), ``thesis`` (the thesis' value).
    """
    rows = [
        ("slant range [m]", f"{sc.slant_range_m:.1f}", "15794 (s_trg)"),
        ("elevation [deg]", f"{sc.elevation_deg:.2f}", "61.6"),
        ("aperture / obscuration [m]", f"{sc.aperture_m} / {sc.obscuration_m}", "0.6 / 0.2"),
        ("focal length [m], F/#", f"{sc.focal_length_m}, {sc.f_number:.1f}", "6, 10"),
        ("A_eff [m^2] (eq. 3.14)", f"{sc.effective_aperture_m2:.5f}", "pi/4 (D^2 - D_obsc^2)"),
        ("pixel pitch [m], FPA", f"{sc.pixel_pitch_m:g}, {sc.fpa_pixels}x{sc.fpa_pixels}", "25e-6, 256"),
        ("IFOV [rad] / footprint [m]", f"{sc.ifov_rad:.3e} / {sc.pixel_footprint_m:.4f}", ""),
        ("peak / body temperature [K]", f"{sc.peak_temperature_k:g} / {sc.body_temperature_k:g}", "800 / 300"),
        ("hot-spot sigma [m], radius [m]", f"{sc.hotspot_sigma_m}, {sc.target_radius_m}", "0.2, 0.5"),
        ("rho_spec / rho_diff", f"{sc.rho_spec} / {sc.rho_diff}", "0-1 (study)"),
        ("integration times [s]", ", ".join(f"{x:g}" for x in sc.integration_times_s), "0.125e-3, 1e-3"),
    ]
    return [{"parameter": n, "value": v, "thesis": t} for n, v, t in rows]


def render_rows(renders: dict[str, RenderResult]) -> list[dict]:
    """Each render's band-integrated radiance at the camera's named pixels (read at the render pixel in the middle of
    each FPA pixel, :func:`mitsuba_ir.camera.pixels.film_pixel`).

    Parameters
    ----------
    renders : dict of str to RenderResult
        The renders, by band.

    Returns
    -------
    list of dict
        One row per band: ``hotspot_W_m-2_sr-1``, ``body_W_m-2_sr-1``, ``background_W_m-2_sr-1`` [W m-2 sr-1],
        ``passes``, ``seconds`` [s].
    """
    rows = []
    for band, res in renders.items():
        img = res.image
        dl = (res.info.hi_m - res.info.lo_m) * 1e9 / len(img.wavelength_m)  # nm per bin
        tot = img.radiance.sum(0) * dl
        at = {k: float(tot[film_pixel(p, img)]) for k, p in named_pixels(img).items()}
        rows.append({"band": band, "hotspot_W_m-2_sr-1": at["hot spot"], "body_W_m-2_sr-1": at["body"],
                     "background_W_m-2_sr-1": at["background"], "passes": "+".join(res.passes),
                     "seconds": float(res.seconds["total"])})
    return rows


@dataclass
class DemoCamera:
    """One camera run of the demo.

    Attributes
    ----------
    band, detector : str
        The band and its detector.
    integration_time_s : float
        [s].
    result : CameraResult
        The camera's result.
    pixels : dict of str to tuple of int
        The named FPA pixels' (row, col), 0-based.
    """

    band: str
    detector: str
    integration_time_s: float
    result: CameraResult
    pixels: dict


@dataclass
class DemoResult:
    """What :func:`run_demo` computed.

    Attributes
    ----------
    scenario : Scenario
        The scenario (Table 4.1).
    radiometry : list of dict
        :func:`radiometry_summary`.
    renders : dict of str to RenderResult
        Both bands' renders (their spectral EXRs written).
    cameras : list of DemoCamera
        The camera for each band and integration time.
    """

    scenario: Scenario
    radiometry: list
    renders: dict
    cameras: list

    @property
    def render_rows(self) -> list[dict]:
        """:func:`render_rows` of the renders."""
        return render_rows(self.renders)


def demo_steps(bins: int) -> int:
    """Progress steps of :func:`run_demo`: both renders, then one per camera run.

    Parameters
    ----------
    bins : int
        Wavelength bins per band [1].

    Returns
    -------
    int
    """
    return len(DEMO_BANDS) * n_steps(bins) + len(BAND_DETECTOR) * len(DEFAULT.integration_times_s)


def run_demo(out_dir, spp: int | None = None, bins: int = 16, quick: bool = False, progress=None) -> DemoResult:
    """Render both bands' shipped scenes into ``out_dir`` (``detec_<band>.exr``, the closed-form diffuse layer), then
    run the camera on each written EXR (as ``mitsuba-ir camera`` reads it) for each integration time of the scenario.

    Parameters
    ----------
    out_dir : path-like
        Where the spectral EXRs are written (an existing folder).
    spp : int, optional
        Samples per pixel [1] (default: the scenes'; 4 with ``quick``).
    bins : int
        Wavelength bins per band [1] (4 with ``quick``).
    quick : bool
        A smoke run: oversampling 2 (film twice the FPA), 4 spp, 4 bins.
    progress : callable, optional
        ``progress(advance, description)``; :func:`demo_steps` steps in all.

    Returns
    -------
    DemoResult
    """
    sc, out = DEFAULT, Path(out_dir)
    if quick:
        spp, bins = spp or 4, 4
    defines = {"film_size": str(2 * sc.fpa_pixels)} if quick else {}
    renders = {}
    with reuse_traces():  # the bands' scenes: one geometry, traced once
        for band in DEMO_BANDS:
            label = f"render {band.upper()}"
            renders[band] = render_scene(scene_path(f"detec_{band}.xml"), out / f"detec_{band}.exr", defines, spp=spp,
                                         bins=bins, closed_form_diffuse=True, closed_form_specular=True,
                                         progress=(lambda n, d, lab=label: progress(n, f"{lab}: {d}")) if progress
                                         else None)
    cameras = []
    for band, det in BAND_DETECTOR.items():
        img = read(renders[band].path)
        for tau in sc.integration_times_s:
            res = run_camera(img, det, tau, scenario=sc)
            cameras.append(DemoCamera(band, det, tau, res, {k: v.rc for k, v in named_pixels(img).items()}))
            if progress:
                progress(1, f"camera {band.upper()} / {det}, {tau:g} s")
    return DemoResult(sc, radiometry_summary(sc), renders, cameras)
