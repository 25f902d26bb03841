"""Debug image: tracked points and statistics drawn over the camera image (no ROS).

Like the paper's Fig. 3: each point is a circle (green visible, red not visible, thin when the
estimate is not fresh), with its id; the image centre is a cross, joined to the first point by
a line; a text panel gives the pixel error to the centre, confidence, backend and timing.
"""

import math

import cv2
import numpy as np

GREEN = (40, 220, 40)
RED = (230, 40, 40)
YELLOW = (250, 220, 40)
WHITE = (255, 255, 255)


def _text(img, text, org, scale=0.5, color=WHITE):
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)


def draw_overlay(image, points, backend, frame_ms, frame_index):
    """RGB copy of `image` with the TrackedPoints and statistics drawn on it."""
    out = np.ascontiguousarray(image).copy()
    h, w = out.shape[:2]
    cx, cy = w / 2.0, h / 2.0
    cv2.drawMarker(out, (int(round(cx)), int(round(cy))), YELLOW, cv2.MARKER_CROSS, 24, 1)
    lines = ["%s  frame %d  %.1f ms" % (backend, frame_index, frame_ms)]
    if not points:
        lines.append("no query")
    if points:  # the error vector of the first point, under the markers
        cv2.line(out, (int(round(cx)), int(round(cy))),
                 (int(round(points[0].u)), int(round(points[0].v))),
                 YELLOW, 1, cv2.LINE_AA)
    for p in points:
        px, py = p.u, p.v
        colour = GREEN if p.visible else RED
        centre = (int(round(px * 4)), int(round(py * 4)))
        cv2.circle(out, centre, 8 * 4, colour, 2 if p.fresh else 1, cv2.LINE_AA, shift=2)
        cv2.circle(out, centre, 2 * 4, colour, -1, cv2.LINE_AA, shift=2)
        _text(out, str(p.id), (int(px) + 10, int(py) - 10), 0.5, colour)
        err = math.hypot(p.u - cx, p.v - cy)
        lines.append("id %d (%.1f, %.1f) err %.1f px conf %.2f %s%s"
                     % (p.id, p.u, p.v, err, p.confidence,
                        "visible" if p.visible else "NOT VISIBLE", "" if p.fresh else " (old)"))
    for i, line in enumerate(lines[:8]):
        _text(out, line, (8, 20 + 18 * i))
    return out
