# Low sun (docs/evaluation.md, "Low sun and shadows"): every trial draws a sun 6-20 degrees above
# the horizon from any azimuth (behind the camera, behind the row, to the side), 1.2-1.8 times
# the flat light's strength, with shadows of the trees, trellis and occluders: the target can
# lie in a branch's shadow, in full sun or across a shadow's edge, and shadows move across it as
# the camera approaches only where something sways. The camera's gain is drawn in 0.7-1.3 and
# hunts by 15 % over 2.5 s, as an auto exposure does when the sun comes in and out of view. A
# stated guess of a winter-pruning afternoon, not a measurement.
light:
  per_trial: true
  sun_elevation_min: 0.105
  sun_elevation_max: 0.35
  sun_azimuth_min: -3.14159
  sun_azimuth_max: 3.14159
  sun_strength_min: 1.2
  sun_strength_max: 1.8
  exposure_min: 0.7
  exposure_max: 1.3
  exposure_variation: 0.15
  exposure_period: 2.5
renderer:
  shadows: true
