"""``mitsuba-ir demo``: the default scenario end to end (scenario table, band radiances, both renders, the camera
for each band and integration time, SNR maps)."""
from __future__ import annotations

import time as _time
from pathlib import Path

import typer
from rich.table import Table

from mitsuba_ir.cli import plans
from mitsuba_ir.cli.app import (
    CliError,
    app,
    console,
    contract,
    save_table,
)
from mitsuba_ir.cli.camera import pixels_base, print_pixels, run_camera_cli
from mitsuba_ir.cli.render import run_render
from mitsuba_ir.config.scenario import BAND_DETECTOR, DEFAULT
from mitsuba_ir.config.scenario import DEFAULT as sc
from mitsuba_ir.scene.shipped import path as scene_path


def radiometry_summary(scenario=None) -> list[dict]:
    """In-band blackbody radiances of the default scenario's peak and body
    temperatures in both bands, W/(m^2 sr) and photons/(s m^2 sr)."""
    from mitsuba_ir.physics.radiometry import band_radiance  # lazy: loads NumPy; --help does not

    sc = scenario or DEFAULT
    rows = []
    for band in sc.bands.values():
        for label, t in (("peak", sc.peak_temperature_k), ("body", sc.body_temperature_k)):
            rows.append(dict(band=band.name, lo_m=band.lo_m, hi_m=band.hi_m, detector=band.detector,
                             what=label, temperature_k=t,
                             radiance_w=band_radiance(t, band.lo_m, band.hi_m),
                             radiance_q=band_radiance(t, band.lo_m, band.hi_m, photon=True)))
    return rows


@app.command()
@contract(plans.demo)
def demo(out_dir: Path = typer.Option(Path("out"), help="where the demo writes its files"),
         spp: int | None = typer.Option(None, min=1, help="samples per pixel (default: the scenes')"),
         bins: int = typer.Option(16, min=1, help="wavelength bins per band"),
         quick: bool = typer.Option(False, help="smoke run: oversampling 2, 4 spp, 4 bins"),
         overwrite: bool = typer.Option(False, help="replace the files of an earlier demo in OUT_DIR")) -> None:
    """Run the main job on the default scenario (Table 4.1): render both bands, then the camera.

    Without --overwrite an OUT_DIR that already holds files gets a fresh run folder inside it
    (OUT_DIR/run-YYYYmmdd-HHMMSS), so no earlier result is replaced."""

    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out-dir {out_dir} exists and is not a folder")
    if not overwrite and out_dir.is_dir() and any(out_dir.iterdir()):
        out_dir = out_dir / _time.strftime("run-%Y%m%d-%H%M%S")
    scen_rows = _scenario_table(sc)
    _radiometry_table(sc)
    out_dir.mkdir(parents=True, exist_ok=True)
    console.print(f"demo output folder: {out_dir}")
    save_table(scen_rows, out_dir / "scenario")
    save_table(radiometry_summary(sc), out_dir / "band_radiance")
    if quick:
        spp, bins = spp or 4, 4
    results = _render_both(out_dir, {"film_size": str(2 * sc.fpa_pixels)} if quick else {}, spp, bins)
    _camera_stage(results, sc, out_dir)
    console.print(f"spectral EXRs in {out_dir.resolve()}")


def _scenario_table(sc) -> list:
    """Print the default scenario beside the thesis' values; returns its rows."""
    scen_rows = []
    t = Table(title="Default scenario (thesis Table 4.1, SI units)")
    t.add_column("parameter")
    t.add_column("value", justify="right")
    t.add_column("thesis")
    for name, val, ref in [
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
    ]:
        t.add_row(name, val, ref)
        scen_rows.append({"parameter": name, "value": val, "thesis": ref})
    console.print(t)
    return scen_rows


def _radiometry_table(sc) -> None:
    r = Table(title="In-band blackbody radiance (eq. 2.14)")
    for col in ("band", "detector", "T [K]", "L [W/(m^2 sr)]", "L_q [photons/(s m^2 sr)]"):
        r.add_column(col, justify="right")
    for row in radiometry_summary(sc):
        r.add_row(f"{row['band']} {row['lo_m']*1e6:g}-{row['hi_m']*1e6:g} um", row["detector"],
                  f"{row['temperature_k']:g} ({row['what']})", f"{row['radiance_w']:.6g}", f"{row['radiance_q']:.6g}")
    console.print(r)


def _render_both(out_dir: Path, defines: dict, spp, bins: int) -> dict:
    """Both bands' shipped scenes rendered into ``out_dir``; their band-integrated radiance at the named pixels
    printed and saved (render_summary)."""
    from mitsuba_ir.camera.pixels import film_pixel, named_pixels  # lazy: loads NumPy; --help does not

    results = {band: run_render(scene_path(f"detec_{band}.xml"), out_dir / f"detec_{band}.exr", defines, None, spp,
                                bins, label=f"render {band.upper()}", closed_form_diffuse=True)
               for band in ("mwir", "lwir")}
    render_rows = []
    s = Table(title="Rendered at-aperture radiance (band-integrated, W/(m^2 sr))")
    for col in ("band", "hot-spot pixel", "body pixel", "background", "passes", "time [s]"):
        s.add_column(col, justify="right")
    for band, res in results.items():
        img = res.image
        dl = (res.info.hi_m - res.info.lo_m) * 1e9 / len(img.wavelength_m)  # nm per bin
        tot = img.radiance.sum(0) * dl
        # the camera's named pixels (one rule), read at the render pixel in the middle of each
        at = {k: float(tot[film_pixel(p, img)]) for k, p in named_pixels(img).items()}
        s.add_row(band, f"{at['hot spot']:.4g}", f"{at['body']:.4g}", f"{at['background']:.4g}",
                  "+".join(p[:4] for p in res.passes), f"{res.seconds['total']:.1f}")
        render_rows.append({"band": band, "hotspot_W_m-2_sr-1": at["hot spot"], "body_W_m-2_sr-1": at["body"],
                            "background_W_m-2_sr-1": at["background"], "passes": "+".join(res.passes),
                            "seconds": float(res.seconds["total"])})
    console.print(s)
    save_table(render_rows, out_dir / "render_summary")
    for res in results.values():
        console.print(f"wrote {res.path}")
    return results


def _camera_stage(results: dict, sc, out_dir: Path) -> None:
    """The camera for each band and integration time (the three-pixel summary, Table 4.15-style) and the SNR maps
    of both bands (thesis figures 4.6/4.7)."""
    from mitsuba_ir.report.preview import preview_png  # lazy: loads NumPy; --help does not

    snr_maps = {}
    for band, det in BAND_DETECTOR.items():
        for tau in sc.integration_times_s:
            cam_out = out_dir / f"camera_{band}_{det}_{tau * 1e3:g}ms.exr"
            cres, pix = run_camera_cli(results[band].path, det, tau, cam_out)
            print_pixels(cres, pix, f"{band.upper()} / {det}, tau = {tau:g} s  (Table 4.15-style)",
                         save=pixels_base(cam_out))
            r0, c0 = pix["hot spot"]
            win = cres.snr[max(r0 - 32, 0):r0 + 32, max(c0 - 32, 0):c0 + 32]  # 64 x 64 FPA pixels round the target
            snr_maps[f"{band.upper()} {det}, {tau * 1e3:g} ms"] = win
    fig = preview_png(snr_maps, out_dir / "snr_maps.png",
                      "SNR per FPA pixel, 64 x 64 pixels round the hot spot (cf. thesis figures 4.6/4.7)")
    console.print(f"SNR maps: {fig}")
