"""Spectral OpenEXR files in the layout of Fichet, Pacanowski and Wilkie (JCGT 10(3), 2021).

Emissive channels are named ``S0.<wavelength>nm`` with a comma as the decimal
separator (``S0.3425,000000nm``); other layers prefix the same names
(``emission.S0.3425,000000nm``).  The header carries
``spectralLayoutVersion = "1.0"`` and ``emissiveUnits``.  Files are read and
written with the ``OpenEXR`` package, which keeps channel names whole
(``mi.Bitmap`` splits them at the last dot).

:class:`SpectralImage` holds wavelengths in **metres** (SI); names carry nm.
Writing goes to a temporary file that is renamed at the end, so a failure never
leaves a half-written EXR.

A file with layers beyond the radiance has two parts (OpenEXR multi-part): part 0,
``radiance``, holds the ``S0`` channels, the other channels (``A``) and the header,
on the whole frame, as a single-part file would (``mi.Bitmap``, OpenImageIO and
colour-science read part 0); part 1, ``layers``, holds the layers on the smallest
rectangle (its ``dataWindow``) outside which every one of them is exactly zero (the
target's contributions: 2 % of a default frame, whose ZIP write and read of zeros
were three quarters of the file's cost). :func:`read` puts them back on the whole
frame, zero outside; it reads single-part files of either kind as well.
"""
from __future__ import annotations

import re
from collections.abc import MutableMapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mitsuba_ir.io.files import atomic_output, openexr, require_finite
from mitsuba_ir.io.header import RenderHeader
from mitsuba_ir.io.optional import require

#: the layout's string for emissive spectra (Fichet et al. 2021): spectral radiance per wavelength, the
#: wavelength in the channel names in nm.  Our values are W/(m^2 sr nm); ``mitsubaIR.radianceUnits`` says so
#: explicitly (the authors' reference tool warns on any other emissiveUnits string and substitutes its own).
EMISSIVE_UNITS = "W.m^-2.sr^-1"
RADIANCE_UNITS = "W.m^-2.sr^-1.nm^-1 (spectral radiance per nm of wavelength; the Python API works per m)"
#: per-bin arrays are stored as one float attribute per element, NAME.0, NAME.1, ... (readable by every EXR
#: reader; mi.Bitmap and others drop OpenEXR's floatvector type) and reassembled by :func:`read`
_INDEX_RE = re.compile(r"^(?P<name>.+)\.(?P<i>\d+)$")
_CH_RE = re.compile(r"^(?:(?P<layer>.+)\.)?S0\.(?P<int>\d+),(?P<frac>\d+)nm$")
#: the parts' names of a file with layers (module docstring)
RADIANCE_PART, LAYERS_PART = "radiance", "layers"


class SpectralExrError(ValueError):
    """A file that is not a spectral EXR of this layout (message names the file)."""


def channel_name(wavelength_m: float, layer: str | None = None) -> str:
    """``[layer.]S0.<nm with comma, 6 decimals>nm`` for a wavelength in metres.

    Parameters
    ----------
    wavelength_m : float
        The bin's wavelength [m].
    layer : str, optional
        The layer.

    Returns
    -------
    str
    """
    s = f"{wavelength_m * 1e9:.6f}".replace(".", ",")
    return (f"{layer}." if layer else "") + f"S0.{s}nm"


def parse_channel(name: str):
    """(layer or None, wavelength [m]) of a spectral channel name, or None if not spectral.

    Parameters
    ----------
    name : str
        A channel name.

    Returns
    -------
    tuple or None
        (layer or None, wavelength [m]).
    """
    m = _CH_RE.match(name)
    if not m:
        return None
    return m.group("layer"), float(f"{m.group('int')}.{m.group('frac')}") * 1e-9


@dataclass(frozen=True)
class _Window:
    """A channel of a later part: its ``pixels`` on rows and columns of a frame of ``shape``, zero elsewhere."""

    pixels: np.ndarray
    rows: slice
    cols: slice
    shape: tuple

    def full(self) -> np.ndarray:
        """The channel on the whole frame (H, W) float32."""
        a = np.zeros(self.shape, np.float32)
        a[self.rows, self.cols] = self.pixels
        return a


class _Layers(MutableMapping):
    """{layer name: (K, H, W) float32 cube}, each cube stacked from its channels on first access (the camera
    needs S0 and the emission layer of the five a render writes: a 64 MB copy saved per layer not read)."""

    def __init__(self, parts: dict):
        self._parts = dict(parts)  # name -> list of (H, W) channels in wavelength order, or a stacked cube

    def __getitem__(self, name):
        v = self._parts[name]
        if isinstance(v, list):
            if all(isinstance(c, _Window) for c in v):  # a layers part's channels: one zero cube, the windows filled
                cube = np.zeros((len(v),) + v[0].shape, np.float32)
                for k, c in enumerate(v):
                    cube[k, c.rows, c.cols] = c.pixels
            else:
                cube = np.stack([c.full() if isinstance(c, _Window) else c for c in v])
            v = self._parts[name] = cube
        return v

    def __setitem__(self, name, cube):
        self._parts[name] = cube

    def __delitem__(self, name):
        del self._parts[name]

    def __iter__(self):
        return iter(self._parts)

    def region(self, name, rows: slice, cols: slice) -> np.ndarray:
        """(K, h, w) float32 of layer ``name`` on ``rows``, ``cols`` (slices with a start and a stop): from its
        windows while it has not been stacked (no whole frame made and kept), else from the cube.

        Parameters
        ----------
        name : str
            The layer.
        rows, cols : slice
            The region [px].

        Returns
        -------
        ndarray, shape (K, h, w)
        """
        win = self.windows(name)
        if win is None:
            return np.asarray(self[name])[:, rows, cols]
        out = np.zeros((len(win), rows.stop - rows.start, cols.stop - cols.start), np.float32)
        for k, c in enumerate(win):
            r0, r1 = max(rows.start, c.rows.start), min(rows.stop, c.rows.stop)
            c0, c1 = max(cols.start, c.cols.start), min(cols.stop, c.cols.stop)
            if r1 > r0 and c1 > c0:
                out[k, r0 - rows.start:r1 - rows.start, c0 - cols.start:c1 - cols.start] = \
                    c.pixels[r0 - c.rows.start:r1 - c.rows.start, c0 - c.cols.start:c1 - c.cols.start]
        return out

    def shape(self, name) -> tuple:
        """(K, H, W) of layer ``name``, without stacking its channels.

        Parameters
        ----------
        name : str
            The layer.

        Returns
        -------
        tuple of int
        """
        v = self._parts[name]
        if not isinstance(v, list):
            return tuple(np.shape(v))
        c = v[0]
        return (len(v), *(c.shape if isinstance(c, _Window) else np.shape(c)))

    def box(self, name):
        """(y0, y1, x0, x1): the union of the layer's windows (zero outside it) while it has not been stacked, else
        None.

        Parameters
        ----------
        name : str
            The layer.

        Returns
        -------
        tuple of int or None
        """
        win = self.windows(name)
        if win is None:
            return None
        return (min(c.rows.start for c in win), max(c.rows.stop for c in win),
                min(c.cols.start for c in win), max(c.cols.stop for c in win))

    def windows(self, name):
        """The layer's channels as :class:`_Window` (K of them) while it has not been stacked, else None."""
        v = self._parts[name]
        return v if isinstance(v, list) and v and all(isinstance(c, _Window) for c in v) else None

    def __len__(self):
        return len(self._parts)

    def __repr__(self):
        return f"_Layers({list(self._parts)})"


def windowed_layer(cube, rows: slice, cols: slice, shape) -> list:
    """A layer that is zero outside a window: the (K, h, w) ``cube`` on ``rows``, ``cols`` of a frame of ``shape``
    (H, W), for :func:`lazy_layers`: it becomes a (K, H, W) cube when first read, and :meth:`SpectralImage.write`
    writes it on its window without scanning a whole frame of zeros.

    Parameters
    ----------
    cube : ndarray, shape (K, h, w)
        The layer on the window [its unit].
    rows, cols : slice
        The window in the frame [px].
    shape : tuple of int
        The frame (H, W) [px].

    Returns
    -------
    list
        K windowed channels.
    """
    shape = tuple(int(v) for v in shape)
    rows, cols = slice(*rows.indices(shape[0])[:2]), slice(*cols.indices(shape[1])[:2])
    cube = np.asarray(cube, np.float32)
    if cube.ndim != 3 or cube.shape[1:] != (rows.stop - rows.start, cols.stop - cols.start):
        raise SpectralExrError(f"a windowed layer of shape {cube.shape} does not fill rows {rows.start}:{rows.stop}, "
                               f"columns {cols.start}:{cols.stop} of a {shape[0]} x {shape[1]} frame")
    return [_Window(c, rows, cols, shape) for c in cube]


def lazy_layers(layers: dict) -> MutableMapping:
    """``SpectralImage.layers`` from {name: (K, H, W) cube or :func:`windowed_layer`}, each stacked on first read.

    Parameters
    ----------
    layers : dict
        The layers.

    Returns
    -------
    MutableMapping
        {name: (K, H, W) float32 cube} [the layers' units].
    """
    return _Layers(layers)


#: SpectralImage.write's compressions: name -> OpenEXR's constant
COMPRESSIONS = {"zip": "ZIP_COMPRESSION", "zstd": "ZSTD_COMPRESSION"}


@dataclass
class SpectralImage:
    """Spectral layers on one pixel grid.

    wavelength_m: bin centres [m] (K,); layers: {name: (K, H, W) float32 array,
    radiance W/(m^2 sr nm)}; the main layer is ``""`` (channels ``S0.*``);
    extra: {name: (H, W)} single channels (e.g. ``"A"`` coverage); attrs: header."""

    wavelength_m: np.ndarray
    layers: dict
    extra: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)
    _header: RenderHeader | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def header(self) -> RenderHeader:
        """The render header (:class:`mitsuba_ir.io.header.RenderHeader`), parsed and validated from ``attrs`` once,
        on first use (a :class:`~mitsuba_ir.io.header.HeaderError` naming a bad attribute is raised on every use);
        ``attrs`` are the header as written: an image with another header is a new image."""
        if self._header is None:
            self._header = RenderHeader.from_attrs(self.attrs)
        return self._header

    @property
    def radiance(self) -> np.ndarray:
        """Main layer, (K, H, W), W/(m^2 sr nm)."""
        return self.layers[""]

    @property
    def shape(self) -> tuple:
        """(K, H, W) of the main layer [bins, px, px], without stacking its channels."""
        if isinstance(self.layers, _Layers):
            return self.layers.shape("")
        return tuple(np.shape(self.layers[""]))

    def to_xarray(self):
        """xarray Dataset: each layer as ``radiance`` / ``radiance_<layer>`` (wavelength, y, x) in W/(m^2 sr nm),
        single channels (y, x); coordinate ``wavelength`` in m; the header as attributes (numbers, strings).

        Returns
        -------
        xarray.Dataset
            Radiance [W m-2 sr-1 nm-1], wavelength [m].
        """
        xr = require("xarray", "a spectral image as an xarray Dataset")

        K, H, W = self.radiance.shape
        data = {}
        for name, cube in self.layers.items():
            data["radiance" + (f"_{name}" if name else "")] = (
                ("wavelength", "y", "x"), np.asarray(cube, np.float32),
                {"units": "W2 m-4 sr-2 nm-2", "long_name": f"Monte Carlo variance of the spectral radiance ({name})"}
                if name.endswith("variance") else
                {"units": "W m-2 sr-1 nm-1", "long_name": f"spectral radiance{' (' + name + ')' if name else ''}"})
        for name, img in self.extra.items():
            data[name] = (("y", "x"), np.asarray(img, np.float32), {"units": "1", "long_name": name})
        attrs = {"Conventions": "CF-1.10", "title": f"mitsuba-ir spectral render ({self.header.band or 'band unknown'})"}
        attrs.update({k: (v if isinstance(v, (str, int, float)) else np.asarray(v)) for k, v in self.attrs.items()
                      if isinstance(v, (str, int, float, list, tuple, np.ndarray))})
        coords = {"wavelength": ("wavelength", np.asarray(self.wavelength_m, float),
                                 {"units": "m", "long_name": "bin centre wavelength"}),
                  "y": ("y", np.arange(H), {"units": "1", "long_name": "render pixel row (0-based)", "axis": "Y"}),
                  "x": ("x", np.arange(W), {"units": "1", "long_name": "render pixel column (0-based)", "axis": "X"})}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def write(self, path, compression: str = "zip") -> Path:
        """Write this image as a spectral EXR (float32 channels; the header's attributes, every value finite),
        atomically: one part, or two with layers (the module docstring).

        Parameters
        ----------
        path : path-like
            The EXR.
        compression : {"zip", "zstd"}
            ZIP, which every EXR reader opens (the default), or ZSTD (OpenEXR >= 3.3: 40 % less CPU to write, 25 % to
            read; ``mi.Bitmap`` and older readers cannot open it), for a file only this project reads back (the
            study's render cache).

        Returns
        -------
        Path
        """
        OpenEXR = openexr()

        if compression not in COMPRESSIONS:
            raise SpectralExrError(f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}")
        path = Path(path)
        chans, wins = self._channels()
        hdr = self._exr_header(OpenEXR, path)
        hdr["compression"] = getattr(OpenEXR, COMPRESSIONS[compression])
        for n, ch in chans.items():
            require_finite(f"{path}: channel {n}", ch)
        for n, w in wins.items():
            require_finite(f"{path}: channel {n}", w.pixels)
        layered = {n: ch for n, ch in chans.items() if (parse_channel(n) or (None,))[0]}
        with atomic_output(path, ".exr") as tmp:
            if not layered and not wins:
                OpenEXR.File(hdr, chans).write(str(tmp))
            else:
                _write_two_parts(OpenEXR, tmp, hdr, chans, layered, wins)
        return path

    def _channels(self) -> tuple:
        """({name: whole-frame (H, W) float32 channel}, {name: :class:`_Window` of a layer kept on its window})."""
        K = len(self.wavelength_m)
        chans, wins = {}, {}
        for lname in self.layers:
            win = self.layers.windows(lname) if lname and isinstance(self.layers, _Layers) else None
            if win is not None:  # zero outside its window: its channels as they are, no frame of zeros scanned
                if len(win) != K:
                    raise SpectralExrError(f"layer {lname!r} has {len(win)} bins, need {K}")
                wins.update({channel_name(lam, lname): win[k] for k, lam in enumerate(self.wavelength_m)})
                continue
            cube = np.asarray(self.layers[lname], np.float32)
            if cube.shape[0] != K:
                raise SpectralExrError(f"layer {lname!r} has {cube.shape[0]} bins, need {K}")
            for k, lam in enumerate(self.wavelength_m):
                chans[channel_name(lam, lname or None)] = np.ascontiguousarray(cube[k])
        for n, img in self.extra.items():
            chans[n] = np.ascontiguousarray(np.asarray(img, np.float32))
        return chans, wins

    def _exr_header(self, OpenEXR, path: Path) -> dict:
        """Part 0's header: the layout's attributes and ours, each value finite (per-bin arrays as indexed scalars)."""
        hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
               "spectralLayoutVersion": "1.0", "emissiveUnits": EMISSIVE_UNITS,
               "mitsubaIR.radianceUnits": RADIANCE_UNITS}
        for k, v in self.attrs.items():
            if k in ("emissiveUnits", "spectralLayoutVersion", "mitsubaIR.radianceUnits"):
                continue
            if not isinstance(v, str):
                require_finite(f"{path}: header attribute {k}", np.asarray(v, np.float64))
            if isinstance(v, (list, tuple, np.ndarray)):
                for i, x in enumerate(np.asarray(v, np.float64).ravel()):
                    hdr[f"{k}.{i}"] = float(x)
            elif isinstance(v, (bool, np.bool_)):
                hdr[k] = int(v)
            elif isinstance(v, (int, np.integer)):
                hdr[k] = int(v)
            elif isinstance(v, (float, np.floating)):
                hdr[k] = float(v)
            else:
                hdr[k] = v
        return hdr


def _write_two_parts(OpenEXR, tmp, hdr: dict, chans: dict, layered: dict, wins: dict) -> None:
    """Part 0 (``radiance``: the whole-frame channels that are not a layer's, the header) and part 1 (``layers``: the
    layers' channels on the rectangle holding their support and their windows) to ``tmp``."""
    frame = next(iter(chans.values())).shape  # the radiance's (H, W): part 0 holds S0 always
    (y0, y1), (x0, x1) = _union(support(layered.values()) if layered else None,
                                [((w.rows.start, w.rows.stop), (w.cols.start, w.cols.stop)) for w in wins.values()])
    if y1 <= y0 or x1 <= x0:  # empty windows (no target in view): one zero pixel
        (y0, y1), (x0, x1) = (0, 1), (0, 1)
    part = {n: np.ascontiguousarray(ch[y0:y1, x0:x1]) for n, ch in layered.items()}
    for n, w in wins.items():  # the windows on the part's rectangle
        a = np.zeros((y1 - y0, x1 - x0), np.float32)
        a[w.rows.start - y0:w.rows.stop - y0, w.cols.start - x0:w.cols.stop - x0] = w.pixels
        part[n] = a
    lh = {"compression": hdr["compression"], "type": OpenEXR.scanlineimage,
          "dataWindow": (np.array([x0, y0], np.int32), np.array([x1 - 1, y1 - 1], np.int32)),
          "displayWindow": (np.array([0, 0], np.int32), np.array([frame[1] - 1, frame[0] - 1], np.int32)),
          "mitsubaIR.layersPart": "the layers on their support; zero outside this dataWindow"}
    OpenEXR.File([OpenEXR.Part(hdr, {n: ch for n, ch in chans.items() if n not in layered}, RADIANCE_PART),
                  OpenEXR.Part(lh, part, LAYERS_PART)]).write(str(tmp))


def _union(rect, rects) -> tuple:
    """((y0, y1), (x0, x1)): the smallest rectangle holding ``rect`` (or None) and every one of ``rects``."""
    rs = ([rect] if rect is not None else []) + list(rects)
    return ((min(r[0][0] for r in rs), max(r[0][1] for r in rs)), (min(r[1][0] for r in rs), max(r[1][1] for r in rs)))


def support(images) -> tuple:
    """((y0, y1), (x0, x1)): the smallest rectangle outside which every image is exactly zero (a 1 x 1 one at the
    origin for all-zero images).

    Parameters
    ----------
    images : iterable of ndarray, shape (H, W)
        Images of one size [any unit].

    Returns
    -------
    tuple of tuple of int
        Rows and columns, half-open [px].
    """
    nz = None
    for im in images:
        m = np.asarray(im) != 0
        nz = m if nz is None else nz | m
    rows, cols = np.flatnonzero(nz.any(axis=1)), np.flatnonzero(nz.any(axis=0))
    if rows.size == 0:
        return (0, 1), (0, 1)
    return (int(rows[0]), int(rows[-1]) + 1), (int(cols[0]), int(cols[-1]) + 1)


def read(path) -> SpectralImage:
    """Read a spectral EXR written in this layout (any layers).

    Parameters
    ----------
    path : path-like
        The spectral EXR.

    Returns
    -------
    SpectralImage
    """
    OpenEXR = openexr()

    path = Path(path)
    if not path.is_file():
        raise SpectralExrError(f"{path}: no such file")
    try:
        f = OpenEXR.File(str(path))
    except Exception as exc:
        raise SpectralExrError(f"{path}: not an OpenEXR file ({exc})") from None
    hdr = dict(f.header())
    if hdr.get("spectralLayoutVersion") is None:
        raise SpectralExrError(f"{path}: no spectralLayoutVersion attribute; not a spectral EXR")
    by_layer: dict = {}
    extra = {}
    for name, pixels in _part_channels(f, path).items():
        p = parse_channel(name)
        if p is None:
            extra[name] = pixels.full() if isinstance(pixels, _Window) else pixels
            continue
        layer, lam = p
        by_layer.setdefault(layer or "", {})[lam] = pixels
    if "" not in by_layer:
        raise SpectralExrError(f"{path}: no S0.<wavelength>nm channels")
    lams = np.array(sorted(by_layer[""]))
    layers = {}
    for lname, d in by_layer.items():
        if sorted(d) != list(lams):
            raise SpectralExrError(f"{path}: layer {lname!r} has different wavelengths from S0")
        layers[lname] = [d[l] for l in lams]
    skip = {"channels", "chunkCount", "compression", "dataWindow", "displayWindow", "lineOrder", "name", "pixelAspectRatio",
            "screenWindowCenter", "screenWindowWidth", "type"}
    attrs, vectors = {}, {}
    for k, v in hdr.items():
        if k in skip:
            continue
        m = _INDEX_RE.match(k)
        if m and k.startswith("mitsubaIR."):
            vectors.setdefault(m["name"], {})[int(m["i"])] = float(v)
        elif isinstance(v, np.ndarray) and v.dtype.kind == "f":  # files written before the indexed form
            attrs[k] = [float(x) for x in v]
        else:
            attrs[k] = v
    for name, d in vectors.items():
        if sorted(d) != list(range(len(d))):
            raise SpectralExrError(f"{path}: header array {name} has elements {sorted(d)}, need 0..{len(d) - 1}")
        attrs[name] = [d[i] for i in range(len(d))]
    return SpectralImage(lams, _Layers(layers), extra, attrs)


def _part_channels(f, path) -> dict:
    """{name: float32 (H, W) pixels} over every part of an open OpenEXR file, a later part's channels as
    :class:`_Window` on part 0's frame at their dataWindow (zero outside it)."""
    parts = list(f.parts)
    lo0, hi0 = (np.asarray(v, int) for v in parts[0].header["dataWindow"])
    shape = (int(hi0[1] - lo0[1] + 1), int(hi0[0] - lo0[0] + 1))
    out = {n: np.asarray(c.pixels, np.float32) for n, c in parts[0].channels.items()}
    for part in parts[1:]:
        lo, hi = (np.asarray(v, int) for v in part.header["dataWindow"])
        (x0, y0), (x1, y1) = lo - lo0, hi - lo0 + 1
        if x0 < 0 or y0 < 0 or y1 > shape[0] or x1 > shape[1]:
            raise SpectralExrError(f"{path}: part {part.name()!r} has a dataWindow outside the radiance's frame")
        for n, c in part.channels.items():
            out[n] = _Window(np.asarray(c.pixels, np.float32), slice(y0, y1), slice(x0, x1), shape)
    return out
