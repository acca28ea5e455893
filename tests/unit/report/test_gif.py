"""The sequence's GIF: every frame through the display's AGC on one scale (a hotter frame looks brighter), the
colour map's brightness rising with the display count, read back from the file."""
from __future__ import annotations

import numpy as np
import pytest

from mitsuba_ir.report.sequence import write_gif


def _cube(n=5):
    cube = np.full((n, 20, 30), 100.0)
    for i in range(n):
        cube[i, 6:14, 10:20] = 1000.0 + 300.0 * i  # a target heating up
    return cube


@pytest.mark.parametrize("mode", ["linear", "plateau"])
def test_gif_frames_brighten_with_the_target_on_one_scale(tmp_path, mode):
    from PIL import Image, ImageSequence

    cube, scale = _cube(), 6
    p = write_gif(tmp_path / "f.gif", cube, np.arange(5) * 0.1, "test [e-]", mode, scale=scale)
    frames = [np.asarray(f.convert("L"), float) for f in ImageSequence.Iterator(Image.open(p))]
    assert len(frames) == len(cube)
    top, pad = 26, 10  # write_gif's layout: the image pasted at (pad, top)
    target = [f[top + 10 * scale, pad + 15 * scale] for f in frames]
    background = [f[top + 2 * scale, pad + 2 * scale] for f in frames]
    assert all(np.diff(target) > 0), target  # brighter as it heats: one scale, not each frame stretched
    assert np.ptp(background) < 3 and background[0] < target[0]  # the background stays where it is, below
