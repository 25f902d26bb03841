"""The node's decisions about its inputs (point_tracking.frontend, no ROS), with the real klt."""

import numpy as np
import pytest

from point_tracking.frontend import (ACCEPTED_ENCODINGS, ADD, ENCODING_BYTES, MIN_IMAGE_SIDE,
                                     REMOVE, ImageError, LiveSkipPolicy, Throttle,
                                     TrackerFrontend, check_image, strip_padding)
from point_tracking.interface import fmt
from point_tracking.klt import KltTracker
from point_tracking.synthetic import MovingPlaneSequence


@pytest.fixture(scope="module")
def sequence():
    return MovingPlaneSequence(num_frames=12, seed=5, occluder=False)


def frontend(max_queries=16):
    return TrackerFrontend(KltTracker, max_queries)


# -- images -------------------------------------------------------------------------------------
def test_a_good_image_passes_and_gives_its_row_length():
    assert check_image(640, 480, "rgb8", 1920, 640 * 480 * 3) == 1920
    assert check_image(640, 480, "mono16", 1408, 1408 * 480) == 1280  # padded rows


@pytest.mark.parametrize("width, height", [(0, 0), (1, 1), (MIN_IMAGE_SIDE - 1, 480),
                                           (640, MIN_IMAGE_SIDE - 1)])
def test_an_image_under_the_minimum_size_is_refused(width, height):
    with pytest.raises(ImageError, match="%dx%d is too small" % (width, height)):
        check_image(width, height, "rgb8", 3 * width, 3 * width * height)


@pytest.mark.parametrize("encoding", ["32FC1", "16UC1", "8UC3", "jpeg", "", "RGB8"])
def test_an_unconvertible_encoding_is_refused_naming_it_and_the_accepted_ones(encoding):
    with pytest.raises(ImageError) as err:
        check_image(640, 480, encoding, 1920, 640 * 480 * 3)
    assert "unsupported image encoding %r" % encoding in str(err.value)
    assert "accepted: rgb8, bgr8, rgba8, bgra8, mono8" in str(err.value)


def test_an_encoding_of_any_length_gives_a_short_message():
    with pytest.raises(ImageError) as err:
        check_image(640, 480, "x" * 100000, 1920, 640 * 480 * 3)
    assert len(str(err.value)) < 400


@pytest.mark.parametrize("step, data_len, why", [(1919, 10 ** 7, "step 1919 is shorter"),
                                                 (1920, 1920 * 480 - 1, "data too short")])
def test_a_step_or_data_that_cannot_hold_the_pixels_is_refused(step, data_len, why):
    with pytest.raises(ImageError, match=why):
        check_image(640, 480, "rgb8", step, data_len)


def test_the_encoding_table_is_cv_bridge_s():
    """Each accepted encoding converts to rgb8 with cv_bridge and has the listed pixel size."""
    cv_bridge = pytest.importorskip("cv_bridge")
    sensor_msgs = pytest.importorskip("sensor_msgs.msg")
    bridge = cv_bridge.CvBridge()
    for encoding in ACCEPTED_ENCODINGS:
        dtype, channels = bridge.encoding_to_dtype_with_channels(encoding)
        assert np.dtype(dtype).itemsize * channels == ENCODING_BYTES[encoding], encoding
        msg = sensor_msgs.Image(height=32, width=32, encoding=encoding,
                                step=32 * ENCODING_BYTES[encoding])
        msg.data = bytes(32 * msg.step)
        assert bridge.imgmsg_to_cv2(msg, "rgb8").shape == (32, 32, 3), encoding


def test_padding_is_stripped_row_by_row():
    rows = np.arange(4 * 10, dtype=np.uint8).reshape(4, 10)
    assert strip_padding(rows.tobytes(), 4, 10, 6) == rows[:, :6].tobytes()
    # The last row's padding may be left out of the data.
    assert strip_padding(rows.tobytes()[:-4], 4, 10, 6) == rows[:, :6].tobytes()


# -- the frontend ---------------------------------------------------------------------------------
def test_the_frontend_gives_the_backend_s_exact_numbers(sequence):
    """Good input: the same answers as the bare backend (the campaign's figures stay)."""
    bare, front = KltTracker(), frontend()
    for k in range(sequence.num_frames):
        expected = bare.update(sequence.frame(k), k)
        got, notice = front.track(sequence.frame(k), k)
        assert got == expected and notice is None
        if k == 1:
            bare.add_query(1, 300.0, 220.0, 0)
            assert front.apply_query(ADD, 1, 300.0, 220.0, 0)[0]


def test_queries_beyond_the_cap_are_refused_with_the_key_named(sequence):
    front = frontend(max_queries=3)
    front.track(sequence.frame(0), 0)
    for qid in range(3):
        assert front.apply_query(ADD, qid, 100.0 + 50 * qid, 100.0)[0]
    accepted, message = front.apply_query(ADD, 7, 300.0, 200.0)
    assert not accepted
    assert message == ("query 7 rejected: 3 queries are live, the most this tracker takes "
                       "(max_queries in tracker.yaml); remove one first")
    assert front.backend.query_ids == [0, 1, 2]
    assert front.apply_query(REMOVE, 1, 0.0, 0.0) == (True, "query 1 removed")
    assert front.apply_query(ADD, 7, 300.0, 200.0)[0]


def test_a_query_at_1e300_gets_a_short_refusal(sequence):
    front = frontend()
    front.track(sequence.frame(0), 0)
    accepted, message = front.apply_query(ADD, 1, 1e300, -1e300)
    assert not accepted
    assert message == "query 1 rejected: (1e+300, -1e+300) lies outside the 640x480 image"
    assert front.apply_query(ADD, 1, float("inf"), 3.0)[1] == (
        "query 1 rejected: u, v must be finite, got (inf, 3.00)")


def test_fmt_is_bounded_and_keeps_pixels_as_they_were_printed():
    assert fmt(300.0) == "300.00" and fmt(-0.4999) == "-0.50"
    for x in (1e300, -1e300, 1e6, 123456789.0, float("nan"), float("-inf"), 5e-324):
        assert len(fmt(x)) <= 13, x


def test_a_size_change_resets_the_backend_and_drops_its_queries(sequence):
    front = frontend()
    front.track(sequence.frame(0), 0)
    front.apply_query(ADD, 4, 300.0, 220.0)
    front.apply_query(ADD, 5, 100.0, 100.0)
    small = np.ascontiguousarray(sequence.frame(1)[::2, ::2])
    points, notice = front.track(small, 1)
    assert points == [] and front.backend.query_ids == []
    assert notice == ("image size changed from 640x480 to 320x240: tracker reset, queries 4, 5 "
                      "dropped (add them again on the new images)")
    assert front.backend.image_size == (320, 240) and front.resets == 1
    # Back to 640x480: reset again (no query to drop), and a new query tracks as on a fresh one.
    points, notice = front.track(sequence.frame(2), 2)
    assert notice.endswith("tracker reset, no live query") and front.resets == 2
    assert front.apply_query(ADD, 4, 300.0, 220.0, 2)[0]
    fresh = KltTracker()
    fresh.update(sequence.frame(2), 2)
    fresh.add_query(4, 300.0, 220.0, 2)
    for k in range(3, 8):
        assert front.track(sequence.frame(k), k)[0] == fresh.update(sequence.frame(k), k)


def test_an_image_under_the_minimum_never_reaches_the_backend(sequence):
    front = frontend()
    with pytest.raises(ImageError, match="too small"):
        front.track(np.zeros((1, 1, 3), np.uint8), 0)
    assert front.backend.image_size is None and front.backend.frame_index == -1


def test_an_untracked_image_is_answered_with_the_last_estimates_not_fresh(sequence):
    front = frontend()
    assert front.repeat() == []
    front.track(sequence.frame(0), 0)
    front.apply_query(ADD, 1, 300.0, 220.0)
    last, _ = front.track(sequence.frame(1), 1)
    assert front.repeat() == [p._replace(fresh=False) for p in last] and last[0].fresh
    front.apply_query(REMOVE, 1, 0.0, 0.0)
    assert front.repeat() == []


# -- live mode ------------------------------------------------------------------------------------
def test_live_skips_images_older_than_the_budget_and_counts_them():
    live = LiveSkipPolicy(0.1)
    assert live.admit(10.0, 10.05, seq=1)
    assert not live.admit(10.0, 10.2, seq=2) and not live.admit(10.05, 10.3, seq=3)
    assert live.consecutive_skips == 2
    assert live.admit(10.3, 10.31, seq=4)
    assert live.consecutive_skips == 0
    assert live.take_unanswered() == 2 and live.take_unanswered() == 0


def test_live_counts_images_the_queue_dropped_from_seq_gaps_per_publisher():
    live = LiveSkipPolicy(0.1)
    assert live.admit(1.0, 1.0, seq=10, publisher="/camera")
    assert live.admit(1.0, 1.0, seq=500, publisher="/other")  # another publisher's sequence
    assert live.admit(1.0, 1.0, seq=14, publisher="/camera")  # 11, 12, 13 dropped
    assert live.take_unanswered() == 3
    assert live.admit(1.0, 1.0, seq=2, publisher="/camera")  # the publisher restarted
    assert live.admit(1.0, 1.0, seq=3 + 10 ** 6, publisher="/camera")  # another sequence
    assert live.take_unanswered() == 0


def test_live_tracks_an_image_whose_age_is_unknown():
    live = LiveSkipPolicy(0.1)
    assert live.admit(0.0, 1e9)  # stamp 0: no stamp
    assert live.admit(20.0, 10.0)  # stamped in the future


def test_the_throttle_prints_one_per_period_and_counts_the_others():
    now = [0.0]
    throttle = Throttle(5.0, clock=lambda: now[0])
    assert throttle("bad") == "bad"
    now[0] = 1.0
    assert throttle("bad") is None and throttle("worse") is None
    now[0] = 6.0
    assert throttle("bad") == "bad (and 2 more like it since the last report)"
