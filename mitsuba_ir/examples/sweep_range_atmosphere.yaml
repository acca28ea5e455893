# What the atmosphere does to a range sweep: a target at 3 km altitude seen from 5 to 30 km, MWIR (InSb), 1 ms.
# Run:   mitsuba-ir sweep sweep_range_atmosphere.yaml -o out/range/range.nc --compare-fixed     (~70 s on 2 cores)
# Each task's atmosphere is LOWTRAN7's for its own line of sight; --compare-fixed runs the same grid with the
# shipped tables of the thesis' geometry and plots both (out/range/range_atmosphere_target_distance_m.png).
grid:
  target_distance_m: [5000, 10000, 15000, 20000, 25000, 30000]
base: {target_altitude_m: 3000}
bands: [mwir]
integration_times_s: [1.0e-3]
render: {spp: 2, bins: 4, oversampling: 1}
seed: 0
