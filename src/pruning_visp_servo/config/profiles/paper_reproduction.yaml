# Profile "paper_reproduction": loaded over visp_servo.yaml (only these keys change) with
#   servo_profile:=paper_reproduction   (visp_servo.launch, pruning.launch, campaign.launch)
# Use it with control_law:=paper (and trial_timeout:=45: its approach takes 15-25 s). It sets
# what the paper leaves unpublished (its gains, its forward step) to values that reproduce the
# paper's setup rather than the best this stack can do, derived as in
# paper_reproduction_stop_frame.yaml but for an error taken where the paper's cut happens, with
# the arm at rest (docs/evaluation.md):
# - no align phase, and the paper's stop: motion ceases once the depth check finds the target
#   within 0.20 m (the camera passes the stop depth);
# - the paper's EE error (4.28 mm) is its lateral part, what its pixel error gives at 0.20 m
#   (9.79 px = 3.2 mm), and the distance the arm travels past the stop depth:
#   sqrt(4.28^2 - 3.2^2) = 2.9 mm. After the stop frame the arm goes on for c forward steps (the
#   camera latency, the command's period, the braking, the crossing); measured on derivation
#   seeds 3000-3009, which no README figure uses: c = 6.04 at a 5 mm step, 3.34 at 0.65 mm and
#   3.34 at 0.8 mm (below 1 mm the braking no longer grows with the speed), so
#   s = 2.9 mm / 3.34 = 0.86 mm, rounded down to 0.8 mm per cycle. On those seeds it gave
#   3.97 +- 1.11 mm at rest and 8.5 px tracked;
# - "conservative" gains: the final tracked pixel error is the law's own residual, about
#   u0 * (Z_stop / Z_0)^(K f / s - 1); K f / s = 3.7 as before gives K = 4.8e-6 m/px at s = 0.8 mm.
align_before_approach: false
paper:
  gain_lateral: 4.8e-6
  gain_vertical: 4.8e-6
  forward_step: 0.0008
  land_on_stop_depth: false
