# Every live query's estimate for one colour image; exactly one message per image.
# header.stamp = the image's stamp (the lockstep handshake of docs/architecture.md pairs on it);
# header.frame_id = the image's frame. points is empty when there is no query.
std_msgs/Header header
pruning_msgs/TrackedPoint[] points
# Colour images the tracker did not answer since its previous message. Always 0 in lockstep
# mode, where every image is answered; in live mode (docs/tracker.md) the images older than
# the tracker's budget that it skipped, and those its subscriber queue of 1 dropped.
uint32 frames_skipped
# Seconds the tracker spent on this image, on its own wall clock whatever the ROS clock: from
# the image's arrival in the tracker node to this message's publication (conversion, tracking,
# the backend's step). The rest of an image's latency (camera to tracker, tracker to
# subscriber) is the transport's: on another host, the network's (docs/network.md).
float32 processing_time_s
