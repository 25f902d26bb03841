# The visual servo's state, published once per control cycle.
std_msgs/Header header     # stamp of the image (tracked points) this cycle answered
uint8 IDLE = 0             # no run
uint8 ALIGNING = 1         # centring the target before advancing
uint8 APPROACHING = 2      # advancing while keeping the target centred
uint8 REACHED = 3          # target depth reached the stop distance: motion stopped
uint8 LOST = 4             # target invisible / low confidence: holding still
uint8 FAULT = 5            # stale inputs, IK failure or timeout: holding still
uint8 phase
string phase_name          # phase as text, for people reading bags
uint32 target_id           # the tracked query id being servoed
string control_law         # the run's control law: paper, ibvs or one a user registered
float64 error_u            # image centre minus tracked point, columns [px]
float64 error_v            # image centre minus tracked point, rows [px]
float64 pixel_error        # |(error_u, error_v)| [px]
float64 depth              # robust depth at the tracked point [m]; NaN when unknown
geometry_msgs/Twist camera_twist   # last commanded camera velocity, camera_color_optical_frame
float64[] joint_command    # last commanded joint positions (joint_names order) [rad]
string[] joint_names
uint32 cycles              # control cycles since the run started
uint32 ik_iterations       # iterations the IK used for the last command
bool command_sent          # this cycle published a JointTrajectory (a lockstep simulator waits for it)
string reason              # why the phase is what it is (empty when nothing to say)
# Motion compensation (motion_compensation/enabled; docs/controller.md): the target's estimated
# velocity in camera_color_optical_frame [m/s] (NaN while not estimated), and the moment the
# shear closes: set at the stop, the arm follows the target until then. Zero: no cut while
# following (the cut waits for the arm to rest, docs/evaluation.md).
geometry_msgs/Vector3 target_velocity
time cut_stamp
# Cut orientation (orientation/enabled; docs/controller.md): the angle between the shear's blade
# plane and the cut plane the servo aims for, from its own branch axis estimate [rad]; NaN
# while it has none (or orientation is off). The evaluation measures it against the truth.
float64 cut_plane_error
