"""The spectral EXR's two parts (io.spectral_exr): the radiance and the header on the whole frame in part 0, the
layers on their support in part 1; read back bit for bit, part 0 alone what single-part readers see, and
single-part files (earlier versions, a radiance without layers) read as before."""
import numpy as np
import pytest

from mitsuba_ir.io import spectral_exr as S

OpenEXR = pytest.importorskip("OpenEXR")
LAM = np.array([3.5e-6, 3.7e-6, 3.9e-6])


def _image(rng, h=40, w=56, box=(slice(11, 23), slice(30, 41))):
    rad = rng.random((3, h, w)).astype(np.float32)
    layers = {"": rad}
    for name in ("emission", "diffuse"):
        cube = np.zeros((3, h, w), np.float32)
        cube[(slice(None),) + box] = rng.random((3, box[0].stop - box[0].start, box[1].stop - box[1].start)) + 0.1
        layers[name] = cube
    layers["diffuse"][1, box[0].start, box[1].stop - 1] = -2.5  # a negative value at the support's corner
    alpha = np.zeros((h, w), np.float32)
    alpha[box] = 1.0
    return S.SpectralImage(LAM, layers, {"A": alpha}, {"mitsubaIR.range_m": 15794.0, "mitsubaIR.tauAtm": [0.5, 0.6]})


def test_layers_go_to_their_own_part_on_their_support_and_read_back_bit_for_bit(tmp_path):
    img = _image(np.random.default_rng(3))
    p = img.write(tmp_path / "a.exr")
    f = OpenEXR.File(str(p))
    assert [q.name() for q in f.parts] == [S.RADIANCE_PART, S.LAYERS_PART]
    part0, part1 = f.parts
    assert sorted(part0.channels) == sorted([S.channel_name(x) for x in LAM] + ["A"])
    assert sorted(part1.channels) == sorted(S.channel_name(x, n) for x in LAM for n in ("emission", "diffuse"))
    lo, hi = (np.asarray(v) for v in part1.header["dataWindow"])
    assert lo.tolist() == [30, 11] and hi.tolist() == [40, 22]  # (x, y), inclusive: the box
    assert part0.header["mitsubaIR.range_m"] == pytest.approx(15794.0)
    back = S.read(p)
    assert set(back.layers) == set(img.layers)
    for k in img.layers:
        np.testing.assert_array_equal(back.layers[k], img.layers[k])
    np.testing.assert_array_equal(back.extra["A"], img.extra["A"])
    assert back.attrs["mitsubaIR.range_m"] == pytest.approx(15794.0)
    assert back.attrs["mitsubaIR.tauAtm"] == pytest.approx([0.5, 0.6], rel=1e-7)  # float32 in the file
    assert "name" not in back.attrs and "chunkCount" not in back.attrs


def test_support_is_the_smallest_rectangle_outside_which_all_are_zero():
    a = np.zeros((7, 9))
    b = np.zeros((7, 9))
    assert S.support([a, b]) == ((0, 1), (0, 1))  # all zero: one pixel
    a[2, 3] = 1.0
    b[5, 1] = -1e-30
    assert S.support([a, b]) == ((2, 6), (1, 4))
    a[6, 8] = np.float32(1e-45)  # the smallest float32 is not zero
    assert S.support([a, b]) == ((2, 7), (1, 9))


def test_an_all_zero_layer_and_a_radiance_alone(tmp_path):
    rng = np.random.default_rng(4)
    rad = rng.random((3, 6, 5)).astype(np.float32)
    p = S.SpectralImage(LAM, {"": rad, "solar": np.zeros_like(rad)}, {}, {}).write(tmp_path / "z.exr")
    back = S.read(p)
    np.testing.assert_array_equal(back.layers["solar"], 0.0)
    np.testing.assert_array_equal(back.radiance, rad)
    q = S.SpectralImage(LAM, {"": rad}, {}, {}).write(tmp_path / "r.exr")
    assert len(OpenEXR.File(str(q)).parts) == 1  # no layers: one part, as before
    np.testing.assert_array_equal(S.read(q).radiance, rad)


def test_a_single_part_file_with_layers_still_reads(tmp_path):
    """Files written before the two parts: every channel in one part on the whole frame."""
    img = _image(np.random.default_rng(5))
    chans = {S.channel_name(x, n or None): np.ascontiguousarray(img.layers[n][k]) for n in img.layers
             for k, x in enumerate(LAM)} | {"A": img.extra["A"]}
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, "spectralLayoutVersion": "1.0",
           "emissiveUnits": S.EMISSIVE_UNITS, "mitsubaIR.range_m": 15794.0}
    OpenEXR.File(hdr, chans).write(str(tmp_path / "old.exr"))
    back = S.read(tmp_path / "old.exr")
    for k in img.layers:
        np.testing.assert_array_equal(back.layers[k], img.layers[k])


def test_a_layers_part_beyond_the_frame_is_refused(tmp_path):
    img = _image(np.random.default_rng(6))
    p = img.write(tmp_path / "a.exr")
    f = OpenEXR.File(str(p))
    h0, h1 = dict(f.parts[0].header), dict(f.parts[1].header)
    c0 = {n: np.asarray(c.pixels) for n, c in f.parts[0].channels.items()}
    c1 = {n: np.asarray(c.pixels) for n, c in f.parts[1].channels.items()}
    lo, hi = (np.asarray(v, np.int32) for v in h1["dataWindow"])
    h1["dataWindow"] = (lo + np.int32(30), hi + np.int32(30))  # past the 56 columns
    for k in ("name", "chunkCount"):
        h0.pop(k, None)
        h1.pop(k, None)
    OpenEXR.File([OpenEXR.Part(h0, c0, "radiance"), OpenEXR.Part(h1, c1, "layers")]).write(str(tmp_path / "b.exr"))
    with pytest.raises(S.SpectralExrError, match="b.exr: part 'layers' has a dataWindow outside the radiance's frame"):
        S.read(tmp_path / "b.exr")


def test_a_windowed_layer_reads_as_its_whole_frame_and_is_written_on_its_window(tmp_path):
    """windowed_layer + lazy_layers (how the renderer keeps its target layers): the layer read is the whole frame,
    zero outside the window; written, part 1's dataWindow is the windows' union (no frame of zeros scanned: an
    all-zero layer's window counts) and the file reads
    back bit for bit; empty windows write one zero pixel; a cube that does not fill its window is refused."""
    rng = np.random.default_rng(7)
    rad = rng.random((3, 30, 40)).astype(np.float32)
    crop = rng.random((3, 5, 9)).astype(np.float32)
    layers = S.lazy_layers({"": rad, "emission": S.windowed_layer(crop, slice(10, 15), slice(20, 29), (30, 40)),
                            "diffuse": S.windowed_layer(np.zeros((3, 7, 11)), slice(8, 15), slice(18, 29), (30, 40))})
    img = S.SpectralImage(LAM, layers, {}, {})
    full = np.zeros((3, 30, 40), np.float32)
    full[:, 10:15, 20:29] = crop
    p = img.write(tmp_path / "w.exr")  # before any layer is read: written from the windows
    assert img.layers.windows("emission") is not None
    lo, hi = (np.asarray(v) for v in OpenEXR.File(str(p)).parts[1].header["dataWindow"])
    assert lo.tolist() == [18, 8] and hi.tolist() == [28, 14]  # the windows' union (a scan would find 20, 10)
    np.testing.assert_array_equal(img.layers["emission"], full)
    assert img.layers.windows("emission") is None  # stacked now
    back = S.read(p)
    np.testing.assert_array_equal(back.layers["emission"], full)
    np.testing.assert_array_equal(back.layers["diffuse"], 0.0)
    np.testing.assert_array_equal(back.radiance, rad)
    empty = S.lazy_layers({"": rad, "solar": S.windowed_layer(np.zeros((3, 0, 0)), slice(0, 0), slice(0, 0), (30, 40))})
    q = S.SpectralImage(LAM, empty, {}, {}).write(tmp_path / "e.exr")
    np.testing.assert_array_equal(S.read(q).layers["solar"], 0.0)
    with pytest.raises(S.SpectralExrError, match=r"does not fill rows 10:15, columns 20:29 of a 30 x 40 frame"):
        S.windowed_layer(crop[:, :4], slice(10, 15), slice(20, 29), (30, 40))


def test_a_region_of_a_windowed_layer_is_the_whole_frames_slice_and_stacks_nothing():
    """_Layers.region: any rectangle (inside, overlapping, beyond or off the window) equals the stacked frame's slice,
    and the layer stays in its windows (no whole frame made and kept); a stacked or a plain cube gives its slice."""
    rng = np.random.default_rng(11)
    crop = rng.random((3, 5, 9)).astype(np.float32)
    layers = S.lazy_layers({"emission": S.windowed_layer(crop, slice(10, 15), slice(20, 29), (30, 40)),
                            "plain": rng.random((3, 30, 40)).astype(np.float32)})
    full = np.zeros((3, 30, 40), np.float32)
    full[:, 10:15, 20:29] = crop
    for rows, cols in ((slice(10, 15), slice(20, 29)), (slice(8, 17), slice(18, 31)), (slice(12, 14), slice(22, 25)),
                       (slice(0, 11), slice(0, 21)), (slice(0, 5), slice(0, 5)), (slice(14, 30), slice(28, 40)),
                       (slice(10, 15), slice(30, 40)), (slice(20, 30), slice(20, 29))):  # beyond it on one axis
        got = layers.region("emission", rows, cols)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, full[:, rows, cols])
        np.testing.assert_array_equal(layers.region("plain", rows, cols), layers["plain"][:, rows, cols])
    assert layers.windows("emission") is not None
    layers["emission"]  # stacked: the region from the cube now
    np.testing.assert_array_equal(layers.region("emission", slice(8, 17), slice(18, 31)), full[:, 8:17, 18:31])


def test_a_zstd_file_reads_back_bit_for_bit_and_an_unknown_compression_is_refused(tmp_path):
    img = _image(np.random.default_rng(4))
    p = img.write(tmp_path / "z.exr", compression="zstd")
    f = OpenEXR.File(str(p))
    assert [q.header["compression"] for q in f.parts] == [OpenEXR.ZSTD_COMPRESSION] * 2
    back = S.read(p)
    for k in img.layers:
        np.testing.assert_array_equal(back.layers[k], img.layers[k])
    np.testing.assert_array_equal(back.extra["A"], img.extra["A"])
    assert OpenEXR.File(str(img.write(tmp_path / "d.exr"))).parts[0].header["compression"] == OpenEXR.ZIP_COMPRESSION
    with pytest.raises(S.SpectralExrError, match="compression must be one of zip, zstd, got 'piz'"):
        img.write(tmp_path / "x.exr", compression="piz")
    assert not (tmp_path / "x.exr").exists()
