# UR5e kinematics, the single source for the generated URDF (urdf/ur5e_pruning.urdf).
# Official Denavit-Hartenberg parameters (Universal Robots), metres and radians.
# The URDF uses ur_description's joint origins derived from these, so forward
# kinematics base -> tool0 of the URDF equals the DH chain (tested to 1e-6).
dh:
  d: [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996]    # link offsets d_i [m]
  a: [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0]         # link lengths a_i [m]
  alpha: [1.5707963267948966, 0.0, 0.0, 1.5707963267948966, -1.5707963267948966, 0.0]  # twists [rad]

# Where the arm's base_link sits in the world: on the Warthog's top deck [m].
# The Warthog is 1.52 m long, 1.38 m wide; its deck is about 0.83 m above the ground
# with the arm's mounting plate.
mount_height: 0.83

# The pruning shear's cutting point (frame pruner_tcp) lies on the colour camera's
# optical axis this far in front of the optical centre [m]. The servo stops when the
# target's depth equals this distance, so "centred at this depth" means "TCP on target".
tcp_distance: 0.20

# D435 placement on the flange, expressed in tool0 (z out of the flange) [m]:
# the camera looks along tool0 z and sits above the tool axis (toward -x of tool0).
camera_mount_xyz: [-0.06, 0.0, 0.045]
