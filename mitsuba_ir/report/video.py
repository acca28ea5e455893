"""An MP4 video of a frame sequence (H.264 through imageio-ffmpeg's bundled ffmpeg), each frame through the display's
AGC on one scale for the whole sequence (:func:`mitsuba_ir.camera.display.display_scale`: a linear AGC with tail
rejection or plateau equalisation, computed over every frame together, so that a hotter frame looks hotter); the
radiometric frames stay the data (``sequence.nc``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitsuba_ir.camera.display import display_scale
from mitsuba_ir.io.files import atomic_output
from mitsuba_ir.io.optional import require

#: H.264's macro block: frames are padded to a multiple of it
MACRO_BLOCK = 16


def display_frames(cube, mode: str = "linear", scale: int = 4, tail_percent: float = 0.5) -> np.ndarray:
    """The sequence's 8-bit display frames: one AGC scale for all (:func:`~mitsuba_ir.camera.display.display_scale`),
    ``scale`` x nearest-neighbour, padded to whole macro blocks.

    Parameters
    ----------
    cube : ndarray, shape (n, h, w)
        The frames [e- or DN].
    mode : str
        The AGC: ``linear`` (tail rejection) or ``plateau`` (plateau histogram equalisation).
    scale : int
        Magnification [1].
    tail_percent : float
        ``linear``: share of the sequence's pixel values clipped at each end [%].

    Returns
    -------
    ndarray of uint8, shape (n, H, W)
    """
    a = np.asarray(cube, np.float64)
    frames = display_scale(a, mode, tail_percent=tail_percent).apply(a)
    frames = np.repeat(np.repeat(frames, scale, axis=1), scale, axis=2)
    n, h, w = frames.shape
    ph, pw = -h % MACRO_BLOCK, -w % MACRO_BLOCK
    return np.pad(frames, ((0, 0), (0, ph), (0, pw)))


def write_mp4(path: Path, cube, fps: float = 10.0, scale: int = 4, mode: str = "linear") -> Path:
    """Write ``cube`` as an MP4 (H.264, grey), atomically.

    Parameters
    ----------
    path : Path
        The MP4.
    cube : ndarray, shape (n, h, w)
        The frames [e- or DN].
    fps : float
        Frames per second of the video [s-1].
    scale : int
        Magnification [1].
    mode : str
        The AGC (:func:`display_frames`).

    Returns
    -------
    Path
    """
    ffmpeg = require("imageio_ffmpeg", "an MP4 of a sequence")
    frames = display_frames(cube, mode, scale=scale)
    n, h, w = frames.shape
    with atomic_output(path, ".mp4") as tmp:
        writer = ffmpeg.write_frames(str(tmp), (w, h), pix_fmt_in="gray", pix_fmt_out="yuv420p", fps=float(fps),
                                     codec="libx264", macro_block_size=MACRO_BLOCK, ffmpeg_log_level="error")
        writer.send(None)
        for f in frames:
            writer.send(np.ascontiguousarray(f).tobytes())
        writer.close()
    return Path(path)
