# Wind (docs/evaluation.md, "Wind"): the laterals' tips sway 4 cm at 1.0 Hz and each leader's top
# 10 cm (leader_sway 2.5 times that), horizontally, growing as (z / height)^2: a
# pruning point 1.2-1.5 m up a 3 m tree (where the start view looks) sways with its tree by
# about 2 cm. A stated guess, not a measurement.
wind:
  amplitude: 0.04
  frequency: 1.0
orchard:
  leader_sway: 2.5
