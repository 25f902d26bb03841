# pruning_sim_node parameters (loaded into the node's private namespace by
# launch/pruning_sim.launch). The camera intrinsics and depth model come from
# pruning_description/config/d435_640x480.yaml (~camera) and the joint limits from
# pruning_description/config/ur5e_joint_limits.yaml (~joint_limits); the URDF from
# /robot_description (or ~urdf_path). Every key is validated at start; a bad value stops the
# node with a message naming the key.

mode: lockstep            # lockstep: publish frame k, wait for the command stamped t_k; realtime: free-running at the camera rate
lockstep_timeout: 1.0     # longest wall-clock wait for the command answering a frame [s] (> 0); then the frame counts as missed
seed: 1                   # orchard generator seed (same seed -> same world); /sim/reset can change it
urdf_path: ""             # URDF file; empty = the /robot_description parameter
lockstep_answer_topic: /servo/state  # lockstep: frame k is answered by a message on this topic stamped
                          # with frame k's image stamp (and by the command it says it sent)
camera_latency: 0.066     # capture to publish of every frame [s], [0, 0.5]; the images keep their
                          # capture stamp, the joint states are stamped when published. 66 ms is the
                          # D435 colour latency measured with realsense-ros' latency tool
                          # (realsense-ros issue 2686: "average RGB image latency is ~66ms"); 0 =
                          # an ideal camera

# Start pose (also the /sim/reset default) [rad]: camera_color_optical_frame at world
# (0.00, 0.30, 1.20) looking horizontally along +y at the middle tree (trunk 0.55 m ahead).
start_joint_positions:
  shoulder_pan_joint: 0.451293
  shoulder_lift_joint: -2.382420
  elbow_joint: 2.498280
  wrist_1_joint: -0.115853
  wrist_2_joint: 0.451293
  wrist_3_joint: -1.570796

controller:                # the arm as ur_robot_driver's scaled JointTrajectoryController drives it
  velocity_scale: 0.5      # fraction of each joint's max_velocity the joint servo uses, (0, 1]
  acceleration_scale: 1.0  # fraction of each joint's max_acceleration, (0, 1]
  servoj_lookahead_time: 0.03  # the UR joint servo's lag (servoj lookahead_time) [s], [0.03, 0.2]; the driver's default
  servoj_gain: 2000        # servoj gain, [100, 2000]; the driver's default. Lag time constant = lookahead + 1/gain
  speed_scaling: 1.0       # initial speed scaling factor (the pendant's slider) [0, 1]; change it at run
                           # time on /sim/set_speed_scaling, read it on /speed_scaling_factor

orchard:                   # one row along world x; lengths [m]
  num_trees: 5             # trees in the row [1, 50]
  row_y: 0.85              # world y of the trunks (robot base_link at world (0, 0, 0.83))
  center_x: 0.10           # world x of the middle tree's trunk
  spacing_min: 0.9         # tree spacing, uniform in [spacing_min, spacing_max]
  spacing_max: 1.2
  leader_height_min: 2.8   # leader height, uniform in [min, max]
  leader_height_max: 3.2
  leader_base_diameter: 0.055  # leader diameter at the ground
  leader_top_diameter: 0.012   # leader diameter at its tip
  first_lateral_min: 0.9   # height of the lowest lateral, uniform in [min, max]
  first_lateral_max: 1.1
  lateral_gap_min: 0.08    # vertical gap between laterals, uniform in [min, max]
  lateral_gap_max: 0.16
  lateral_diameter_min: 0.010  # lateral diameter at the leader
  lateral_diameter_max: 0.025
  lateral_length_min: 0.30     # lateral length
  lateral_length_max: 0.80
  along_row_fraction: 0.75 # share of laterals trained along the row (+-x), the rest any azimuth [0, 1]
  max_sub_branches: 3      # sub-branches per lateral, uniform in [0, max]
  stub_length: 0.05        # pruning point: this far along the lateral from the leader surface (renewal stub)
  num_wires: 4             # trellis wires, evenly spaced from wire_low to wire_high
  wire_low: 0.6
  wire_high: 3.0
  wire_diameter: 0.004
  wire_offset_y: 0.04      # wires run this far behind the trunks (+y)
  trees_per_post: 3        # a post every this many tree spacings (and at both row ends)
  post_diameter: 0.10
  post_height: 3.2
  tube_sides: 10           # facets of a branch tube in the render mesh [3, 32]
  leader_sway: 0.0         # with wind, each tree sways too: its leader's top by this times
                           # wind/amplitude, horizontally, as (z / height)^2, carrying its
                           # laterals and pruning points [0, 10]; 0 = still leaders
  background_rows: 0       # clutter: this many more rows behind the target row, grown like it from
                           # their own seeds, with their trellis; rendered and colliding, no
                           # pruning points [0, 10]; 0 = the target row alone
  row_spacing: 3.0         # between the rows [m], [1.5, 10]
  background_trees: 9      # trees in each background row [1, 50]
  background_tube_sides: 4 # facets of their tubes [3, 32] (3 m and more away: a few pixels wide)

wind:                      # branch sway: displacement amplitude * (s/L)^2 * sin(2 pi f t + phase)
  amplitude: 0.0           # at branch tips [m], [0, 0.5]; 0 = still air
  frequency: 0.5           # [Hz], [0, 10]

occluder:                  # a bark-textured branch crossing the view between camera and row
  enabled: false
  mode: sweep              # sweep: to and fro across the row (y ... period below), from the reset
                           # on; crossing: out of the scene until the trial manager names the
                           # trial's target (/sim/place_occluder), then once across the line of
                           # sight to it (crossing_* below; docs/evaluation.md, "Occlusion")
  y: 0.50                  # sweep: world y of its axis [m]
  x_center: 0.10           # sweep: world x at the middle of its sweep [m]
  z_center: 1.20           # sweep: world z of its middle [m]
  length: 1.2              # [m] (> 0)
  diameter: 0.03           # [m] (> 0)
  tilt: 0.35               # sweep: from vertical about world y [rad]
  sweep: 0.35              # sweep: half-amplitude of its motion along x [m] (>= 0)
  period: 8.0              # sweep: of its motion [s] (> 0)
  # crossing, each drawn per trial from the world's seed and the target, uniformly in
  # [min, max]: how far in front of the target its axis passes, along the line of sight from
  # the camera's start [m] (0 < min <= max; under the stop depth, 0.20 m, it stays between the
  # camera and the target to the end); the trial time at which it passes the line of sight [s]
  # (0 <= min <= max); its axis' angle from the vertical [rad] (up to crossing_tilt_max,
  # [0, pi/2)). It moves across the line of sight, horizontally, at crossing_speed [m/s] (> 0),
  # from one side or the other (drawn too).
  crossing_gap_min: 0.08
  crossing_gap_max: 0.15
  crossing_time_min: 1.0
  crossing_time_max: 3.0
  crossing_tilt_max: 0.4
  crossing_speed: 0.15

light:                     # colour = albedo * (0.30 + 0.55 * strength * max(n . sun, 0) * lit + 0.25 * sky) * exposure
  sun_direction: [0.4, -0.5, 0.77]  # towards the sun, world (without per_trial): the flat light
  per_trial: false         # true: each trial draws its sun and exposure from its seed, uniformly in [min, max]:
  sun_elevation_min: 0.1   # above the horizon [rad], 0 <= min <= max <= pi/2
  sun_elevation_max: 0.35
  sun_azimuth_min: -3.141592653589793  # from world +x towards +y [rad] (+y: behind the row, against the camera)
  sun_azimuth_max: 3.141592653589793
  sun_strength_min: 1.0    # scale of the direct light [0, 10] (without per_trial: the min)
  sun_strength_max: 1.0
  exposure_min: 1.0        # the camera's gain (0, 10] (without per_trial: the min)
  exposure_max: 1.0
  exposure_variation: 0.0  # in a trial the gain varies by this fraction, [0, 1): an auto exposure
  exposure_period: 3.0     # that hunts with this period [s] (> 0), its phase drawn per trial

calibration_board:         # a chessboard for the hand-eye calibration (rendered only, no contacts)
  enabled: false
  inner_columns: 7         # inner corners along a row (squares - 1)
  inner_rows: 5            # inner corners along a column
  square: 0.03             # [m]
  xyz: [-0.09, 0.72, 1.26] # its first inner corner in the world [m]: centred 0.42 m ahead of the start view
  rpy: [-1.5707963, 0.0, 0.0]  # its frame (x along a row, y along a column, z into the board) [rad]

approach:                  # ListPruningPoints' approach_clear: the lines of sight to the point stay
                           # free while the servo centres it (constant depth) and then advances
                           # along the optical axis (spheres swept from the camera to the point)
  corridor_radius: 0.01    # radius of the swept sphere [m]
  end_margin: 0.03         # each sweep stops this far before the point (its own branch) [m]
  centring_samples: 8      # camera positions checked along the centring move, + 1
  # arm_clear: the arm carrying the camera along that approach (IK at every sample) touches
  # nothing but the target's branch, and that only with the shear (docs/evaluation.md)
  stop_depth: 0.20         # the approach ends with the point this far ahead of the camera (the servo's stop) [m]
  advance_samples: 8       # arm poses checked along the advance, + the centring ones
  turn_samples: 24         # ... along an advance that turns the blade (turn_blade): the arm
                           # sweeps more between two poses
  sway_phases: 4           # with wind, the arm is also checked against the trees at this many
                           # phases of a sway period (a swaying branch meets it at none); 0 = as
                           # they are only
  arm_clearance: 0.005     # ... and keeps this far from all it may not touch at every pose: the
                           # servo's real path leaves the modelled one by millimetres [m]
  shear_links: [shear_link]  # the robot links that may touch the target's branch
  blade_frame: shear_blade # URDF link whose z is the blade plane's normal: a ListPruningPoints
                           # request with turn_blade checks the approach that turns it onto the
                           # cut plane (the servo's orientation/enabled, docs/controller.md)

renderer:
  egl_device: auto         # auto: NVIDIA EGL device if any, else Mesa surfaceless (llvmpipe); device | surfaceless
  near_clip: 0.02          # [m], < camera/depth/min_z
  far_clip: 60.0           # [m]
  sky_color: [0.62, 0.74, 0.90]  # background RGB in [0, 1] (depth 0 there)
  shadows: false           # shadow mapping of the sun (a depth map seen from the sun, re-rendered only when
                           # something it sees moved)
  shadow_map_size: 2048    # texels per side [64, 8192]
  shadow_extent: 1.5       # half the side of the shadowed square, across the sun's rays [m]: 1.5 mm texels
  shadow_look_ahead: 1.0   # the square is centred this far ahead of the camera [m]; outside it, no shadows

contacts:
  excluded_links: [world, warthog_base_link]  # robot links not checked (the mobile base stands on the ground)
