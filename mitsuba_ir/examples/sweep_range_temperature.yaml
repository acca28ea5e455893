# Hot-spot SNR versus slant range and peak temperature, both bands (InSb MWIR, HgCdTe LWIR), two integration
# times.  Run:   mitsuba-ir sweep sweep_range_temperature.yaml -o out/sweep/range_temperature.nc   (~30 s on 2 cores)
# A smoke-sized grid and sampling: widen the grid and raise render.spp / bins / oversampling for production runs
# (e.g. target_distance_m: [8000, 15794, 25000], spp 16, bins 16, oversampling 4).
# Parameter names are fields of mitsuba_ir.config.scenario.Scenario, in SI units.
grid:
  target_distance_m: [8000, 15794]
  peak_temperature_k: [500, 1100]
bands: [mwir, lwir]
integration_times_s: [1.25e-4, 1.0e-3]
render: {spp: 1, bins: 2, oversampling: 1}
seed: 0
