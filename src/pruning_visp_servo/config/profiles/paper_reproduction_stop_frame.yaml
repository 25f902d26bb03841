# Profile "paper_reproduction_stop_frame": loaded over visp_servo.yaml (only these keys change) with
#   servo_profile:=paper_reproduction_stop_frame   (visp_servo.launch, pruning.launch, campaign.launch)
# The first derivation, for an EE error taken at the stop frame. Taken at rest, where the cut
# happens, its 5 mm step carries the arm about 3 cm past the stop (README, Results):
# paper_reproduction.yaml is the derivation at rest.
# Use it with control_law:=paper. It sets what the paper leaves unpublished (its gains, its
# forward step, how its stop lands) to values that reproduce the paper's setup rather than
# the best this stack can do. Two of its published numbers fix the two free values; the rest
# of its table is then measured, not fitted (README, Results):
# - no align phase: the paper's law advances from the first cycle;
# - the paper's stop: motion ceases once the depth check finds the target within 0.20 m, so
#   the camera passes the stop depth by up to one forward step. The paper's EE error (4.28 mm)
#   exceeds what its pixel error alone gives at 0.20 m (9.79 px = 3.2 mm); a forward step
#   s = 5 mm, passed by s/2 on average, accounts for the rest;
# - "conservative" gains: the final *tracked* pixel error (9.79 px) is the law's own residual
#   (a tracker's error cannot show in it). With a constant forward step the error at the
#   stop is about u0 * (Z_stop / Z_0)^(K f / s - 1); K f / s = 3.7 (K = 3.0e-5 m/px at
#   s = 5 mm, f = 615 px) leaves ~10 px for this campaign's targets (u0 50-350 px, Z_0
#   0.5-0.62 m).
align_before_approach: false
paper:
  gain_lateral: 3.0e-5
  gain_vertical: 3.0e-5
  forward_step: 0.005
  land_on_stop_depth: false
