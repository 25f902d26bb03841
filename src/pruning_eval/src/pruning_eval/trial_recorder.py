"""Writes one trial's bag: the topics bag_reader reads, with the camera kept small.

Thread-safe (subscriber callbacks of several topics write concurrently). Colour frames are
kept only every Nth, downscaled and JPEG-compressed, so a 40-trial campaign stays in the
tens of megabytes; everything else is written as received.
"""
import threading

import cv2
import numpy as np
import rosbag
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
        if image_message.encoding != "rgb8":
            return
        rgb = np.frombuffer(image_message.data, np.uint8).reshape(
            image_message.height, image_message.width, 3)
        if self._preview_scale != 1.0:
            rgb = cv2.resize(rgb, None, fx=self._preview_scale, fy=self._preview_scale,
                             interpolation=cv2.INTER_AREA)
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                                [cv2.IMWRITE_JPEG_QUALITY, self._jpeg_quality])
        if not ok:
            return
        preview = CompressedImage(header=image_message.header, format="jpeg", data=jpeg.tobytes())
        self.write(bag_reader.CAMERA_PREVIEW, preview, image_message.header.stamp)

    def close(self):
        with self._lock:
            if self._bag is not None:
                self._bag.close()
                self._bag = None
