# Tracker profile (loaded over tracker.yaml by tracker_profile:=support_depth): support points
# that move otherwise than the point across its branch (another depth) are not used to correct
# it along the branch; the appearance along the branch holds it where it can (docs/tracker.md,
# "Support at another depth"). Not the default yet: the README's campaigns ran without it.
klt:
  support_parallax_memory: 15
  along_anchor_contrast: 0.1
