# Every robot-world contact of one simulation step (empty when there is none).
std_msgs/Header header       # frame_id: world
pruning_msgs/Contact[] contacts
