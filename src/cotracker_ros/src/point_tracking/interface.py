"""The tracker interface shared by every backend (no ROS).

Pixel convention (as pruning_msgs/TrackerQuery, OpenCV and ROS camera_info): u is the column,
v the row, in pixels, with the centre of pixel (i, j) at (u, v) = (i, j); a query must lie on
the image, -0.5 <= u < width - 0.5 and -0.5 <= v < height - 0.5. Backends use the same.

Frames are identified by a stamp (any hashable, e.g. the image stamp in nanoseconds) so that a
query picked on an earlier image can be applied on that image while the tracker still holds it
(a ring buffer of the last `frame_buffer_size` frames), else on the newest frame.
"""

import abc
import collections
import math

import numpy as np


def fmt(x):
    """A number for a message, at most 13 characters whatever its value: "%.2f" below 1e6 in
    magnitude (a pixel), else "%.6g" (1e+300, inf, nan): a query at 1e300 once printed a
    300-digit number."""
    x = float(x)
    return "%.2f" % x if abs(x) < 1e6 else "%.6g" % x


class QueryError(ValueError):
    """A query that was rejected; the message says why. The tracker state is unchanged."""


class TrackedPoint(collections.namedtuple(
        "TrackedPoint", ["id", "u", "v", "visible", "confidence", "fresh"])):
    """One query's estimate in one frame (interface pixel convention, confidence in [0, 1])."""


class PointTracker(abc.ABC):
    """Start with query pixels on a frame, update with each new frame, get (u, v, vis, conf).

    Subclasses implement _process_frame, _add_query, _remove_query and _held_frame_indices.
    """

    name = "base"

    def __init__(self, frame_buffer_size):
        if frame_buffer_size < 1:
            raise ValueError("frame_buffer_size must be >= 1, got %r" % (frame_buffer_size,))
        self._stamps = collections.deque(maxlen=frame_buffer_size)  # (stamp, frame_index)
        self._frame_index = -1
        self._image_size = None  # (width, height)
        self._query_ids = []

    @property
    def query_ids(self):
        """Ids of the live queries, in the order they were added."""
        return list(self._query_ids)

    @property
    def image_size(self):
        """(width, height) of the frames seen so far, or None before the first frame."""
        return self._image_size

    @property
    def frame_index(self):
        """Index of the newest frame (0 for the first one), -1 before any frame."""
        return self._frame_index

    def update(self, image, stamp=None):
        """Feeds the next frame (HxWx3 uint8 RGB); returns a TrackedPoint per live query."""
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ValueError("image must be HxWx3 uint8 RGB, got shape %s dtype %s"
                             % (image.shape, image.dtype))
        size = (image.shape[1], image.shape[0])
        if self._image_size is not None and size != self._image_size:
            raise ValueError("image size changed from %s to %s" % (self._image_size, size))
        self._image_size = size
        self._frame_index += 1
        self._stamps.append((stamp, self._frame_index))
        internal = self._process_frame(image, self._frame_index)
        return [TrackedPoint(qid, x, y,
                             bool(vis), float(min(max(conf, 0.0), 1.0)), bool(fresh))
                for qid, (x, y, vis, conf, fresh) in
                ((qid, internal[qid]) for qid in self._query_ids)]

    def check_query(self, query_id, u, v):
        """Raises QueryError when (u, v) cannot start a query with this id now."""
        if self._image_size is None:
            raise QueryError("query %d rejected: no image received yet" % query_id)
        if not (math.isfinite(u) and math.isfinite(v)):
            raise QueryError("query %d rejected: u, v must be finite, got (%s, %s)"
                             % (query_id, fmt(u), fmt(v)))
        width, height = self._image_size
        if not (-0.5 <= u < width - 0.5 and -0.5 <= v < height - 0.5):
            raise QueryError("query %d rejected: (%s, %s) lies outside the %dx%d image"
                             % (query_id, fmt(u), fmt(v), width, height))
        if query_id in self._query_ids:
            raise QueryError("query %d rejected: id already in use (remove it first)" % query_id)

    def add_query(self, query_id, u, v, stamp=None):
        """Starts tracking (u, v) picked on the frame with this stamp (else the newest frame).

        Returns (frame_index used, True when the stamp was found among the held frames).
        Raises QueryError (state unchanged) for a NaN or outside pixel or a duplicate id.
        """
        self.check_query(query_id, u, v)
        held = set(self._held_frame_indices())
        index, found = self._frame_index, False
        if stamp is not None:
            for held_stamp, held_index in self._stamps:
                if held_stamp == stamp and held_index in held:
                    index, found = held_index, True
        self._add_query(query_id, u, v, index)
        self._query_ids.append(query_id)
        return index, found

    def remove_query(self, query_id):
        """Stops tracking a query; QueryError when the id is unknown."""
        if query_id not in self._query_ids:
            raise QueryError("remove rejected: no live query with id %d" % query_id)
        self._remove_query(query_id)
        self._query_ids.remove(query_id)

    @abc.abstractmethod
    def _process_frame(self, image, frame_index):
        """Returns {query_id: (u, v, visible, confidence, fresh)}."""

    @abc.abstractmethod
    def _add_query(self, query_id, x, y, frame_index):
        """Adds a query at pixel (x, y) on a held frame."""

    @abc.abstractmethod
    def _remove_query(self, query_id):
        """Forgets a query."""

    @abc.abstractmethod
    def _held_frame_indices(self):
        """Indices of the frames a query may still be applied on."""
