# UR5e joint limits used by the URDF, the IK solver, the servo and the simulator.
# Order is irrelevant: every consumer maps joints by name.
# position: [rad]; max_velocity: [rad/s] (UR5e: 180 deg/s on every joint);
# max_acceleration: [rad/s^2], a conservative default for servoing (not a hardware limit);
# max_effort: [N m] (URDF only).
joints:
  shoulder_pan_joint:  {min_position: -6.283185307179586, max_position: 6.283185307179586, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 150.0}
  shoulder_lift_joint: {min_position: -6.283185307179586, max_position: 6.283185307179586, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 150.0}
  elbow_joint:         {min_position: -3.141592653589793, max_position: 3.141592653589793, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 150.0}
  wrist_1_joint:       {min_position: -6.283185307179586, max_position: 6.283185307179586, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 28.0}
  wrist_2_joint:       {min_position: -6.283185307179586, max_position: 6.283185307179586, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 28.0}
  wrist_3_joint:       {min_position: -6.283185307179586, max_position: 6.283185307179586, max_velocity: 3.141592653589793, max_acceleration: 4.0, max_effort: 28.0}
