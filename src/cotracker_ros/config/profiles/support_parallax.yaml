# Tracker profile (loaded over tracker.yaml by tracker_profile:=support_parallax): support
# points that move otherwise than the point across its branch (another depth) are not used to
# correct it along the branch (docs/tracker.md, "Support at another depth"). Not the default
# yet: the README's campaigns ran without it.
klt:
  support_parallax_memory: 15
