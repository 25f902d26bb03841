"""Writes one trial's bag: the topics bag_reader reads, with the camera kept small.

Thread-safe (subscriber callbacks of several topics write concurrently). Colour frames are
kept only every Nth, downscaled and JPEG-compressed, so a 40-trial campaign stays in the
tens of megabytes; everything else is written as received.
"""
import threading

import cv2
import rosbag
from cv_bridge import CvBridge
from sensor_msgs.msg import CompressedImage

from pruning_eval import bag_reader


class TrialRecorder:
    """One open bag; write() for any recorded topic, add_colour_frame() for the camera."""

    def __init__(self, path, preview_every=3, preview_scale=0.5, jpeg_quality=80):
        self._bag = rosbag.Bag(path, "w")
        self._lock = threading.Lock()
        self._preview_every = preview_every
        self._preview_scale = preview_scale
        self._jpeg_quality = jpeg_quality
        self._colour_frames = 0
        self._bridge = CvBridge()
        self.path = path

    def write(self, topic, message, stamp):
        with self._lock:
            if self._bag is not None:
                self._bag.write(topic, message, stamp)

    def add_colour_frame(self, image_message):
        """Keeps every Nth rgb8 sensor_msgs/Image as a downscaled JPEG preview."""
        self._colour_frames += 1
        if (self._colour_frames - 1) % self._preview_every:
            return
        # Debian 12's cv_bridge (1.16.2) reads rows as if unpadded (it ignores step): a frame
        # with padded rows is skipped rather than kept garbled. The simulator and the D435
        # driver publish unpadded rows.
        if image_message.encoding != "rgb8" or image_message.step != 3 * image_message.width:
            return
        bgr = self._bridge.imgmsg_to_cv2(image_message, desired_encoding="bgr8")
        if self._preview_scale != 1.0:
            bgr = cv2.resize(bgr, None, fx=self._preview_scale, fy=self._preview_scale,
                             interpolation=cv2.INTER_AREA)
        ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, self._jpeg_quality])
        if not ok:
            return
        preview = CompressedImage(header=image_message.header, format="jpeg", data=jpeg.tobytes())
        self.write(bag_reader.CAMERA_PREVIEW, preview, image_message.header.stamp)

    def close(self):
        with self._lock:
            if self._bag is not None:
                self._bag.close()
                self._bag = None
