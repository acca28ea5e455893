# docs/engagement.md: a 30 s engagement, range 40 -> 15 km, the target climbing 12 -> 13.9 km (tools/docs_engagement.py)
frames: 60
dwell_s: 30.0
power_w: 3500
estimate_every: 10
trajectory:
  range_m: [40000, 15000]
  target_altitude_m: [12000, 13900]
geometry_tolerance_px: 5
geometry_tolerance_deg: 3
