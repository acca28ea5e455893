# Hot-spot SNR versus slant range and peak temperature, both bands (InSb MWIR, HgCdTe LWIR), two integration
# times.  Run:   mitsuba-ir sweep sweep_range_temperature.yaml -o out/sweep/range_temperature.nc   (~30 s on 2 cores)
# The target stays at its altitude (13.9 km): a longer range is a lower elevation, and each task's atmosphere is
# LOWTRAN7's for its own line of sight (atmosphere: engagement, the default; "fixed" keeps the thesis' tables).
# A smoke-sized grid and sampling: widen the grid and raise render.spp / bins / oversampling for production runs
# (e.g. target_distance_m: [15794, 20000, 30000], spp 16, bins 16, oversampling 4).
# Parameter names are fields of mitsuba_ir.config.scenario.Scenario, in SI units.
grid:
  target_distance_m: [15794, 25000]
  peak_temperature_k: [500, 1100]
bands: [mwir, lwir]
integration_times_s: [1.25e-4, 1.0e-3]
render: {spp: 1, bins: 2, oversampling: 1}
seed: 0
atmosphere: engagement
