# A ground-truth pruning point of the simulated orchard (frame: world).
uint32 id
uint32 tree_id
uint32 branch_id
string branch_name            # the branch as /sim/contacts names it, e.g. tree_1/branch_4
# The cut point on the branch surface that faces the robot: the point the camera sees and
# whose depth stops the servo (the branch axis is diameter/2 behind it) [m].
geometry_msgs/Point position
geometry_msgs/Vector3 axis     # unit vector along the branch at the cut
float64 diameter               # branch diameter at the cut [m]
# Its projection in the current colour image (filled by ListPruningPoints).
float64 u                      # [px]
float64 v                      # [px]
float64 depth                  # along the optical axis [m]
bool in_view                   # projects inside the image, in front of the camera
bool visible                   # in view and not occluded (depth test against the render)
bool approach_clear            # in view, and the lines of sight stay free while a servo centres
                               # it and advances along the optical axis (pruning_sim.yaml approach/)
bool arm_clear                 # approach_clear, and the arm carrying the camera along that approach (by
                               # IK) touches nothing but the target's branch, and that with the shear only,
                               # and keeps approach/arm_clearance from everything else
