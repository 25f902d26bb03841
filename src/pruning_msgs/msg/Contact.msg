# One contact between a robot link and a world object (simulator ground truth).
string robot_link            # e.g. shear_link, camera_link, wrist_3_link
string world_object          # e.g. tree_3/branch_12, wire_2, post_1, ground
geometry_msgs/Point position # contact point, world [m]
float64 penetration          # penetration depth [m] (>= 0)
