# The simulator's clock and lockstep bookkeeping, once per published frame.
std_msgs/Header header       # stamp = the frame's stamp t_k
uint64 frame                 # k
string mode                  # lockstep | realtime
uint32 missed_commands       # frames advanced without the command answering them (bounded wait ran out)
uint32 seed                  # world seed of the current reset
float64 camera_latency       # capture to publish of the frames [s] (the images keep their capture stamp)
float64 speed_scaling        # speed scaling factor in force [0, 1] (also on /speed_scaling_factor)
bool robot_program_running   # false: commands are ignored and the arm holds (as the driver)
# The arm controller's bookkeeping since the last /sim/reset (the rules of ros_control's
# JointTrajectoryController, see pruning_sim's docs):
uint32 trajectories_accepted # executed (an empty one holds)
uint32 trajectories_dropped  # every point had passed on arrival: ignored whole
uint32 trajectories_rejected # malformed (joint names, sizes, times): ignored
uint32 points_dropped        # points already passed on arrival (of accepted and dropped ones)
uint32 points_beyond_limits  # executed points with a joint position outside its limits (the joint stops at the limit)
float64 setpoint_moving_fraction  # share of the 2 ms controller ticks since the last frame in which the setpoint moved
float64 max_setpoint_acceleration # largest joint setpoint acceleration since the reset [rad/s^2]
