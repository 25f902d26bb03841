# The outcome of one evaluation trial (written by pruning_eval's trial manager).
std_msgs/Header header
uint32 trial_index
uint32 seed
uint32 target_id
string control_law
string tracker_backend
string outcome                  # REACHED | COLLISION | LOST | FAULT | TIMEOUT | ERROR
string reason
geometry_msgs/Point target_position   # world [m]
geometry_msgs/Point tcp_position      # pruner_tcp at the end, world [m]
float64 e_pos                   # |tcp - target| [m]
float64 initial_u               # target's initial projection [px]
float64 initial_v
float64 final_pixel_error_tracked    # |centre - tracked point| at the end [px]
float64 final_pixel_error_true       # |centre - true projection| at the end [px]
float64 mean_tracker_error           # mean |tracked - true projection| over the run [px]
float64 duration                # simulated seconds from start to stop [s]
uint32 cycles                   # control cycles
float64 wall_time               # wall-clock seconds [s]
# The protocol's rules, in the trial's start message so that the analysis reads them from the bag:
float64 rest_speed              # the arm is at rest when every |joint velocity| is below this [rad/s] ...
uint32 rest_frames              # ... for this many frames in a row; E_pos is taken at the last of them
string[] shear_links            # robot links allowed to touch the target's branch (any other contact: COLLISION)
float64 cut_angle               # the cut plane asked for: perpendicular to the branch axis tilted by this, its face up [rad] (the servo's orientation/cut_angle; docs/evaluation.md)
