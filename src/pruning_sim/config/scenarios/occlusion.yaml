# Occlusion (docs/evaluation.md, "Occlusion"): in every trial a branch 3 cm thick and 0.6 m long
# crosses the line of sight to the target once, 8-15 cm in front of it, between 1 and 3 s into
# the run, at 0.15 m/s: the target is hidden for about a quarter of a second (6-9 frames) while
# the servo centres it. The trial manager places the crossing when it has chosen the target.
occluder:
  enabled: true
  mode: crossing
  length: 0.6
  diameter: 0.03
  crossing_gap_min: 0.08
  crossing_gap_max: 0.15
  crossing_time_min: 1.0
  crossing_time_max: 3.0
  crossing_tilt_max: 0.4
  crossing_speed: 0.15
