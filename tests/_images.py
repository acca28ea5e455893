"""Synthetic inputs shared by the tests: a rendered-looking spectral image of a uniform grey body."""
import numpy as np

from mitsuba_ir.physics.radiometry import planck


def uniform_image(T, eps, band, os_=2, n=64, tau=None, path=None):
    """A uniform grey body of ``T`` [K] and emissivity ``eps`` in 4 bins of ``band``, seen through transmission
    ``tau`` (default 0.6) with path radiance ``path`` [W/(m^2 sr nm)] (default 1e-6; a number or 4 values):
    radiance per nm, ``n`` x ``n`` render pixels at oversampling ``os_``, with the header the camera needs."""
    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.io.spectral_exr import SpectralImage

    b = DEFAULT.bands[band]
    edges = np.linspace(b.lo_m, b.hi_m, 5)
    lam = 0.5 * (edges[1:] + edges[:-1])
    tau = np.full(4, 0.6) if tau is None else np.broadcast_to(np.asarray(tau, float), (4,))
    path = np.full(4, 1e-6) if path is None else np.broadcast_to(np.asarray(path, float), (4,))
    L = tau * eps * planck(lam, T) * 1e-9 + path
    attrs = {"mitsubaIR.oversampling": float(os_), "mitsubaIR.imagePlanePixel_m": 25e-6 / os_,
             "mitsubaIR.range_m": 15794.0, "mitsubaIR.binEdges_nm": list(edges * 1e9), "mitsubaIR.band": band,
             "mitsubaIR.fpaPixelPitch_m": 25e-6, "mitsubaIR.tauAtm": list(tau),
             "mitsubaIR.pathRadianceTarget_W_m-2_sr-1_nm-1": list(path),
             "mitsubaIR.pathRadianceSpace_W_m-2_sr-1_nm-1": list(L)}
    cube = np.broadcast_to(L[:, None, None], (4, n, n)).astype(np.float32).copy()
    return SpectralImage(lam, {"": cube}, {"A": np.ones((n, n), np.float32)}, attrs)
