"""Figures and the self-contained ``report.html`` of the SNR study (:mod:`mitsuba_ir.analysis.study`).

Figures (PNG, also embedded in the report as data URIs): SNR maps (thesis figs. 4.6-4.7), heat
maps of each table (ours, thesis, ratio), optical and system MTFs in cycles/mm (figs. 3.6, 3.10),
and the at-aperture spectral radiance per source at the hot spot (figs. 4.10-4.11).
"""
from __future__ import annotations

import base64
import math
from pathlib import Path

import numpy as np
from markupsafe import Markup

from mitsuba_ir.analysis.study import STUDY_BANDS, TABLES, thesis_table
from mitsuba_ir.camera import mtf as M
from mitsuba_ir.camera.pipeline import system_mtf
from mitsuba_ir.io.files import write_text
from mitsuba_ir.physics import atmosphere as atm_mod
from mitsuba_ir.report.figures import figure, save_png, subplots


def _save(fig, path: Path) -> Path:
    return save_png(fig, path, dpi=80)


def figures(st, results, main: str, out: Path) -> dict:
    """The report's figures of the study ``st`` (its results per mode, ``main`` the mode shown) into ``out``:
    {name: PNG path}, in the report's order: the SNR maps, the tables as heat maps per pixel, the MTFs, the
    spectral radiance contributions at the hot spot.

    Parameters
    ----------
    st : Study
        The study.
    results : dict of str to ModeResult
        Per mode.
    main : str
        The mode shown.
    out : Path
        The folder.

    Returns
    -------
    dict of str to Path
    """
    out = Path(out)
    res = results[main]
    figs = {"snr_maps": _snr_maps(res, main, out)}
    for pixel in ("hot spot", "body", "background"):
        figs[f"tables_{pixel.replace(' ', '_')}"] = _table_maps(res, pixel, out)
    figs["mtf"] = _mtfs(st, out)
    figs["spectra"] = _spectra(st, res, out)
    return figs


def _snr_maps(res, main: str, out: Path) -> Path:
    """SNR maps round the hot spot with the named pixels marked (figs. 4.6/4.7: rho_spec 0.2, rho_diff 0.5)."""
    keys = sorted(res.maps)
    fig, axes = subplots(1, len(keys), figsize=(4.2 * len(keys), 4), squeeze=False)
    for ax, key in zip(axes[0], keys):
        band, tau = key
        hot = res.pixels[band]["hot spot"]
        r0, c0 = hot.rc
        win = res.maps[key][max(r0 - 48, 0):r0 + 48, max(c0 - 48, 0):c0 + 48]
        im = ax.imshow(win, cmap="inferno", origin="upper", interpolation="nearest",
                       extent=(max(c0 - 48, 0) - 0.5, max(c0 - 48, 0) + win.shape[1] - 0.5,
                               max(r0 - 48, 0) + win.shape[0] - 0.5, max(r0 - 48, 0) - 0.5))
        for name, p in res.pixels[band].items():
            ax.plot(p.col, p.row, "c+" if name != "hot spot" else "g+", ms=10)
            ax.annotate(name, (p.col, p.row), color="cyan", fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_title(f"{band.upper()} {tau * 1e3:g} ms", fontsize=9)
        ax.set_xlabel("FPA column (0-based)")
        ax.set_ylabel("FPA row (0-based)")
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="SNR")
    fig.suptitle(f"SNR maps, rho_spec 0.2, rho_diff 0.5 (cf. thesis figs. 4.6-4.7), mode {main}", fontsize=10)
    fig.subplots_adjust(left=0.05, right=0.97, bottom=0.13, top=0.86, wspace=0.4)  # fixed: see _table_maps
    return _save(fig, out / "fig_snr_maps.png")


def _table_maps(res, pixel: str, out: Path) -> Path:
    """One pixel's tables as heat maps: rows = band x integration time, columns = ours / thesis / ratio; ours and
    the thesis' share a row's colour scale (one bar), the ratios one scale and bar for the figure.  Three fixed ticks
    per axis and a fixed grid: matplotlib's automatic ticks and tight layout were most of the figure's cost."""
    from matplotlib.ticker import MaxNLocator  # lazy: matplotlib only where a figure is made

    tabs = [t for t in TABLES if t[3] == pixel]
    n = len(tabs)
    height = 3.0 * n
    fig = figure((11, height))
    # columns: ours, thesis, the row's SNR bar, a gap for its labels, ratio, the ratio bar; margins in inches
    gs = fig.add_gridspec(n, 6, width_ratios=(1, 1, 0.05, 0.12, 1, 0.05), left=0.06, right=0.93,
                          bottom=0.5 / height, top=1 - 0.3 / height, wspace=0.25, hspace=0.55 / 3.0 * 1.2)
    ticks = (0.0, 0.5, 1.0)
    for i, (band, det, tau, _) in enumerate(tabs):
        num, th = thesis_table(band, tau, pixel)
        ours = res.table(band, tau, pixel)
        vmax = np.nanmax([np.nanmax(ours), np.nanmax(th)])
        for col, (a, title, kw) in zip((0, 1, 4), ((ours, "ours", dict(vmin=0, vmax=vmax, cmap="viridis")),
                                                   (th, "thesis", dict(vmin=0, vmax=vmax, cmap="viridis")),
                                                   (ours / th, "ours / thesis", dict(vmin=0.5, vmax=1.5, cmap="RdBu_r")))):
            ax = fig.add_subplot(gs[i, col])
            im = ax.imshow(a, origin="upper", extent=(-0.05, 1.05, 1.05, -0.05), **kw)
            ax.set_title(f"Table {num} {det} {tau * 1e3:g} ms: {title}", fontsize=8)
            ax.set_xticks(ticks)
            ax.set_yticks(ticks)
            ax.tick_params(labelsize=7)
            if i == n - 1:
                ax.set_xlabel("rho_spec", fontsize=8)
            if col == 0:
                ax.set_ylabel("rho_diff", fontsize=8)
            if col == 1:
                cb = fig.colorbar(im, cax=fig.add_subplot(gs[i, 2]), ticks=MaxNLocator(4))
                cb.set_label("SNR", fontsize=8)
                cb.ax.tick_params(labelsize=7)
    cb = fig.colorbar(im, cax=fig.add_subplot(gs[:, 5]), ticks=(0.5, 0.75, 1.0, 1.25, 1.5))
    cb.set_label("ours / thesis", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    return _save(fig, out / f"fig_tables_{pixel.replace(' ', '_')}.png")


def _mtfs(st, out: Path) -> Path:
    """The optical and system MTFs per band (figs. 3.6, 3.10), cycles/mm in the image plane."""
    opt = st.optics
    fig, axes = subplots(1, 2, figsize=(10, 3.8))
    for ax, (band, _) in zip(axes, STUDY_BANDS):
        b = st.sc.bands[band]
        nu_c = 1 / (b.lo_m * opt.f_number)
        nu = np.linspace(0, nu_c, 400)
        for lam in (b.lo_m, 0.5 * (b.lo_m + b.hi_m), b.hi_m):
            ax.plot(nu * 1e-3, M.optical_mtf(nu, lam, opt.f_number, opt.obscuration_m / opt.aperture_m), "-",
                    label=f"optics {lam * 1e6:.2f} um")
            ax.plot(nu * 1e-3, system_mtf(lam, nu, 0 * nu, opt, st.sc.pixel_pitch_m), "--",
                    label=f"system (x turbulence) {lam * 1e6:.2f} um")
        ax.axvline(1e-3 / (2 * st.sc.pixel_pitch_m), color="k", lw=0.8, ls=":", label="FPA Nyquist")
        ax.set_xlabel("spatial frequency [cycles/mm] (image plane)")
        ax.set_ylabel("MTF")
        ax.set_title(f"{band.upper()} (cf. thesis figs. 3.6, 3.10)", fontsize=9)
        ax.legend(fontsize=6)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.92, wspace=0.22)  # fixed: see _table_maps
    return _save(fig, out / "fig_mtf.png")


def _spectra(st, res, out: Path) -> Path:
    """The spectral radiance contributions at the hot spot (figs. 4.10-4.11), rho_s 0.2 rho_d 0.3, with the per-bin
    factors the mode's SNRs use (relighting, eq. 3.24, tau_atm scaling)."""
    geometry = "flat" if res.switches.flat_target else "cylinder"
    fig, axes = subplots(1, 2, figsize=(10, 3.8))
    for ax, (band, _) in zip(axes, STUDY_BANDS):
        br = st.render(band, geometry)
        x, y = br.image.header.hotspot_film_px
        iy, ix = int(y), int(x)
        lam = br.image.wavelength_m * 1e6
        fd, fs = st.lighting_factors(band, geometry, res.switches.band_weights)
        ts = st.tau_scale(band) if res.switches.thesis_tau_atm else 1.0
        for name, w in (("emission", 0.5 * ts), ("diffuse", 0.3 * ts * fd), ("specular", 0.2 * ts * fs), ("path", 1.0)):
            ax.semilogy(lam, w * br.at(name, iy, ix) * 1e3, "o-", ms=3, label=f"{name}" + ("" if name == "path" else " (x tau_atm)"))
        ax.set_xlabel("wavelength [um]")
        ax.set_ylabel("at-aperture radiance [W/(m^2 sr um)]")
        ax.set_title(f"{band.upper()} hot spot, rho_s 0.2, rho_d 0.3 (cf. figs. 4.10-4.11)", fontsize=9)
        ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.14, top=0.92, wspace=0.28)  # fixed: see _table_maps
    return _save(fig, out / "fig_spectra.png")


def _grid(caption: str, a, fmt: str = "{:.0f}") -> dict:
    """A rho_diff x rho_spec table for the template: its caption and formatted cells (blank where not finite)."""
    return {"caption": caption, "rows": [[fmt.format(v) if np.isfinite(v) else "" for v in row] for row in a]}


def differences_paragraphs(st, led, diag=None, results=None, main: str = "") -> list[str]:
    """One paragraph per remaining difference, each naming its cause, with numbers from the run.

    Parameters
    ----------
    st : Study
        The study.
    led : list of dict
        The ledger.
    diag : dict, optional
        The path-radiance diagnostic.
    results : dict, optional
        Per mode.
    main : str
        The main mode.

    Returns
    -------
    list of str
        HTML paragraphs.
    """
    atm = atm_mod.default()
    m, l_ = st.sc.bands["mwir"], st.sc.bands["lwir"]
    tm, tl = atm.band_mean("tau", m.lo_m, m.hi_m), atm.band_mean("tau", l_.lo_m, l_.hi_m)

    def fac(tab, n):
        r = next(x for x in led if x["table"] == tab)
        return r.get("factor_alone", {}).get(n, float("nan"))

    out = [
        f"<b>Geometry (flat target plane).</b> The thesis images T(x_trg, y_trg) as a plane facing the camera; our "
        f"default is the 3-D cylinder seen at {st.sc.elevation_deg:.2f} deg elevation, which foreshortens the spot by "
        f"cos(el) = {math.cos(math.radians(st.sc.elevation_deg)):.3f} along the axis, so less of its flux falls in the "
        f"hot-spot pixel. Switching to the flat plane alone multiplies the hot-spot SNR by {fac('4.3', 'flat_target'):.3f} "
        f"(InSb 1 ms) and {fac('4.5', 'flat_target'):.3f} (MCT 1 ms).",
        f"<b>Atmospheric transmission.</b> Our LOWTRAN7 band means are {tm:.3f} (3.4-4.2 um) and {tl:.3f} (8.5-12 um); "
        f"the thesis' MODTRAN gave 0.64 and 0.54. Scaling to the thesis' values alone changes the hot-spot SNR by "
        f"{fac('4.3', 'thesis_tau_atm'):.3f} (InSb 1 ms) and {fac('4.5', 'thesis_tau_atm'):.3f} (MCT 1 ms). The path "
        "radiances are not scaled (the thesis quotes no band values for them): this is the main remaining cause at the "
        "background pixel, where the signal is path radiance.",
        f"<b>Background weights (eq. 3.24).</b> The thesis' five weights 0.23/1.11/0.46/1.11/0.23 sr (which follow "
        "bands concentric about the surface normal, see README errata) replace the exact projected solid angles; they "
        f"change the hot-spot SNR by {fac('4.3', 'band_weights'):.4f} (InSb) and {fac('4.5', 'band_weights'):.4f} (MCT) "
        f"at 1 ms, more at the body ({fac('4.9', 'band_weights'):.3f}, MCT 1 ms), where reflection matters.",
        f"<b>Pixel MTF.</b> The thesis applies MTF_det x MTF_samp in eq. 3.30 and also sums over pixels (the footprint "
        f"three times); with it the hot-spot SNR changes by {fac('4.3', 'pixel_mtf'):.3f} (InSb 1 ms), "
        f"{fac('4.5', 'pixel_mtf'):.3f} (MCT 1 ms).",
        f"<b>Dark current.</b> Table 4.1's cutoffs reproduce Table 4.15's dark noise; the effect on SNR is "
        f"{fac('4.3', 'table_cutoffs') - 1:+.1e} (InSb), {fac('4.5', 'table_cutoffs') - 1:+.1e} (MCT): negligible, as "
        "dark noise is far below every other term.",
        "<b>Detector quantum efficiency and noise.</b> Our QE comes from the material models (Varshni InSb, "
        "Hansen-Schmit-Casselman HgCdTe with Kane/Urbach absorption; README), not from a table; Table 4.15's MCT "
        "Johnson noise at 0.125 ms (2207 e-) does not follow eq. 3.43 (2077 e-), and its preamplifier noise rises "
        "with tau where eq. 3.47 falls: we keep the equations. This is what remains in the MCT hot-spot tables.",
        *([_diag_paragraph(diag)] if diag else []),
        "<b>Body and background pixels.</b> The spot's diffraction tails (a 0.6 m aperture's PSF falls as r^-3) "
        "reach far: at the thesis' body pixel (37 pixels from the spot) they add a few per cent, and at its "
        "background pixel they make the background SNR depend on the target's reflectivity, as the thesis itself "
        "observed (its section 4.2.1). In default mode our body pixel is 54 image pixels from the spot, where the "
        "tails add < 1 %, so default-mode body tables are not the thesis' pixel.",
        *([_background_sentence(results, main)] if results else []),
    ]
    return out


def _background_sentence(results, main) -> str:
    """The named background pixels of the main mode and the target's light in them (eps = 1, 1 ms)."""
    parts = []
    for band in ("mwir", "lwir"):
        rows = [r for r in results[main].rows if r["band"] == band and r["pixel"] == "background"
                and abs(r["integration_time_s"] - 1e-3) < 1e-12]
        if not rows:
            continue
        bb = next((r for r in rows if r["rho_spec"] == 0 and r["rho_diff"] == 0), rows[0])
        worst = max(r["target_light_fraction"] for r in rows)
        parts.append(f"{band.upper()} ({bb['row'] + 1},{bb['col'] + 1}): {bb['target_light_fraction']:.2%} at "
                     f"eps = 1, at most {worst:.2%} over the 66 cells")
    chosen = ("chosen by the system PSF: the first pixel on the thesis' diagonal where the target's light is below 1 "
              "% of the path radiance's signal" if not results[main].switches.flat_target else
              "the thesis' own pixel, (92, 92)")
    return (f"<b>Background pixel ({chosen}).</b> The target's light (emitted and reflected, through optics, "
            "turbulence and detector) in it, in this mode's tables (1 ms; 1-based pixels): " + "; ".join(parts) + ".")


def _diag_paragraph(diag) -> str:
    m, l_ = diag["mwir"], diag["lwir"]
    rm, rl = m["hot_spot_ratio_ranges"], l_["hot_spot_ratio_ranges"]
    return ("<b>Path radiance (attribution, not a switch).</b> The thesis does not print its MODTRAN path radiances. "
            f"Scaling ours by {m['path_scale']:.3f} (MWIR) and {l_['path_scale']:.3f} (LWIR) would make the "
            "<code>--thesis</code> background SNR at (0, 0), 1 ms equal the thesis'; with that scale the hot-spot "
            f"cells with eps = 0 (reflection and path only) would be {rm['4.3']['eps_0'][0]:.3f}-{rm['4.3']['eps_0'][1]:.3f} "
            f"(Table 4.3) and {rl['4.5']['eps_0'][0]:.3f}-{rl['4.5']['eps_0'][1]:.3f} (Table 4.5) of the thesis', and the "
            f"cells with eps &gt; 0 {rm['4.3']['eps_pos'][0]:.3f}-{rm['4.3']['eps_pos'][1]:.3f} and "
            f"{rl['4.5']['eps_pos'][0]:.3f}-{rl['4.5']['eps_pos'][1]:.3f}. This scale is not used anywhere else: tuning "
            "an input to the thesis' tables is not a reproduction of its assumptions. At the mirror cell "
            "(rho_s = 1: the target neither emits nor reflects diffusely, so less of its light reaches the "
            f"background pixel) the scale is {m['path_scale_mirror_cell']:.3f} (MWIR) and "
            f"{l_['path_scale_mirror_cell']:.3f} (LWIR): the path radiance's own gap. " + _solar_sentence(m, l_))


def _solar_sentence(m, l_) -> str:
    sm, sl = m.get("solar_noon") or {}, l_.get("solar_noon") or {}
    if "path_factor_band" not in sm:
        return ("The solar scattering of the thesis' stated noon was not computed here "
                f"({sm.get('unavailable', 'LOWTRAN7 unavailable')}).")
    return ("<b>The thesis' stated noon</b> (July 14, 2007, 12:00 PDT, Vandenberg AFB; sun 19.9 deg from the zenith) "
            "adds LOWTRAN7's solar single scattering (IEMSCT 2) to the path radiance: x"
            f"{sm['path_factor_band']:.2f} in the MWIR band and x{sl['path_factor_band']:.4f} in the LWIR "
            "(ledger column <code>+solar_path_radiance</code>). It does not close the gap: it overshoots the MWIR "
            f"one ({m['path_scale_mirror_cell']:.2f}) and leaves the LWIR one ({l_['path_scale_mirror_cell']:.2f}) "
            "untouched, so the thesis' MODTRAN backgrounds held less solar scattering than LOWTRAN7's at its stated "
            "noon in the MWIR, and a larger thermal path radiance in the LWIR.")


def write_html(path: Path, st, results, main: str, led, figs: dict, diag=None, provenance: dict | None = None) -> Path:
    """``report.html`` from the Jinja2 template ``templates/report.html.j2`` (autoescaped; only the differences
    paragraphs, built here with their own markup, are passed as markup): provenance (a visible block, a --quick run
    flagged), named pixels, the ledger, the differences, the figures as data URIs and every table.

    Parameters
    ----------
    path : Path
        ``report.html``.
    st : Study
        The study.
    results : dict of str to ModeResult
        Per mode.
    main : str
        The main mode.
    led : list of dict
        The ledger.
    figs : dict of str to Path
        :func:`figures`.
    diag : dict, optional
        The path-radiance diagnostic.
    provenance : dict, optional
        The run's provenance.

    Returns
    -------
    Path
    """
    import jinja2  # lazy: Jinja2 loads only where it is used

    # lazy: loads NumPy only where it is used
    from mitsuba_ir.analysis.study import RHO_STEPS, TABLES, table_415, thesis_table

    res = results[main]
    prov = provenance or {}
    modes = list(led[0]["ratio"])
    nan = float("nan")
    ledger = [{"table": r["table"], "pixel": r["pixel"], "detector": r["detector"],
               "tau_ms": r["integration_time_s"] * 1e3, "ratios": [r["ratio"][m] for m in modes],
               "product": r.get("product_of_factors", nan), "measured": r.get("measured_factor", nan),
               "closure": r.get("closure", nan)} for r in led]
    pixels = [{"band": band, "name": name, "row": p.row, "col": p.col, "thesis": p.thesis_label, "meaning": p.meaning}
              for band, pix in res.pixels.items() for name, p in pix.items()]
    captions = (("snr_maps", "SNR maps (figs. 4.6-4.7)"), ("tables_hot_spot", "Hot-spot tables: ours, thesis, ratio"),
                ("tables_body", "Body tables: ours, thesis, ratio"),
                ("tables_background", "Background tables: ours, thesis, ratio"),
                ("mtf", "Optical and system MTFs (figs. 3.6, 3.10)"),
                ("spectra", "Spectral radiance per source at the hot spot (figs. 4.10-4.11)"))
    figures_ = [{"alt": alt, "b64": base64.b64encode(Path(figs[key]).read_bytes()).decode()} for key, alt in captions]
    tables = []
    for band, det, tau, pixel in TABLES:
        num, th = thesis_table(band, tau, pixel)
        ours = res.table(band, tau, pixel)
        cap = f"Table {num}: {pixel}, {det}, {tau * 1e3:g} ms"
        tables.append({"num": num, "grids": [_grid(cap + " (ours)", ours), _grid(cap + " (thesis)", th),
                                             _grid(cap + " (ours / thesis)", ours / th, "{:.3f}")]})
    env = jinja2.Environment(loader=jinja2.PackageLoader("mitsuba_ir.report", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    page = env.get_template("report.html.j2").render(
        mode=main, quick=str(prov.get("quick", "")) == "True", provenance=prov, pixels=pixels, modes=modes,
        ledger=ledger, differences=[Markup(p) for p in differences_paragraphs(st, led, diag, results, main)], figures=figures_,
        rho=list(RHO_STEPS), tables=tables, noise=table_415(res))
    return write_text(path, page)
