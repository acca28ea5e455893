"""The render's convexity check (kernel.inspect.is_closed_convex, NumPy only) against trimesh's, on convex,
concave, open, disconnected, inverted and seamed meshes."""
import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from mitsuba_ir.kernel.inspect import is_closed_convex  # noqa: E402
from mitsuba_ir.scene.geometry import cylinder  # noqa: E402


def _trimesh_says(m) -> bool:
    mm = trimesh.Trimesh(m.vertices, m.faces, process=True)
    mm.merge_vertices()
    return bool(mm.is_convex)


def _cases():
    box = trimesh.creation.box()
    sphere = trimesh.creation.icosphere(3)
    dented = sphere.vertices.copy()
    dented[0] *= 0.9  # one vertex pushed in by 10 %
    bumped = sphere.vertices.copy()
    bumped[0] *= 1.01  # one vertex pushed out by 1 %: a concave ring of edges around it (0.1 % stays convex)
    return {"shipped cylinder (UV seam, caps)": (cylinder(0.5, 11.5, 256), True),
            "open cylinder": (cylinder(0.5, 3.0, 64, caps=False), False),
            "box": (box, True), "icosphere": (sphere, True), "capsule": (trimesh.creation.capsule(2, 0.5), True),
            "cone": (trimesh.creation.cone(1, 2), True),
            "torus": (trimesh.creation.torus(1.0, 0.3), False), "annulus": (trimesh.creation.annulus(0.3, 1.0, 1.0), False),
            "two boxes": (trimesh.util.concatenate([box, box.copy().apply_translation([3, 0, 0])]), False),
            "inward normals": (trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False), False),
            "dented sphere": (trimesh.Trimesh(dented, sphere.faces, process=False), False),
            "bumped sphere": (trimesh.Trimesh(bumped, sphere.faces, process=False), False),
            "box with a shallow dent": (_dented_box(1e-3), False)}


def _dented_box(depth: float):
    """A unit box whose top face has a centre vertex pushed in by ``depth`` (of its 1 m size): concave."""
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    c = len(v)
    v = np.vstack([v, [0.5, 0.5, 1.0 - depth]])
    top = [2 * 2 * 0 + 1, 2 * 2 * 1 + 1, 2 * 2 * 1 + 2 + 1, 2 * 2 * 0 + 2 + 1]  # (0,0,1) (1,0,1) (1,1,1) (0,1,1)
    faces = [[top[i], top[(i + 1) % 4], c] for i in range(4)]
    faces += [[0, 2, 6], [0, 6, 4], [0, 4, 5], [0, 5, 1], [0, 1, 3], [0, 3, 2],
              [4, 6, 7], [4, 7, 5], [2, 3, 7], [2, 7, 6]]
    return trimesh.Trimesh(v, np.array(faces), process=False)


@pytest.mark.parametrize("name", list(_cases()))
def test_convexity_agrees_with_trimesh(name):
    mesh, expected = _cases()[name]
    assert _trimesh_says(mesh) == expected  # the independent verdict
    assert is_closed_convex(mesh.vertices, mesh.faces) == expected


def test_degenerate_inputs_are_not_convex():
    assert not is_closed_convex(np.zeros((3, 3)), np.array([[0, 1, 2]]))
    box = trimesh.creation.box()
    assert not is_closed_convex(box.vertices, box.faces[:-1])  # a face removed: open
    assert not is_closed_convex(np.full((8, 3), np.nan), box.faces)


def test_host_arrays_for_dr_jit_are_aligned_copies():
    """kernel.hostmem.host_array: the values and shape of its input, float32, on a 64-byte boundary whatever
    NumPy's own placement (an unaligned view of a buffer in, an aligned copy out)."""
    from mitsuba_ir.kernel.hostmem import ALIGN_BYTES, host_array

    buf = np.arange(4100, dtype=np.float32)
    for off in range(4):
        x = buf[off:off + 4096]
        a = host_array(x)
        assert a.ctypes.data % ALIGN_BYTES == 0 and a.dtype == np.float32 and a.flags.c_contiguous
        assert np.array_equal(a, x) and not np.shares_memory(a, x)
    m = host_array(np.ones((3, 5), float)[:, ::2])
    assert m.shape == (3, 3) and m.ctypes.data % ALIGN_BYTES == 0
