"""The missile mesh's UV layout (mitsuba_ir.physics.mesh_uv), one definition for the mesh, the heating texture and the
sequences' lookup: the mesh's own UVs are the layout's, the facing line is the texture's first column, and the
bilinear lookup is exact on a linear field."""
import math

import numpy as np
import pytest

from mitsuba_ir.physics import mesh_uv as UV


@pytest.mark.parametrize("segments", [16, 2048])
def test_the_meshs_own_uvs_are_the_layouts(segments):
    from mitsuba_ir.scene.geometry import cylinder

    L, h = 11.5, 2.0
    mesh = cylinder(0.5, L, segments, caps=False, phase_rad=UV.seam_phase_rad(segments))
    V = np.asarray(mesh.vertices) + [0.0, 0.0, 0.5 * L - h]  # as the scene builder places it: spot centre at z = 0
    u, v = UV.uv_of_points(V, L, h, segments)
    uv = np.asarray(mesh.visual.uv)
    np.testing.assert_allclose(np.cos(2 * math.pi * u), np.cos(2 * math.pi * uv[:, 0]), atol=1e-9)  # u mod 1
    np.testing.assert_allclose(np.sin(2 * math.pi * u), np.sin(2 * math.pi * uv[:, 0]), atol=1e-9)
    np.testing.assert_allclose(v, uv[:, 1], atol=1e-12)
    # the seam is half a facet past the line facing the observer (-Y), which runs along the middle of the last facet
    assert UV.azimuth_from_facing(0.0, segments) == pytest.approx(math.pi / segments)
    facing = np.array([[0.0, -0.5, 0.0]])
    assert UV.uv_of_points(facing, L, h, segments)[0][0] == pytest.approx(1 - 0.5 / segments)


def test_texel_coordinates_and_the_bilinear_lookup():
    tex = np.add.outer(3.0 * np.arange(5), 2.0 * np.arange(7))  # linear in row and column
    rows, cols = UV.texel_coordinates(UV.texel_centres(7)[[0, 3, 6]], UV.texel_centres(5)[[0, 2, 4]], tex.shape)
    np.testing.assert_allclose(rows, [0, 2, 4])
    np.testing.assert_allclose(cols, [0, 3, 6])
    r, c = np.array([0.25, 1.5, 3.9]), np.array([0.5, 2.75, 5.1])
    np.testing.assert_allclose(UV.bilinear(tex, r, c), 3 * r + 2 * c, rtol=1e-12)
    assert UV.bilinear(tex, np.array([-3.0]), np.array([99.0]))[0] == tex[0, -1]  # clamped at the edges


def test_the_heating_texture_reads_the_grid_at_the_layouts_azimuths():
    """A field that varies around as cos(azimuth from the facing line) becomes a texture whose columns hold it at
    the layout's column azimuths (the grid's periodic interpolation)."""
    from mitsuba_ir.physics import heating as H

    g = H.ShellGrid.cylinder(0.5, 0.4, 0.01)
    skin = H.Skin(material=H.MATERIALS["al2024-t3"], thickness_m=2e-3, emissivity=0.5)
    res = H.solve(g, skin, H.Beam(0.0, 0.1), 0.1, 0.1)
    res.T[-1] = 300.0 + 10 * np.cos(g.x_m / g.radius_m)[None, :]
    tex = H.texture(res, -1, 11.5, 2.0, 64, outside_k=300.0)
    phi = UV.azimuth_from_facing(UV.texel_centres(tex.shape[1]), 64)
    row = int(round(2.0 / 11.5 * tex.shape[0]))  # the spot's height
    np.testing.assert_allclose(tex[row], 300.0 + 10 * np.cos(phi), atol=0.02)
