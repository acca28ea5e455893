"""Forward model of a rendered target for retrieval: what the camera records as a function of the target's
temperature field and emissivity, for the fixed geometry of one render (render -> camera, made cheap to re-run).

Two pieces, both exact restatements of the render and camera stages, checked against them in the tests:

:class:`TargetGeometry`
    Rays of the render's own sensor through ``n_sub x n_sub`` Gauss-Legendre points of every render pixel of the
    target crop, intersected with the scene in Mitsuba: the world position and normal of each hit and the thermal
    emitter's Kirchhoff directional emissivity eps'(theta, lambda_k) there.  The emission layer of the render is
    then, per pixel and bin (the ``emission`` pass is first-hit self-emission)::

        E_k(p) = <eps'_k (tau B)_k(T(x_s))>_s                    [W/(m^2 sr nm)]

    with (tau B)_k the Planck radiance times the atmospheric transmission averaged over bin k's film response, as
    the render's film channel integrates it (:class:`mitsuba_ir.physics.band_planck.BandPlanck` with the scene's
    atmosphere, on :class:`mitsuba_ir.physics.bins.Bins`), and the mean over the pixel's sub-samples (misses count
    zero).  The one approximation left is eps'_k evaluated at the bin centre (the tests compare the whole
    layer with the render's).

:class:`CameraOperator`
    The camera's signal chain (:func:`mitsuba_ir.camera.pipeline.fpa_signal_fast`: optics transmission, blur by
    MTF_opt x MTF_turb on the frame's 2x padded FFT grid, photon conversion with the QE, FPA summation), which is
    linear in the radiance above the uniform background, restricted to the target crop as input and a window of
    FPA pixels as output.  Its kernel is the camera's own periodised PSF summed over an FPA pixel, so the result
    equals the full-frame camera exactly (float rounding) while costing one small FFT per bin.

Units: SI (m, K, s); radiance per nm as in the spectral EXR; signals in electrons per FPA pixel.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.fft as sfft

from mitsuba_ir.camera.fftconv import padded_size, rfft_frequencies
from mitsuba_ir.camera.model import CameraModel
from mitsuba_ir.camera.pipeline import background_radiance, fpa_layout
from mitsuba_ir.io.header import RenderHeader
from mitsuba_ir.kernel.inspect import REFINE_POINTS, hotspot_truth, trace_crop
from mitsuba_ir.kernel.runtime import default_variant, load_scene
from mitsuba_ir.kernel.runtime import dr as _drjit
from mitsuba_ir.kernel.runtime import mi as _mi
from mitsuba_ir.kernel.sensors import named_film_positions as _named_film_positions
from mitsuba_ir.physics.band_planck import BandPlanck
from mitsuba_ir.render.core import scene_atmosphere
from mitsuba_ir.scene.info import scene_info
from mitsuba_ir.scene.shipped import HERE


# --------------------------------------------------------------------------- geometry of the render
@dataclass
class TargetGeometry:
    """Sub-pixel hits of the render's sensor rays on the target crop.

    crop: (x0, y0, w, h) render pixels; n_sub: sub-samples per pixel side (inside the body; the outline's pixels
    are sampled by a finer net, :func:`mitsuba_ir.kernel.inspect.trace_crop`); pixel: (Ns,) flat index of each hit's
    pixel in the crop (row-major, h x w); p, n: (Ns, 3) world position [m] and unit normal of the hit;
    eps: (K, Ns) directional emissivity at the bin centres; spot_center, spot_normal: the scene's
    ``gaussian_hotspot`` frame (world, m), or None; axis: (3,) the target's long axis (unit);
    planck: the bins' (tau_atm B)_k(T) (:class:`BandPlanck` with the scene's atmosphere), so that the emission
    layer is ``pixel_mean(eps * planck(T))``."""

    crop: tuple
    n_sub: int
    pixel: np.ndarray
    p: np.ndarray
    n: np.ndarray
    eps: np.ndarray
    spot_center: np.ndarray | None
    spot_normal: np.ndarray | None
    axis: np.ndarray
    planck: BandPlanck | None = None
    spot_truth: dict | None = None  # the scene's gaussian_hotspot {peak_temperature_k, body_temperature_k, sigma_m}
    weight: np.ndarray | None = None  # (Ns,) each hit's quadrature weight, a pixel's summing to 1 (None: n_sub^-2)

    def __post_init__(self):
        if self.weight is None:
            self.weight = np.full(len(self.pixel), 1.0 / (self.n_sub * self.n_sub))

    def emission(self, temperature_k, scale: float = 1.0) -> np.ndarray:
        """(K, h, w) the emission layer [W/(m^2 sr nm), at aperture] for per-hit temperatures (Ns,) [K], the
        directional emissivity multiplied by ``scale``.

        Parameters
        ----------
        temperature_k : ndarray, shape (Ns,)
            Per-hit temperatures [K].
        scale : float
            Emissivity scale [1].

        Returns
        -------
        ndarray, shape (K, h, w)
            [W m-2 sr-1 nm-1].
        """
        return self.pixel_mean(scale * self.eps * self.planck(temperature_k))

    def pixel_mean(self, values) -> np.ndarray:
        """(..., h, w) mean over each crop pixel's sub-samples of per-hit ``values`` (..., Ns) (misses = 0).

        Parameters
        ----------
        values : ndarray, shape (..., Ns)
            Per-hit values [any unit].

        Returns
        -------
        ndarray, shape (..., h, w)
            [unit of values].
        """
        v = np.asarray(values, float)
        x0, y0, w, h = self.crop
        lead = v.shape[:-1]
        flat = v.reshape(-1, v.shape[-1])
        out = np.zeros((flat.shape[0], h * w))
        for i in range(flat.shape[0]):
            out[i] = np.bincount(self.pixel, weights=flat[i] * self.weight, minlength=h * w)
        return out.reshape(*lead, h, w)

    def coverage(self) -> np.ndarray:
        """The fraction of each crop pixel's sub-samples that hit the target.

        Returns
        -------
        ndarray, shape (h, w)
            [1].
        """
        return self.pixel_mean(np.ones(len(self.pixel)))

    @classmethod
    def from_image(cls, image, scene_xml=None, n_sub: int = 4, defines: dict | None = None,
                   refine: int | None = None, rule: str = "gauss") -> TargetGeometry:
        # size: one sequence (scene from the header, check the named points, trace, emissivity per bin, truth), each
        #       step feeding the next
        """Trace the sub-pixel rays of the scene that made ``image`` (a :class:`SpectralImage` from
        ``mitsuba-ir render``), n_sub x n_sub per pixel inside the body and ``refine`` (default
        :data:`~mitsuba_ir.kernel.inspect.REFINE_POINTS`; 0: none) on the outline and across the hot spot's
        one-sided edge; ``rule``: "gauss" (Gauss-Legendre inside) or "midpoint" (the thesis baseline's rays).
        ``scene_xml``: its XML (default: the shipped scene the header names, with the
        image's film size); ``defines``: the -D values of the render (default: those its header records,
        ``mitsubaIR.defines``).  Raises ValueError when the scene does not reproduce the render's named film
        positions.

        Parameters
        ----------
        image : SpectralImage
            The render.
        scene_xml : path-like, optional
            Its scene (default: the header's).
        n_sub : int
            Sub-samples per pixel and axis [1].
        defines : dict, optional
            ``-D`` values (default: the header's).
        refine : int, optional
            Net points in outline pixels [1].
        rule : {"gauss", "midpoint"}
            The rule.

        Returns
        -------
        TargetGeometry
        """
        a = image.attrs
        hdr = image.header
        K, H, W = image.radiance.shape
        if scene_xml is None:
            name = str(hdr.scene or "")
            scene_xml = HERE / name
            if not name or not scene_xml.is_file():
                raise ValueError(f"the EXR names scene {name!r}, which is not a shipped scene: pass the renders' scene files "
                                 "(retrieve --scenes MWIR.xml LWIR.xml; Python: scene_xml=)")
        if defines is None:
            defines = hdr.defines_dict
            if "mesh" in defines and not Path(defines["mesh"]).is_file():
                raise ValueError(f"the render's mesh {defines['mesh']} no longer exists: pass the scene and defines")
        ov = {k: str(v) for k, v in (defines or {}).items()}
        ov.setdefault("film_size", str(W))
        ov["spp"] = "1"
        crop = hdr.crop or (0, 0, 0, 0)
        if crop[2] <= 0:
            raise ValueError("the render saw no target (mitsubaIR.crop is empty)")
        mi = _mi()
        mi.set_variant(hdr.variant if hdr.variant in mi.variants() else default_variant())
        dr = _drjit()
        scene = load_scene(mi, scene_xml, **ov)
        info = scene_info(scene_xml, ov)
        sensor = scene.sensors()[0]
        named = {RenderHeader.attribute(k): v for k, v in _named_film_positions(mi, sensor, info, W).items()}
        for key in (RenderHeader.attribute("hotspot_film_px"), RenderHeader.attribute("body_film_px")):
            if key in a and key in named and not np.allclose(np.asarray(a[key], float), np.asarray(named[key], float),
                                                             atol=0.05):
                raise ValueError(f"scene {scene_xml} does not reproduce the render ({key} {list(named[key])} vs "
                                 f"{list(a[key])}): pass the -D values of the render")
        emitting = [s for s in scene.shapes() if s.emitter() is not None and hasattr(s.emitter(), "directional_emissivity")]
        if len(emitting) != 1:
            raise ValueError(f"retrieval needs exactly one thermal-emitting shape, found {len(emitting)}")
        em = emitting[0].emitter()
        spot = hotspot_truth(mi, em)  # the scene's own hot spot, where its temperature is a gaussian_hotspot
        split = None if spot is None else (lambda p, n, nn=np.asarray(spot["normal"], float): (n @ nn) > 0)
        tr = trace_crop(mi, scene, sensor, crop, W, n_sub, REFINE_POINTS if refine is None else int(refine), split,
                        rule=rule)
        pixel, p, nrm, si, hit = tr.pixel, tr.p, tr.n, tr.si, tr.hit
        lam_nm = np.asarray(image.wavelength_m, float) * 1e9
        eps = np.empty((K, int(hit.sum())))
        for k in range(K):
            si.wavelengths = mi.Spectrum(float(lam_nm[k]))
            e = np.asarray(em.directional_emissivity(si, si.is_valid()))
            eps[k] = (e[0] if e.ndim > 1 else e)[hit]
        dr.eval()
        center = normal = spot_truth = None
        if spot is not None:
            center, normal = spot.pop("center"), spot.pop("normal")
            spot_truth = spot
        bp = BandPlanck(info.lo_m, info.hi_m, K, tau=scene_atmosphere(info).transmittance)
        return cls(crop, int(n_sub), pixel, p, nrm, eps, center, normal, np.array([0.0, 0.0, 1.0]), bp,
                   spot_truth, tr.weight)


# --------------------------------------------------------------------------- camera restricted to a window
def _touched_window(crop: tuple, os_: int, shift: int, nh: int, nw: int, margin: int) -> tuple:
    """(r0, r1, c0, c1), half-open: every FPA pixel the render crop (x0, y0, w, h) touches, grown by ``margin``."""
    x0, y0, cw, ch = crop
    return (max(0, (y0 - shift) // os_ - margin), min(nh, -(-(y0 + ch - shift) // os_) + margin),
            max(0, (x0 - shift) // os_ - margin), min(nw, -(-(x0 + cw - shift) // os_) + margin))


def operator_window(image, margin: int = 8, alignment: str = "edge_center") -> tuple:
    """(r0, r1, c0, c1), half-open: the FPA window a :class:`CameraOperator` of ``image`` takes by default (every
    FPA pixel the render's crop touches, grown by ``margin``), known before the operator is built.

    Parameters
    ----------
    image : SpectralImage
        The render.
    margin : int
        [FPA px].
    alignment : str
        As in :func:`~mitsuba_ir.camera.pipeline.fpa_layout`.

    Returns
    -------
    tuple of int
        [FPA px].
    """
    _, H, W = image.radiance.shape
    os_, shift, nh, nw = fpa_layout((H, W), image.header.oversampling, alignment)
    return _touched_window(_crop(image.header), os_, shift, nh, nw, margin)


class CameraOperator:
    """The camera's linear map from radiance above the background on the target crop to FPA electrons in a
    window (see the module docstring).  ``window``: (r0, r1, c0, c1) FPA rows/cols (half-open); default: every
    FPA pixel the crop touches, grown by ``margin`` pixels; ``motion``: the line of sight's motion during a frame
    (:class:`~mitsuba_ir.config.motion.Motion`: its smear and within-exposure jitter in the camera's MTF; a rolling
    shutter, whose kernel changes from row to row, is refused); ``shift_px`` (rows, cols): the scene moved on the
    focal plane by that many render pixels, in the kernel itself (its PSF's spectrum times the phase ramp: a
    line-of-sight offset for every use of the operator, the texel maps included; :meth:`shifted`);
    ``kernel_margin_px``: the kernel's offsets grown by that many render pixels each way, so that
    :meth:`__call__`'s ``shift_px`` up to it is the scene moved (without it the moved image misses the kernel's tail
    beyond the unmoved pairs: 0.3 % at the window's edge for 3 pixels, measured)."""

    def __init__(self, image, detector, integration_time_s: float, scenario=None, window=None, margin: int = 8,
                 alignment: str = "edge_center", motion=None, shift_px=None, kernel_margin_px: int = 0):
        # size: the camera's set-up (render, detector, integration time, scenario, motion), the window's, an offset
        self._args = dict(image=image, detector=detector, integration_time_s=integration_time_s, scenario=scenario,
                          margin=margin, alignment=alignment, motion=motion, kernel_margin_px=kernel_margin_px)
        self.shift_px = None if shift_px is None else (float(shift_px[0]), float(shift_px[1]))
        if motion is not None and motion.rolling:
            raise ValueError("the forward operator models a global shutter (one kernel for every row); a rolling "
                             "shutter is modelled by the camera command")
        hdr = image.header
        self.model = CameraModel.for_header(hdr, detector, integration_time_s, scenario, motion=motion)
        self.det = self.model.detector
        K, H, W = image.radiance.shape
        lam = np.asarray(image.wavelength_m, float)
        dlam = hdr.bin_widths_nm
        dx = hdr.image_plane_pixel_m
        os_, shift, nh, nw = fpa_layout((H, W), hdr.oversampling, alignment)
        geo = self.model.image_gain(lam)
        w = self.model.electron_rate(lam, dlam, dx)
        self.c = float(integration_time_s) * geo * w  # (K,) electrons per (W/(m^2 sr nm)) per render pixel
        self.integration_time_s = float(integration_time_s)
        self.bg = background_radiance(image)
        self.s_bg = float(np.sum(self.c * self.bg)) * os_ * os_  # uniform background per FPA pixel
        x0, y0, cw, ch = _crop(hdr)
        self.crop = (x0, y0, cw, ch)
        self.window = tuple(int(v) for v in (window or operator_window(image, margin, alignment)))
        r0, r1, c0, c1 = self.window
        self.os, self.shift, self.K = os_, shift, K
        # the camera's periodised PSF on its 2x padded grid, summed over an FPA pixel: Hbox(d) = sum_ab psf(d + ab)
        pad = (padded_size(H), padded_size(W))
        fx, fy = rfft_frequencies(pad, dx)
        mtf = self.model.mtf(lam, fx, fy)
        # the box sum over a = 0..os-1 is a correlation: multiply the spectrum by sum_a exp(+2 pi i f a dx)
        ky = np.fft.fftfreq(pad[0])[:, None]
        kx = np.fft.rfftfreq(pad[1])[None, :]
        by = sum(np.exp(2j * np.pi * ky * a_) for a_ in range(os_))
        bx = sum(np.exp(2j * np.pi * kx * a_) for a_ in range(os_))
        if self.shift_px is not None:  # the scene moved by (dy, dx): the kernel h(d - delta)
            by = by * np.exp(-2j * np.pi * ky * self.shift_px[0])
            bx = bx * np.exp(-2j * np.pi * kx * self.shift_px[1])
        # output rows u = r os + shift (r in r0..r1-1), input rows y0..y0+ch-1: offsets d = u - y
        dy0, dy1 = r0 * os_ + shift - (y0 + ch - 1), (r1 - 1) * os_ + shift - y0
        dx0, dx1 = c0 * os_ + shift - (x0 + cw - 1), (c1 - 1) * os_ + shift - x0
        m = int(kernel_margin_px)  # the kernel's offsets grown so that a phase-ramp shift of up to m stays exact
        dy0, dy1, dx0, dx1 = dy0 - m, dy1 + m, dx0 - m, dx1 + m
        self._d0 = (dy0, dx0)
        self._shape_full = (ch + dy1 - dy0, cw + dx1 - dx0)
        self._fshape = (sfft.next_fast_len(self._shape_full[0], real=True),
                        sfft.next_fast_len(self._shape_full[1], real=True))
        oy = np.arange(dy0, dy1 + 1) % pad[0]
        ox = np.arange(dx0, dx1 + 1) % pad[1]
        self.hbox = np.empty((K, len(oy), len(ox)))
        kf = np.empty((K, self._fshape[0], self._fshape[1] // 2 + 1), complex)
        for k in range(K):
            hb = sfft.irfft2(mtf[k] * by * bx, s=pad, workers=-1)
            self.hbox[k] = hb[np.ix_(oy, ox)]
            kf[k] = sfft.rfft2(self.hbox[k], s=self._fshape, workers=-1)
        self._kf = kf
        # indices of the window pixels in the full linear convolution
        self._ry = (np.arange(r0, r1) * os_ + shift) - y0 - dy0
        self._rx = (np.arange(c0, c1) * os_ + shift) - x0 - dx0

    def shifted(self, shift_px) -> CameraOperator:
        """This operator (same image, camera and window) with the scene moved by ``shift_px`` (rows, cols) [render
        px] in its kernel.

        Parameters
        ----------
        shift_px : tuple of float
            (rows, cols) [render px].

        Returns
        -------
        CameraOperator
        """
        return CameraOperator(**self._args, window=self.window, shift_px=shift_px)

    @property
    def shape(self) -> tuple:
        r0, r1, c0, c1 = self.window
        return (r1 - r0, c1 - c0)

    def __call__(self, delta_l, weights=None, shift_px=None) -> np.ndarray:
        """Electrons per window FPA pixel from ``delta_l`` (K, h, w) on the crop [W/(m^2 sr nm)] above the
        background (the background's own signal :attr:`s_bg` not included).  ``weights`` (K,) multiply the bins.
        ``shift_px`` (rows, cols): the scene moved on the focal plane by that many render pixels (any real value:
        a phase ramp on the blurred image's spectrum, exact for the band-limited blurred field; a line-of-sight
        offset between frames)."""
        x = np.asarray(delta_l, float)
        cw = self.c if weights is None else self.c * np.asarray(weights, float)
        spec = sfft.rfft2(x * cw[:, None, None], s=self._fshape, workers=-1)
        prod = np.einsum("kij,kij->ij", spec, self._kf)
        if shift_px is not None and (shift_px[0] or shift_px[1]):
            ky = np.fft.fftfreq(self._fshape[0])[:, None]
            kx = np.fft.rfftfreq(self._fshape[1])[None, :]
            prod = prod * np.exp(-2j * np.pi * (ky * float(shift_px[0]) + kx * float(shift_px[1])))
        full = sfft.irfft2(prod, s=self._fshape, workers=-1)
        return full[np.ix_(self._ry, self._rx)]

    def adjoint(self, y, weights=None) -> np.ndarray:
        """The transpose of :meth:`__call__`: (K, h, w) from a window-shaped ``y`` (for gradients).

        Parameters
        ----------
        y : ndarray
            Window-shaped [e-].
        weights : ndarray, optional
            Per bin [1].

        Returns
        -------
        ndarray, shape (K, h, w)
            [e- per (W m-2 sr-1 nm-1)].
        """
        cw = self.c if weights is None else self.c * np.asarray(weights, float)
        full = np.zeros(self._fshape)
        full[np.ix_(self._ry, self._rx)] = np.asarray(y, float)
        spec = sfft.rfft2(full, workers=-1)
        x = sfft.irfft2(spec[None] * np.conj(self._kf), s=self._fshape, workers=-1)
        h, w = self.crop[3], self.crop[2]
        return x[:, :h, :w] * cw[:, None, None]

    def dr_apply(self, delta_l):
        """:meth:`__call__` on a Dr.Jit tensor (K, h, w), differentiable (adjoint in the backward pass):
        the camera stage of an end-to-end gradient (render -> camera -> misfit).

        Parameters
        ----------
        delta_l : Dr.Jit TensorXf, shape (K, h, w)
            Radiance [W m-2 sr-1 nm-1].

        Returns
        -------
        Dr.Jit TensorXf
            Window signal [e-].
        """
        return _drjit().custom(_op_class(), delta_l, self)

    def per_bin(self, delta_l) -> np.ndarray:
        """(K, *shape) the contribution of each bin (no sum over bins).

        Parameters
        ----------
        delta_l : ndarray, shape (K, h, w)
            Radiance [W m-2 sr-1 nm-1].

        Returns
        -------
        ndarray, shape (K, ...)
            Window signal per bin [e-].
        """
        x = np.asarray(delta_l, float)
        spec = sfft.rfft2(x * self.c[:, None, None], s=self._fshape, workers=-1)
        full = sfft.irfft2(spec * self._kf, s=self._fshape, workers=-1)
        return full[:, self._ry][:, :, self._rx]

    def point_matrix(self, k: int, rows, cols) -> np.ndarray:
        """(n_window, len(rows)) electrons per window pixel per unit radiance in bin k at crop pixels
        (rows, cols) (the operator's matrix columns, gathered from its kernel).

        Parameters
        ----------
        k : int
            The bin.
        rows, cols : ndarray of int
            Crop pixels.

        Returns
        -------
        ndarray, shape (n_window, n)
            [e- per (W m-2 sr-1 nm-1)].
        """
        r0, r1, c0, c1 = self.window
        ur = (np.arange(r0, r1) * self.os + self.shift)[:, None, None]
        uc = (np.arange(c0, c1) * self.os + self.shift)[None, :, None]
        x0, y0 = self.crop[0], self.crop[1]
        iy = ur - (y0 + np.asarray(rows)[None, None, :]) - self._d0[0]
        ix = uc - (x0 + np.asarray(cols)[None, None, :]) - self._d0[1]
        return (self.hbox[k][iy, ix] * self.c[k]).reshape(-1, len(rows))


def _make_op_class():
    dr = _drjit()

    class OperatorOp(dr.CustomOp):
        def eval(self, x, op):
            self.op = op
            self.tp = type(x)
            y = op(np.asarray(x, np.float64))
            return self.tp(y.astype(np.float32))

        def forward(self):
            self.set_grad_out(self.tp(self.op(np.asarray(self.grad_in("x"), np.float64)).astype(np.float32)))

        def backward(self):
            self.set_grad_in("x", self.tp(self.op.adjoint(np.asarray(self.grad_out(), np.float64)).astype(np.float32)))

        def name(self):
            return "CameraOperator"

    return OperatorOp


class _Lazy:
    cls = None


def _op_class():
    if _Lazy.cls is None:
        _Lazy.cls = _make_op_class()
    return _Lazy.cls


def window_slices(op: CameraOperator):
    """The operator's FPA window as (row slice, column slice) of the full FPA.

    Parameters
    ----------
    op : CameraOperator
        The operator.

    Returns
    -------
    tuple of slice
    """
    r0, r1, c0, c1 = op.window
    return slice(r0, r1), slice(c0, c1)


def _crop(hdr) -> tuple:
    if hdr.crop is None:
        raise ValueError(f"spectral EXR lacks the header attribute {hdr.attribute('crop')}; render it with "
                         "mitsuba-ir render")
    return hdr.crop


def crop_of(image, cube) -> np.ndarray:
    """(K, h, w) the render's crop of a (K, H, W) cube.

    Parameters
    ----------
    image : SpectralImage
        The render (its crop).
    cube : ndarray, shape (K, H, W)
        [any unit].

    Returns
    -------
    ndarray, shape (K, h, w)
        [unit of cube].
    """
    x0, y0, w, h = _crop(image.header)
    return np.asarray(cube)[..., y0:y0 + h, x0:x0 + w]


def crop_layer(image, name: str) -> np.ndarray:
    """(K, h, w) the render's crop of its layer ``name``, read from the layer's windows where the image keeps them
    (no whole (K, H, W) frame made and kept: a sequence holds a render per band and geometry block).

    Parameters
    ----------
    image : SpectralImage
        The render.
    name : str
        The layer.

    Returns
    -------
    ndarray, shape (K, h, w)
        [W m-2 sr-1 nm-1].
    """
    layers = image.layers
    if not hasattr(layers, "region"):
        return crop_of(image, layers[name])
    x0, y0, w, h = _crop(image.header)
    return layers.region(name, slice(y0, y0 + h), slice(x0, x0 + w))


def reflected_on_crop(image) -> np.ndarray:
    """(K, h, w) float64 the render's reflected environment (diffuse, specular and, where rendered, solar layers) on
    its crop [W m-2 sr-1 nm-1]: the target's fixed radiance besides its emission and the path.

    Parameters
    ----------
    image : SpectralImage
        The render.

    Returns
    -------
    ndarray, shape (K, h, w)
    """
    out = crop_layer(image, "diffuse").astype(float) + crop_layer(image, "specular")
    if "solar" in image.layers:
        out = out + crop_layer(image, "solar")
    return out


__all__ = ["BandPlanck", "TargetGeometry", "CameraOperator", "crop_layer", "crop_of", "operator_window",
           "reflected_on_crop", "window_slices"]
