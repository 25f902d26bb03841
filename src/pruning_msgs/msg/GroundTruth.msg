# The simulator's ground truth of one published camera frame (what a real robot cannot know),
# from which the evaluation computes its figures: one per frame, published with it.
std_msgs/Header header       # stamp = the frame's capture time t_k (the images' stamp); frame_id: world
uint64 frame                 # k
geometry_msgs/Pose camera_pose   # camera_color_optical_frame in the world at t_k
geometry_msgs/Pose tcp_pose      # pruner_tcp in the world at t_k
float64 max_joint_speed      # largest |joint velocity| of the arm at t_k [rad/s]
