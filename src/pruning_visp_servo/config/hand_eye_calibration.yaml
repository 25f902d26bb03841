# hand_eye_calibration node parameters (pruning_visp_servo): where the D435 sits on tool0,
# from views of a chessboard (docs/hand_eye_calibration.md). Loaded by
# launch/hand_eye_calibration.launch into the node's private namespace; a bad value stops the node.
board:
  inner_columns: 7      # inner corners along a row (squares - 1), >= 3
  inner_rows: 5         # inner corners along a column, >= 3, != inner_columns
  square: 0.03          # side of a square [m] (measure the printed board)
frames:
  base: base_link       # the robot base (tf; on a real robot: the driver's calibrated frames)
  tool: tool0           # the end effector the camera is mounted on
output: ""              # absolute path of the YAML written by ~solve (the launch file sets it)
min_views: 8            # views ~solve needs (rotate the wrist about all three axes between them)
