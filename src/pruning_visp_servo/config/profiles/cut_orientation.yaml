# Profile "cut_orientation": loaded over visp_servo.yaml (only these keys change) with
#   servo_profile:=cut_orientation control_law:=ibvs   (visp_servo.launch, pruning.launch,
#   campaign.launch)
# The servo estimates the branch axis from the depth image around the target and turns the
# shear's blade plane onto the cut plane with a theta-u feature beside the point and depth ones
# (docs/controller.md, "Cut orientation"). The campaign:
#   ./run_campaign.sh <run> control_law:=ibvs servo_profile:=cut_orientation
orientation:
  enabled: true
# The blade may still be turning when the target is centred at the stop depth: REACHED waits
# for both (orientation/tolerance), for up to 2 s.
reach_settle_cycles: 60
