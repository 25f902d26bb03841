# A request to the tracker to start (or stop) following one image point.
# header.stamp: the stamp of the colour image the pixel was picked on (the tracker
# starts from that frame, or the nearest newer one it still holds);
# header.frame_id: that image's frame (camera_color_optical_frame).
std_msgs/Header header
uint8 ADD = 0
uint8 REMOVE = 1
uint8 action       # ADD or REMOVE
uint32 id          # chosen by the caller; unique among the live queries
# Pixel coordinates as OpenCV and ROS camera_info use them: the centre of the pixel in
# column i, row j is (u, v) = (i, j); u = fx x/z + cx. Must lie inside the image.
float64 u          # column [px]
float64 v          # row [px]
