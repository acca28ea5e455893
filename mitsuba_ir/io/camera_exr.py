"""The camera EXR: the camera stage's results on the FPA grid (Table 4.2 outputs), written and read back.

Layers (float32, FPA grid unless noted): ``signal_e`` [e-], ``photon_flux`` [photons/s], ``noise.<term>`` [e-] for
the seven terms and ``noise.total``, ``snr``, ``frame`` [e-] (noisy frame, clipped at the full well), ``saturated``
(1 where the mean charge reaches the full well, else 0); the render-grid band irradiance goes to a second file
``<out>_irradiance.exr`` [W/m^2] because it has another size.  Header: the result's
:class:`~mitsuba_ir.io.header.CameraHeader` (``mitsubaIR.<field>``: detector, integration_time_s, alignment, band,
full_well_e, saturated_pixels, ...).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output, openexr, require_finite
from mitsuba_ir.io.header import CameraHeader, HeaderError
from mitsuba_ir.io.provenance import provenance


class CameraExrError(ValueError):
    """A camera EXR that cannot be read (one line naming the file)."""


def write_camera_exr(res, out: Path) -> list[Path]:
    """Write a camera result (a :class:`mitsuba_ir.camera.pipeline.CameraResult`) as ``out`` and
    ``<out>_irradiance.exr`` (and a real array's ``<out>_fpn.exr``: :func:`fixed_pattern_channels`), atomically;
    every channel finite. The ``frame`` channel holds the result's output level (its header says which): digital
    codes as 32-bit unsigned integers, the rest float32.

    Parameters
    ----------
    res : CameraResult
        The camera's result.
    out : Path
        The camera EXR.

    Returns
    -------
    list of Path
        ``out`` and its side files.
    """
    OpenEXR = openexr()

    out = Path(out)
    ch = {"signal_e": res.signal_e, "photon_flux": res.photon_flux, "snr": res.snr, "frame": res.level_frame}
    if res.output_level != "electrons":
        ch["frame_e"] = res.frame
    if res.dn_raw is not None:  # a real array: its raw codes (and in `frame` the level asked for)
        ch["dn_raw"] = res.dn_raw
    if res.saturated is not None:
        ch["saturated"] = res.saturated.astype(np.float32)  # 1 where the mean charge reaches the full well
    ch.update({f"noise.{k}": v for k, v in res.noise.items()})
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, **res.header.to_attrs()}
    hdr.update({f"mitsubaIR.provenance.{k}": v for k, v in provenance().items()})
    written = []
    sides = [(irradiance_path(out), {"irradiance_W_m-2": res.irradiance_w_m2})]
    if res.fixed_pattern is not None:
        sides.append((fixed_pattern_path(out), fixed_pattern_channels(res)))
    for path, chans in ((out, ch), *sides):
        data = {k: _channel(k, v, res) for k, v in chans.items()}
        for k, v in data.items():
            require_finite(f"{path}: channel {k}", v)
        with atomic_output(path, ".exr") as tmp:
            OpenEXR.File(dict(hdr), data).write(str(tmp))
        written.append(path)
    return written


def _channel(name: str, v, res) -> np.ndarray:
    """A channel's pixels: digital codes as 32-bit unsigned integers (exact for any ADC), the rest float32."""
    digital = name == "dn_raw" or (name == "frame" and res.output_level in ("dn", "display"))
    return np.ascontiguousarray(v, np.uint32 if digital else np.float32)


def fixed_pattern_path(out: Path) -> Path:
    """The side output ``<out>_fpn.exr``: a real array's fixed-pattern maps and its NUC.

    Parameters
    ----------
    out : Path
        The camera EXR.

    Returns
    -------
    Path
    """
    return Path(out).with_name(Path(out).stem + "_fpn.exr")


def fixed_pattern_channels(res) -> dict:
    """The fixed pattern's maps (``gain`` [1], ``offset_e`` [e-], ``beta`` [1], ``dead``, ``hot``, ``stuck`` [0/1],
    ``stuck_dn`` [DN]) and the NUC's (``nuc.gain`` [1], ``nuc.offset_dn`` [DN], ``nuc.bad`` [0/1]) where there is
    one.

    Parameters
    ----------
    res : CameraResult
        A real array's result.

    Returns
    -------
    dict of str to ndarray
        [each map's unit].
    """
    fp = res.fixed_pattern
    ch = {"gain": fp.gain, "offset_e": fp.offset_e, "beta": fp.beta, "dead": fp.dead.astype(np.float32),
          "hot": fp.hot.astype(np.float32), "stuck": fp.stuck.astype(np.float32), "stuck_dn": fp.stuck_dn}
    if res.nuc is not None:
        ch.update({"nuc.gain": res.nuc.gain, "nuc.offset_dn": res.nuc.offset_dn,
                   "nuc.bad": res.nuc.bad.astype(np.float32)})
    return ch


def write_window_exr(path: Path, channels: dict, header: CameraHeader) -> Path:
    """One camera frame on a window of FPA pixels as an EXR (the camera EXR's channel names and its header:
    ``header``'s fields, the provenance), atomically; every channel finite. Readable with :func:`read_camera_exr`.

    Parameters
    ----------
    path : Path
        The EXR.
    channels : dict of str to ndarray
        The channels (the camera EXR's names) [each channel's unit].
    header : CameraHeader
        The header.

    Returns
    -------
    Path
        ``path``.
    """
    OpenEXR = openexr()
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, **header.to_attrs()}
    hdr.update({f"mitsubaIR.provenance.{k}": v for k, v in provenance().items()})
    data = {k: np.ascontiguousarray(v, np.float32) for k, v in channels.items()}
    for k, v in data.items():
        require_finite(f"{path}: channel {k}", v)
    with atomic_output(Path(path), ".exr") as tmp:
        OpenEXR.File(hdr, data).write(str(tmp))
    return Path(path)


def irradiance_path(out: Path) -> Path:
    """The side output ``<out>_irradiance.exr`` of :func:`write_camera_exr`.

    Parameters
    ----------
    out : Path
        The camera EXR.

    Returns
    -------
    Path
    """
    out = Path(out)
    return out.with_name(out.stem + "_irradiance.exr")


def read_camera_exr(path) -> tuple[dict, CameraHeader]:
    """({channel: float64 array}, its :class:`~mitsuba_ir.io.header.CameraHeader`) of a camera EXR.  The header is
    copied while the file is open: an OpenEXR header is empty after its ``with`` block (which once let a 1 ms frame
    be read as 0.125 ms). Raises :class:`CameraExrError` naming the file and, for the header, the attribute.

    Parameters
    ----------
    path : path-like
        The camera EXR.

    Returns
    -------
    channels : dict of str to ndarray
        float64, in the channels' units (electrons [e-], SNR [1]).
    header : CameraHeader
    """
    OpenEXR = openexr()

    try:
        with OpenEXR.File(str(path)) as f:
            header = dict(f.header())
            channels = {k: np.asarray(v.pixels, float) for k, v in f.channels().items()}
    except Exception as exc:
        raise CameraExrError(f"{path}: cannot read it as an EXR ({exc})") from None
    try:
        return channels, CameraHeader.from_attrs(header, str(path))
    except HeaderError as exc:
        raise CameraExrError(str(exc)) from None
