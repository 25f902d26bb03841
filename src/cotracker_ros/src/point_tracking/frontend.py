"""What tracker_node decides about its inputs, without ROS (docs/tracker.md, "The node").

The node converts messages (cv_bridge) and publishes; everything it decides lives here, so that
it is tested without a master:

- check_image(): is an image message usable (an encoding cv_bridge converts to rgb8, at least
  MIN_IMAGE_SIDE px a side, a step and a data length that hold the pixels)? ImageError with a
  short message otherwise. An unusable image never reaches the backend, so it cannot fix its
  state (a 1x1 first image once made every later 640x480 image "a size change").
- TrackerFrontend: the backend behind the query cap (max_queries) and the size-change reset,
  the answer to an image it cannot use (the last estimates flagged fresh: false), and the
  query answers (accepted, message) of the service and the topic.
- LiveSkipPolicy: live mode's frame skipping (images older than the budget) and the count of
  images not answered (skipped, or lost in the subscriber queue of 1: header.seq gaps).
- Throttle: a throttled error that says how many were not printed.
- fmt(): numbers in messages, bounded in length whatever their value.
"""

import time

import numpy as np

from point_tracking.interface import QueryError, fmt

# The smallest image side the tracker tracks on [px]. Below it no backend can do its work: the
# klt's Lucas-Kanade window (7 px) at its coarsest pyramid level (max_level 2, x4) spans 28 px
# and its appearance template is 15 px; cotracker3 would upsample such an image > 12x to its
# 384x512 input. Every real camera gives far more (the smallest common mode is 160x120), so an
# image under 32 px a side is a broken message, not a small camera, and is refused.
MIN_IMAGE_SIDE = 32

# The encodings cv_bridge (1.16) converts to rgb8, with their bytes per pixel (16-bit ones
# are scaled to 8 bits, Bayer ones demosaiced). Anything else is refused and named.
ENCODING_BYTES = {
    "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1,
    "rgb16": 6, "bgr16": 6, "rgba16": 8, "bgra16": 8, "mono16": 2,
    "bayer_rggb8": 1, "bayer_bggr8": 1, "bayer_gbrg8": 1, "bayer_grbg8": 1,
    "bayer_rggb16": 2, "bayer_bggr16": 2, "bayer_gbrg16": 2, "bayer_grbg16": 2,
    "yuv422": 2,
}
ACCEPTED_ENCODINGS = tuple(ENCODING_BYTES)

# pruning_msgs/TrackerQuery actions.
ADD, REMOVE = 0, 1

# header.seq gaps larger than this are not counted as lost images: the publisher restarted
# (its seq went back) or another sequence began (a bag looped); 1000 frames is 33 s at 30 fps.
MAX_SEQ_GAP = 1000
UINT32_MAX = 2 ** 32 - 1


class ImageError(ValueError):
    """An image the tracker cannot use; the message says why (bounded length)."""


def short(text, limit=40):
    """repr() of a string from a message, cut to about `limit` characters."""
    text = str(text)
    return repr(text) if len(text) <= limit else repr(text[:limit]) + "..."


def check_size(width, height):
    """Raises ImageError for an image under MIN_IMAGE_SIDE px a side."""
    if width < MIN_IMAGE_SIDE or height < MIN_IMAGE_SIDE:
        raise ImageError("image %dx%d is too small (the tracker needs at least %dx%d px)"
                         % (width, height, MIN_IMAGE_SIDE, MIN_IMAGE_SIDE))


def check_image(width, height, encoding, step, data_len):
    """Raises ImageError unless the image can be converted and tracked; returns the bytes of
    one row of pixels (width x bytes per pixel; the step may add padding after them)."""
    if encoding not in ENCODING_BYTES:
        raise ImageError("unsupported image encoding %s (accepted: %s)"
                         % (short(encoding), ", ".join(ACCEPTED_ENCODINGS)))
    check_size(width, height)
    row_bytes = width * ENCODING_BYTES[encoding]
    if step < row_bytes:
        raise ImageError("image step %d is shorter than a row of %d %s pixels (%d bytes)"
                         % (step, width, encoding, row_bytes))
    if data_len < step * (height - 1) + row_bytes:
        raise ImageError("image data too short: %d bytes for %dx%d %s with step %d"
                         % (data_len, width, height, encoding, step))
    return row_bytes


def strip_padding(data, height, step, row_bytes):
    """The pixel rows of a padded image (step > row_bytes), packed: cv_bridge 1.16 assumes
    step = row_bytes and would read a padded image skewed."""
    buf = np.frombuffer(data, np.uint8, count=min(len(data), step * height))
    if buf.size < step * height:  # the last row's padding may be missing
        buf = np.concatenate([buf, np.zeros(step * height - buf.size, np.uint8)])
    return buf.reshape(height, step)[:, :row_bytes].tobytes()


class TrackerFrontend:
    """One backend behind the node's rules: the query cap, the size-change reset and the
    answer to an unusable image. `make_backend()` builds a fresh backend (PointTracker)."""

    def __init__(self, make_backend, max_queries):
        if max_queries < 1:
            raise ValueError("max_queries must be >= 1, got %r" % (max_queries,))
        self._make_backend = make_backend
        self.backend = make_backend()
        self.max_queries = max_queries
        self._last = {}  # query id -> TrackedPoint of the last tracked image
        self.resets = 0

    def track(self, rgb, stamp=None):
        """Tracks one usable image (HxWx3 uint8 RGB); returns (points, notice).

        An image of another size than the backend's resets the backend (a new one, built by
        make_backend): its queries are dropped, not re-seeded, because a pixel of the old image
        is not known to be the same point in the new one (a camera mode may crop, bin or
        rescale), and a wrong point would be servoed on. notice then says so, naming the
        dropped ids, for the log; the query's owner also sees its id vanish from the tracked
        points, as after a tracker restart, and adds it again on the new images.
        """
        height, width = rgb.shape[:2]
        check_size(width, height)
        notice = None
        old = self.backend.image_size
        if old is not None and old != (width, height):
            dropped = self.backend.query_ids
            self._last = {}
            self.backend = self._make_backend()
            self.resets += 1
            notice = ("image size changed from %dx%d to %dx%d: tracker reset, %s"
                      % (old[0], old[1], width, height,
                         "queries %s dropped (add them again on the new images)"
                         % ", ".join(str(q) for q in dropped) if dropped else "no live query"))
        points = self.backend.update(rgb, stamp)
        self._last = {p.id: p for p in points}
        return points, notice

    def repeat(self):
        """The answer to an image that was not tracked (unusable, or the backend failed): each
        live query's last estimate flagged fresh: false, as when a backend skips a frame (the
        servo holds on it). Queries added since the last tracked image have none yet."""
        return [self._last[q]._replace(fresh=False) for q in self.backend.query_ids
                if q in self._last]

    def apply_query(self, action, query_id, u, v, stamp=None):
        """A TrackerQuery -> (accepted, message); the tracker is unchanged when refused."""
        try:
            if action == ADD:
                self.backend.check_query(query_id, u, v)
                live = len(self.backend.query_ids)
                if live >= self.max_queries:
                    raise QueryError(
                        "query %d rejected: %d queries are live, the most this tracker takes "
                        "(max_queries in tracker.yaml); remove one first"
                        % (query_id, live))
                index, found = self.backend.add_query(query_id, u, v, stamp)
                where = ("on its image" if found else
                         "on the newest image (its own is no longer held)")
                return True, "query %d added at (%s, %s) %s (frame %d)" % (
                    query_id, fmt(u), fmt(v), where, index)
            if action == REMOVE:
                self.backend.remove_query(query_id)
                self._last.pop(query_id, None)
                return True, "query %d removed" % query_id
            return False, "query %d rejected: unknown action %d" % (query_id, action)
        except QueryError as err:
            return False, str(err)


class LiveSkipPolicy:
    """Live mode: an image older than max_age_s when the tracker gets to it is skipped (not
    tracked, not answered); the next answer says how many images went unanswered since the
    previous one: those skipped here and those the subscriber queue (of 1) dropped, known from
    gaps in each publisher's header.seq.

    An image stamped 0 (no stamp) or in the future cannot be judged and is tracked.
    """

    def __init__(self, max_age_s):
        if not max_age_s > 0:
            raise ValueError("max_age_s must be > 0, got %r" % (max_age_s,))
        self.max_age_s = max_age_s
        self._unanswered = 0
        self._last_seq = {}  # publisher -> last header.seq seen
        self.consecutive_skips = 0
        self.skipped_total = 0
        self.dropped_total = 0

    def admit(self, stamp_s, now_s, seq=None, publisher=""):
        """True: track and answer this image; False: skip it (counted)."""
        if seq is not None:
            last = self._last_seq.get(publisher)
            if last is not None and 1 < seq - last <= MAX_SEQ_GAP + 1:
                self._unanswered += seq - last - 1
                self.dropped_total += seq - last - 1
            self._last_seq[publisher] = seq
        if stamp_s > 0 and now_s - stamp_s > self.max_age_s:
            self._unanswered += 1
            self.skipped_total += 1
            self.consecutive_skips += 1
            return False
        self.consecutive_skips = 0
        return True

    def take_unanswered(self):
        """Images not answered since the last call (for the answer being sent), then 0."""
        count, self._unanswered = self._unanswered, 0
        return min(count, UINT32_MAX)


class Throttle:
    """At most one message per period_s (wall clock: the simulator's clock may stand still);
    the message printed says how many were held back since the previous one."""

    def __init__(self, period_s, clock=time.monotonic):
        self.period_s = period_s
        self._clock = clock
        self._last = None
        self._held = 0

    def __call__(self, text):
        """The text to print now, or None to hold this one back."""
        now = self._clock()
        if self._last is not None and now - self._last < self.period_s:
            self._held += 1
            return None
        held, self._held, self._last = self._held, 0, now
        if held:
            text += " (and %d more like it since the last report)" % held
        return text
