# Profile "motion_compensation": loaded over visp_servo.yaml (only these keys change) with
#   servo_profile:=motion_compensation   (visp_servo.launch, pruning.launch, campaign.launch)
# The laws follow the target's estimated motion, and the cut happens while following it,
# cut_closing_time after the stop (docs/controller.md, "Motion compensation"). For the wind
# scenarios: ./run_campaign.sh <run> scenario:=wind_1cm_05hz servo_profile:=motion_compensation
motion_compensation:
  enabled: true
