# The simulator's ground truth of one published camera frame (what a real robot cannot know),
# from which the evaluation computes its figures: one per frame, published with it.
std_msgs/Header header       # stamp = the frame's capture time t_k (the images' stamp); frame_id: world
uint64 frame                 # k
geometry_msgs/Pose camera_pose   # camera_color_optical_frame in the world at t_k
geometry_msgs/Pose tcp_pose      # pruner_tcp in the world at t_k
float64 max_joint_speed      # largest |joint velocity| of the arm at t_k [rad/s]
# With wind, where each pruning point is at t_k [m, world]: its branch sways and carries it
# (the rendered and collision geometry move the same way). Parallel lists, every point of the
# world; empty in still air, where /sim/pruning_points' rest positions hold.
uint32[] pruning_point_ids
geometry_msgs/Point[] pruning_point_positions
# With the occluder crossing in front of a pruning point (/sim/place_occluder): that point, and
# whether it is visible in this frame (in view, and not hidden: the depth test against this
# frame's render). -1 and false otherwise.
int64 occluded_point_id
bool occluded_point_visible
