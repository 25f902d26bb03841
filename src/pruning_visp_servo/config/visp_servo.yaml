# visp_servo_node parameters (pruning_visp_servo). Loaded with <rosparam> into the node's
# private namespace; every key is optional (absent = the default written here), unknown keys
# and bad values make the node exit with a message naming the key.
# Camera frame = camera_color_optical_frame: x right, y down, z forward.

control_law: paper            # a registered law: paper (the paper's) | ibvs (ViSP IBVS); docs/controller.md
control_period: 0.0333333333  # dt of one cycle = one camera frame [s] (D435 at 30 fps)
stop_depth: 0.20              # robust target depth that ends the run (= pruner_tcp distance) [m]
stop_depth_tolerance: 0.001   # the stop counts within this of stop_depth [m]
align_before_approach: true   # centre the target before advancing (ALIGNING -> APPROACHING)
align_threshold_px: 15.0      # pixel error that switches ALIGNING -> APPROACHING [px]
realign_threshold_px: 60.0    # pixel error that switches back APPROACHING -> ALIGNING [px]
reach_pixel_tolerance_px: 1.0 # ibvs: at stop_depth, REACHED once the error is below this [px]
reach_settle_cycles: 30       # ibvs: ... or after this many cycles at stop_depth [cycles]
reference_resync_distance: 0.01  # commanded-vs-measured camera pose gap that resets the
                                 # integrated reference [m] (rotation: 10x, in rad)

stop:                         # the stop at stop_depth
  compensate_branch_radius: false # true for pruning points on the branch AXIS (e.g. from a 3D
                                  # tree model): the camera sees the surface, one radius nearer,
                                  # so stop (and the ibvs Z*) at stop_depth - r, r estimated
                                  # from the depth image while approaching (depth/branch_*).
                                  # false: the target is the visible surface point (the
                                  # simulator's ground truth, docs/interfaces.md): stop at stop_depth

paper:                        # the paper's proportional law
  gain_lateral: 4.0e-5        # K_x: optical-x (right) step per px of error e_u [m/px]
  gain_vertical: 4.0e-5       # K_z: optical-y (down) step per px of error e_v [m/px]
  forward_step: 0.002         # constant optical-z (forward) step per cycle while approaching [m]
  max_lateral_step: 0.01      # clamp of the x and y steps per cycle [m]
  land_on_stop_depth: true    # shorten the last forward step so it ends at stop_depth; false =
                              # the paper: full steps until the depth check finds the target
                              # within stop_depth (it passes it by up to one forward_step)

ibvs:                         # ViSP vpServo EYEINHAND_CAMERA, features (x, y) + log(Z/Z*)
  gain_at_zero: 3.0           # adaptive gain lambda at |e| = 0 [1/s]
  gain_at_infinity: 1.0       # adaptive gain lambda for large |e| [1/s]
  gain_slope_at_zero: 30.0    # slope of lambda(|e|) at 0 [1/s per unit error]
  max_linear_velocity: 0.1    # saturation of each of vx, vy, vz [m/s]
  max_align_velocity: 0.05    # saturation of vx, vy while aligning [m/s]: the image moves
                              # ~2 px per frame at 0.5 m, which the tracker follows
  max_angular_velocity: 0.3   # saturation of each of wx, wy, wz [rad/s]
  translation_only: true      # camera DoF (vx, vy, vz) only: orientation held like the paper
  interaction: current        # interaction matrix: current | desired | mean

motion_compensation:          # follow a moving (swaying) target and cut while following it
                              # (docs/controller.md, "Motion compensation")
  enabled: false              # true: a filter estimates the target's position and velocity
                              # (base frame, from the tracked pixel, the depth and the joints at
                              # each image's capture); the laws step toward where it is now and
                              # add its velocity; at the stop the arm follows it until the cut
  acceleration_noise: 0.004   # white-acceleration density q of the constant-velocity filter
                              # [m^2/s^3]; a 1 cm sway at 0.5 Hz accelerates by 0.1 m/s^2
  pixel_noise: 0.15           # the tracked pixel's noise [px]
  depth_noise_at_1m: 0.0012   # robust depth sigma at 1 m, growing as Z^2 [m] ...
  min_depth_noise: 0.0003     # ... and its floor [m]; both the frame-to-frame noise measured
                              # on the development seeds' bags (0.3 mm at 0.2 m, 0.5 at 0.65 m)
  jump_distance: 0.005        # a measurement this far off the prediction restarts the filter
                              # (the tracker re-acquired its point elsewhere) [m]
  max_gap: 0.3                # no measurement this long restarts the filter [s]
  min_updates: 6              # measurements after a restart before the motion is used
  prediction_lead: 0.0        # the law steps toward the target predicted this far past the
                              # cycle's clock (the arm realises a command about a period
                              # later; 0.05 gave no gain at 1 Hz on the development seeds) [s]
  cut_tolerance: 0.002        # after the stop the arm follows the target; the cut is decided
  cut_settle_cycles: 1        # once the target (predicted to now, seen from the camera as it
                              # is now) is within cut_tolerance [m] of the cutting point for
                              # this many cycles in a row [cycles] ...
  max_follow_time: 1.0        # ... or this long after the stop [s] (rest_timeout is 3 s)
  cut_closing_time: 0.1       # the shear closes this long after that; the cut (and its E_pos)
                              # is then, the arm following the target until it [s] (a guess)

orientation:                  # cut orientation (docs/controller.md, "Cut orientation"): the
                              # servo estimates the branch axis from the depth image around the
                              # target and turns the shear's blade plane onto the cut plane with
                              # a theta-u feature beside the point and depth ones (ibvs only)
  enabled: false              # false: the orientation is held as the law says (the paper)
  blade_frame: shear_blade    # URDF link at pruner_tcp whose z is the blade plane's normal
  cut_angle: 0.0              # the cut plane's tilt from perpendicular to the branch, its face
                              # turned up [rad]; 0 = a cut square to the branch
  estimate_min_depth: 0.24    # the axis is estimated while the target depth is in this range
  estimate_max_depth: 0.6     # [m]: farther the branch is a few pixels wide; nearer the shear
                              # (which ends at pruner_tcp) enters the neighbourhood below
  axis_samples: 10            # the axis used is that of the last this many estimates
  min_axis_samples: 3         # ... once there are this many (then the law turns the blade)
  tolerance: 0.0087           # REACHED waits for the blade within this of the cut plane, as for
                              # the centring (or reach_settle_cycles) [rad] (0.5 deg)
  neighbourhood_radius: 0.025 # depth points within this of the target are its branch [m]
                              # (the cut is 5 cm from the leader's surface along the lateral,
                              # nearer in space beside a steep one: 0.035 took in its crotch)
  self_view_depth: 0.205      # nearer points may be the shear itself: never used [m]
  depth_continuity: 0.004     # the branch is the surface connected to the target's inside the
                              # neighbourhood: neighbouring samples within this depth step (plus
                              # twice their spacing) [m]; the leader beside a steep lateral is not
  max_samples_per_side: 41    # the neighbourhood's window is sampled on at most this grid
  min_points: 30              # fewer branch points: no estimate that cycle
  min_elongation: 1.5         # spread along / across the axis below this: not a branch

depth:                        # robust depth at the tracked pixel
  window_half_size: 3         # window of (2h+1)^2 pixels around the point [px]
  min_z: 0.17                 # D435 min-Z at 640x480: nearer readings are not data [m]
  max_z: 10.0                 # farther readings are not data [m]
  min_valid_fraction: 0.3     # fewer valid pixels in the window = no depth [0..1]
  branch_depth_band: 0.02     # branch radius: pixels within this of the target depth are the
                              # branch's silhouette [m]
  max_branch_radius: 0.02     # branch radius estimates are clamped to this [m]; silhouettes
                              # wider than twice this are not a branch (no compensation)
  branch_max_z: 0.4           # the radius is estimated only while the target depth is below
                              # this (the branch is then many pixels wide) [m]
  branch_samples: 10          # the radius used is the median of the last this many estimates

safety:                       # docs/bad_input.md
  min_confidence: 0.5         # tracker confidence below this = target not seen [0..1]
  lost_after_frames: 3        # consecutive unseen frames before LOST (holds from the first) [frames]
  lost_timeout: 3.0           # LOST for longer than this -> FAULT [s]
  stale_timeout: 0.1          # tracked points / joint states this far from now (older or in the
                              # future) -> hold [s]; > camera latency
  fault_timeout: 1.0          # stale (or no tracked points) for longer than this -> FAULT [s]
  run_timeout: 60.0           # a run longer than this -> FAULT [s]
  depth_memory: 0.5           # ibvs may reuse the last valid depth for this long [s]
  depth_timeout: 2.0          # no valid depth at the target for this long -> FAULT [s]
  max_ik_failures: 3          # consecutive IK failures (each a hold) before FAULT [cycles]
  max_joint_step: 0.15        # largest joint change accepted per cycle [rad]

output:                       # the commands (docs/controller.md): stamped now, a point one period
                              # ahead with its velocity, then a braking point; only during a run
  holds_after_run: 3          # hold commands sent after a run ends, then nothing [0, 100]

motion:                       # each cycle's joint step is scaled down as a whole (all joints
                              # in step: the camera stays on the law's path) to what the arm
                              # follows; 0 = no limit. Without it the arm clips each joint on
                              # its own near a singularity and the camera jerks
  max_joint_velocity: 1.5     # [rad/s] (the simulator's arm: 0.5 x 3.14)
  max_joint_acceleration: 3.0 # [rad/s^2] (the simulator's arm: 4.0)

ik:                           # per-cycle IK on the chain frames/base -> frames/camera
  solver: paper               # paper (the paper's iterative DLS, docs/controller.md) | fast (closed-form UR + Newton)
  jacobian: finite_difference # paper solver: finite_difference (the paper) | analytic (KDL)
  max_iterations: 1000        # paper solver iteration budget
  position_tolerance: 1.0e-4  # paper solver convergence, position [m]
  rotation_tolerance: 1.0e-3  # paper solver convergence, rotation [rad]
  damping: 1.0e-4             # lambda of J^T (J J^T + lambda I)^-1
  max_joint_step: 0.1         # per-iteration joint step clamp [rad]
  max_wrist_step: 0.05        # per-iteration clamp of the wrist joints ("small wrist moves") [rad]
  predictor_step: true        # paper solver: full steps (alpha = 1) while they reduce the error,
                              # then the paper's loop: p99 28 us instead of 1.1 ms per cycle, and
                              # residuals far below the tolerance. false = the paper's loop as
                              # written (alpha ~ 0.01: ~385 iterations per 3 mm step)
  timeout: 0.02               # wall-clock watchdog of one solve (< control_period) [s]: a safety
                              # fault on an overloaded machine, never the budget (max_iterations is);
                              # 0 = none: pruning.launch sets 0 in lockstep, where the simulator
                              # waits for every cycle and a wall-clock limit would make the result
                              # depend on the machine's load

frames:
  base: base_link                      # IK chain root (URDF link)
  camera: camera_color_optical_frame   # IK chain tip = the camera the laws move (URDF link)

input:
  depth_buffer_size: 10       # aligned depth frames kept to pair with tracked points by stamp
  depth_stamp_tolerance: 0.005  # largest stamp gap accepted for that pairing [s]
  depth_unit: 0.001           # metres per 16UC1 count (realsense2_camera: millimetres)
  depth_wait: 0.05            # tracked points wait this long (wall clock) for their depth
                              # frame if it comes after them; then they run without it [s];
                              # under simulated time they wait for the frame itself; 0: no wait
