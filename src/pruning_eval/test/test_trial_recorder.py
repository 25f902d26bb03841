"""The trial recorder keeps every Nth rgb8 camera frame as a downscaled JPEG preview."""
import cv2
import numpy as np
import rosbag
import rospy
from sensor_msgs.msg import Image

from pruning_eval import bag_reader
from pruning_eval.trial_recorder import TrialRecorder

WIDTH, HEIGHT = 64, 48


def colour_frame(k, padding=0, encoding="rgb8"):
    """An rgb8 frame whose left half is red and right half blue, rows padded by `padding`
    bytes (as a driver may pad them: sensor_msgs/Image's step)."""
    rgb = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    rgb[:, :WIDTH // 2] = (220, 20, 20)
    rgb[:, WIDTH // 2:] = (20, 20, 220)
    rows = np.zeros((HEIGHT, 3 * WIDTH + padding), np.uint8)
    rows[:, :3 * WIDTH] = rgb.reshape(HEIGHT, 3 * WIDTH)
    message = Image(height=HEIGHT, width=WIDTH, encoding=encoding, step=3 * WIDTH + padding,
                    data=rows.tobytes())
    message.header.stamp = rospy.Time(100 + k)
    return message


def previews(path):
    with rosbag.Bag(path) as bag:
        return [(message.header.stamp.to_sec(),
                 cv2.imdecode(np.frombuffer(message.data, np.uint8), cv2.IMREAD_COLOR))
                for _, message, _ in bag.read_messages(topics=[bag_reader.CAMERA_PREVIEW])]


def test_every_third_rgb8_frame_is_kept_downscaled_in_its_colours(tmp_path):
    path = str(tmp_path / "trial.bag")
    recorder = TrialRecorder(path, preview_every=3, preview_scale=0.5)
    for k in range(7):
        recorder.add_colour_frame(colour_frame(k))
    recorder.close()
    kept = previews(path)
    assert [stamp for stamp, _ in kept] == [100.0, 103.0, 106.0]
    for _, bgr in kept:
        assert bgr.shape == (HEIGHT // 2, WIDTH // 2, 3)
        # JPEG is lossy: the colours within a few levels, and on the right sides (BGR order).
        assert np.abs(bgr[:, :WIDTH // 4 - 2].astype(int) - (20, 20, 220)).max() < 12
        assert np.abs(bgr[:, WIDTH // 4 + 2:].astype(int) - (220, 20, 20)).max() < 12


def test_frames_not_rgb8_or_with_padded_rows_are_not_previewed(tmp_path):
    # cv_bridge 1.16.2 would read padded rows garbled (docs/evaluation.md, "Nothing dropped").
    path = str(tmp_path / "trial.bag")
    recorder = TrialRecorder(path, preview_every=1)
    recorder.add_colour_frame(colour_frame(0, encoding="bgr8"))
    recorder.add_colour_frame(colour_frame(1))
    recorder.add_colour_frame(colour_frame(2, padding=8))
    recorder.close()
    assert [stamp for stamp, _ in previews(path)] == [101.0]
