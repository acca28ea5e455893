"""The figures and numbers of docs/real_camera.md: the EMVA 1288 characterisation of the ``mwir_insb_14bit``
preset (photon transfer curve, residual non-uniformity), its NETD against the analytic value, a frame of the
default MWIR engagement raw / after NUC / on the display, and the hot spot through a moving line of sight (smear,
jitter from a PSD, a rolling shutter).

Run from the repository root:  .venv/bin/python benchmarks/real_camera_docs.py
"""
import dataclasses
import json
from pathlib import Path

from mitsuba_ir.analysis.characterize import camera_for, characterize, netd_curve
from mitsuba_ir.camera.pipeline import run_camera
from mitsuba_ir.config.motion import Motion
from mitsuba_ir.config.readout import preset
from mitsuba_ir.config.scenario import DEFAULT
from mitsuba_ir.render.core import render_scene
from mitsuba_ir.report.camera import motion_figure
from mitsuba_ir.report.characterize import frames_figure, netd_figure, ptc_figure, residual_figure

DOCS = Path("docs")


def main() -> None:
    p = preset("mwir_insb_14bit")
    sc = dataclasses.replace(DEFAULT, **p.scenario)
    cam = camera_for("insb", 1e-3, sc, p.readout)
    c = characterize(cam)
    c.settings["nuc_temperatures_k"] = list(p.readout.nuc_temperatures_k)
    ptc_figure(c, DOCS / "real_camera_ptc.png")
    residual_figure(c, DOCS / "real_camera_residual.png")
    curve = netd_curve(cam, [260, 280, 300, 320, 340, 360])
    netd_figure(curve, DOCS / "real_camera_netd.png", "NETD of mwir_insb_14bit at 1 ms: measured against analytic")
    img = render_scene("mitsuba_ir/scene/shipped/detec_mwir.xml").image
    res = run_camera(img, "insb", 1e-3, scenario=sc, readout=p.readout, output_level="dn")
    frames_figure(res, DOCS / "real_camera_frames.png", title="the default MWIR engagement through mwir_insb_14bit")
    psd = Motion(jitter_psd_hz=(0.0, 1000.0, 3000.0), jitter_psd_rad2_hz=(5e-14, 5e-14, 0.0), source="flat to 1 kHz")
    moving = {"still": None, "smear: 50 mrad/s along x (12 px)": Motion((5e-2, 0.0)),
              "jitter PSD: 8.7 urad rms within 1 ms": psd,
              "rolling shutter: 20 mrad/s, 200 us/row": Motion((2e-2, 0.0), row_time_s=2e-4)}
    motion_figure({k: run_camera(img, "insb", 1e-3, motion=m) for k, m in moving.items()},
                  DOCS / "real_camera_motion.png", title="the MWIR hot spot, 1 ms, a moving line of sight")
    print(json.dumps({"given": c.given, "measured": c.measured, "netd": curve}, indent=1, default=float))


if __name__ == "__main__":
    main()
