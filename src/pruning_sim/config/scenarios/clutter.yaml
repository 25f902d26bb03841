# Clutter (docs/evaluation.md, "Clutter"): three more rows of nine trees each behind the target
# row, 3 m apart (a high-density apple planting's row spacing), each with its trellis, so that
# what the camera sees behind the target is branches, wires and posts down the rows, not soil
# and sky. Grown from their own seed streams: the target row and its cuts are the still
# scenario's. They are rendered only: 3 m behind the target row they are beyond the arm's reach.
orchard:
  background_rows: 3
  row_spacing: 3.0
  background_trees: 9
