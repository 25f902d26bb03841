# The ground-truth pruning points of the current world (latched by the simulator).
std_msgs/Header header       # frame_id: world
pruning_msgs/PruningPoint[] points
