"""Synthetic image sequences with exact ground truth, for tests and benchmarks (no ROS).

A smooth random texture (a plane) moves in front of the camera with a known affine motion
(translation along a smooth path, small rotation and scale); optionally a textured vertical
bar (the occluder) sweeps across the image. Ground truth is exact: a texture point p appears at
M_k p in frame k (OpenCV convention, 0 = centre of pixel 0), and is visible unless the bar
covers it.
"""

import math

import cv2
import numpy as np


def smooth_texture(height, width, seed, sigmas=(1.5, 4.0, 10.0)):
    """uint8 texture: a sum of blurred noise at several scales, contrast-stretched."""
    rng = np.random.default_rng(seed)
    acc = np.zeros((height, width), np.float32)
    for i, sigma in enumerate(sigmas):
        noise = rng.standard_normal((height, width)).astype(np.float32)
        blurred = cv2.GaussianBlur(noise, (0, 0), sigma)
        acc += blurred / (blurred.std() + 1e-6) * (1.0 / (i + 1))
    acc = (acc - acc.mean()) / (acc.std() + 1e-6)
    return np.clip(128.0 + 45.0 * acc, 0, 255).astype(np.uint8)


class MovingPlaneSequence:
    """A textured plane under a smooth affine motion, optionally crossed by a textured bar."""

    def __init__(self, width=640, height=480, num_frames=90, seed=0, occluder=True,
                 occluder_start=45, occluder_speed=12.0, occluder_width=70,
                 motion_amplitude=(40.0, 25.0), rotation_deg=2.0, scale_amplitude=0.02,
                 zoom_per_frame=0.0):
        self.width, self.height, self.num_frames = width, height, num_frames
        margin = 200
        tex_h, tex_w = height + 2 * margin, width + 2 * margin
        gray = smooth_texture(tex_h, tex_w, seed)
        tint = smooth_texture(tex_h, tex_w, seed + 1, sigmas=(20.0,))
        # Coloured RGB texture: the grey texture modulated per channel.
        self._texture = np.dstack([gray, (0.7 * gray + 0.3 * tint).astype(np.uint8),
                                   (0.5 * gray + 0.5 * (255 - tint)).astype(np.uint8)])
        self._margin = margin
        self._amp = motion_amplitude
        self._rot = math.radians(rotation_deg)
        self._scale_amp = scale_amplitude
        self._zoom = zoom_per_frame  # steady zoom about the image centre, as when approaching
        self.occluder = occluder
        self.occluder_start = occluder_start
        self.occluder_speed = occluder_speed
        self.occluder_width = occluder_width
        self._occ_texture = np.dstack([smooth_texture(height, width, seed + 7,
                                                      sigmas=(1.0, 3.0))] * 3)
        self._occ_texture = (0.6 * self._occ_texture).astype(np.uint8)

    def transform(self, k):
        """2x3 affine M_k: texture pixel -> image pixel in frame k."""
        phase = 2.0 * math.pi * k / 120.0
        tx = -self._margin + self._amp[0] * math.sin(phase)
        ty = -self._margin + self._amp[1] * math.sin(0.7 * phase + 0.4)
        angle = self._rot * math.sin(0.5 * phase)
        scale = (1.0 + self._scale_amp * math.sin(0.8 * phase)) * (1.0 + self._zoom) ** k
        # Rotate and scale about the image centre.
        cx, cy = self.width / 2.0, self.height / 2.0
        c, s = scale * math.cos(angle), scale * math.sin(angle)
        rot = np.array([[c, -s, cx - c * cx + s * cy], [s, c, cy - s * cx - c * cy]])
        trans = np.array([[1.0, 0.0, tx], [0.0, 1.0, ty], [0.0, 0.0, 1.0]])
        return rot @ trans

    def occluder_x_range(self, k):
        """[x0, x1) image columns covered by the bar in frame k, or None."""
        if not self.occluder or k < self.occluder_start:
            return None
        x0 = -self.occluder_width + self.occluder_speed * (k - self.occluder_start)
        if x0 >= self.width:
            return None
        return x0, x0 + self.occluder_width

    def frame(self, k):
        """RGB uint8 image of frame k."""
        img = cv2.warpAffine(self._texture, self.transform(k), (self.width, self.height),
                             flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        rng = self.occluder_x_range(k)
        if rng is not None:
            x0, x1 = int(math.floor(max(rng[0], 0))), int(math.ceil(min(rng[1], self.width)))
            if x1 > x0:
                img[:, x0:x1] = self._occ_texture[:, x0:x1]
        return img

    def track(self, x0, y0, k0=0):
        """Ground truth of the point (x0, y0) of frame k0: [(x, y, visible) for every frame]."""
        m0 = np.vstack([self.transform(k0), [0.0, 0.0, 1.0]])
        p = np.linalg.solve(m0, np.array([x0, y0, 1.0]))
        out = []
        for k in range(self.num_frames):
            x, y = self.transform(k) @ p
            rng = self.occluder_x_range(k)
            visible = rng is None or not (rng[0] <= x < rng[1])
            visible = visible and 0.0 <= x < self.width and 0.0 <= y < self.height
            out.append((float(x), float(y), bool(visible)))
        return out

    def occluder_distance(self, k, x):
        """Horizontal distance [px] from column x to the bar in frame k (inf when absent)."""
        rng = self.occluder_x_range(k)
        if rng is None:
            return math.inf
        if rng[0] <= x < rng[1]:
            return 0.0
        return min(abs(x - rng[0]), abs(x - rng[1]))
