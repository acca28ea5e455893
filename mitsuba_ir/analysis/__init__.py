"""Analysis layer: the thesis' SNR study, the temperature retrievals, the fixed-geometry forward model, sweeps, the
benchmark and the thesis-method baseline.  Built on camera, render, scene, kernel, io, config and physics."""
