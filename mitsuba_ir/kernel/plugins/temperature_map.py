"""Temperature map over a shape's UVs (:monosp:`temperature_map`).

.. pluginparameters::

 * - filename
   - |string|
   - A single-channel image of temperatures in **kelvin**: OpenEXR (first channel) or NumPy
     ``.npy`` (2D array, row 0 at v = 0).
 * - data
   - |tensor|
   - Alternatively the temperatures themselves, a (rows, cols) or (rows, cols, 1) tensor (K).
   - |exposed|, |differentiable|

Bilinear interpolation over (u, v) in [0, 1]^2 with clamped edges, evaluated by
``eval_1`` in kelvin.  The data tensor is differentiable, so per-texel
temperatures can be optimised (temperature retrieval).
"""
import drjit as dr
import mitsuba as mi
import numpy as np

from mitsuba_ir.kernel.hostmem import host_array


def _load(filename):
    if filename.endswith(".npy"):
        arr = np.load(filename)
    else:
        import OpenEXR  # lazy: OpenEXR loads only where it is used

        with OpenEXR.File(filename) as f:
            chans = f.channels()
            name = sorted(chans)[0]
            arr = np.asarray(chans[name].pixels)
    arr = np.asarray(arr, dtype=np.float32)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim != 2:
        raise ValueError(f"temperature_map: {filename}: need a 2D single-channel array, got shape {arr.shape}")
    return arr


class TemperatureMap(mi.Texture):
    def __init__(self, props):
        mi.Texture.__init__(self, props)
        if ("filename" in props):
            fn = str(props["filename"])
            # relative names resolve against the scene's folder, as for Mitsuba's own file parameters
            arr = _load(str(mi.file_resolver().resolve(fn)))
        elif ("data" in props):
            arr = np.asarray(props["data"], dtype=np.float32)
            if arr.ndim == 3:
                arr = arr[:, :, 0]
        else:
            raise ValueError("temperature_map: give 'filename' (.exr/.npy) or 'data'")
        if arr.ndim != 2 or arr.size == 0:
            raise ValueError(f"temperature_map: data must be a non-empty 2D array (rows x columns, kelvin), "
                             f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError("temperature_map: temperatures must be finite and >= 0 K")
        self.m_tex = mi.Texture2f(mi.TensorXf(host_array(arr[:, :, None])), use_accel=False,
                                  filter_mode=dr.FilterMode.Linear, wrap_mode=dr.WrapMode.Clamp)
        self.m_max = float(arr.max())

    def traverse(self, cb):
        cb.put("data", self.m_tex.tensor(), mi.ParamFlags.Differentiable)

    def parameters_changed(self, keys):
        self.m_tex.set_tensor(self.m_tex.tensor())

    def eval_1(self, si, active=True):
        return self.m_tex.eval(mi.Point2f(si.uv.x, si.uv.y), active)[0]

    def eval(self, si, active=True):
        return dr.full(mi.UnpolarizedSpectrum, 0.0) + self.eval_1(si, active)

    def max(self):
        return self.m_max

    def mean(self):
        return self.m_max

    def is_spatially_varying(self):
        return True

    def to_string(self):
        return f"TemperatureMap[{self.m_tex.shape}]"


mi.register_texture("temperature_map", lambda props: TemperatureMap(props))
