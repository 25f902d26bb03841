# Every live query's estimate for one colour image; exactly one message per image.
# header.stamp = the image's stamp (the lockstep handshake of docs/architecture.md pairs on it);
# header.frame_id = the image's frame. points is empty when there is no query.
std_msgs/Header header
pruning_msgs/TrackedPoint[] points
