"""Debug overlay drawing (no ROS)."""

import numpy as np

from point_tracking.interface import TrackedPoint
from point_tracking.overlay import draw_overlay


def test_overlay_marks_the_point_and_keeps_the_input():
    image = np.full((480, 640, 3), 90, np.uint8)
    points = [TrackedPoint(3, 400.5, 100.5, True, 0.9, True),
              TrackedPoint(4, 50.5, 400.5, False, 0.1, False)]
    out = draw_overlay(image, points, "klt", 1.5, 12)
    assert out.shape == image.shape and out.dtype == np.uint8
    assert (image == 90).all(), "the input image was modified"
    assert tuple(out[100, 400]) == (40, 220, 40), "visible point not drawn green at (u, v)"
    assert tuple(out[400, 50]) == (230, 40, 40), "lost point not drawn red"
    assert (out[10:60, 5:300] != 90).any(), "no statistics text"
    assert (draw_overlay(image, [], "klt", 1.0, 0)[240, 320] != 90).any(), "no centre cross"
