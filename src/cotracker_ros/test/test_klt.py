"""klt backend on a synthetic moving plane with exact ground truth (no ROS)."""

import math

import cv2
import numpy as np
import pytest

from point_tracking.interface import QueryError
from point_tracking.klt import KltOptions, KltTracker, _Query
from point_tracking.synthetic import MovingPlaneSequence, smooth_texture

NUM_FRAMES = 72


@pytest.fixture(scope="module")
def sequence():
    seq = MovingPlaneSequence(num_frames=NUM_FRAMES, seed=3)
    return seq, [seq.frame(k) for k in range(NUM_FRAMES)]


def run(tracker, frames, queries, start=0):
    """queries: {id: (x, y)} internal pixels on frame `start`; returns per-frame outputs."""
    outputs = []
    for k, frame in enumerate(frames):
        out = tracker.update(frame, stamp=k)
        if k == start:
            for qid, (x, y) in queries.items():
                tracker.add_query(qid, x, y, stamp=k)
        outputs.append({p.id: p for p in out})
    return outputs


def errors(seq, outputs, qid, x0, y0, start=0):
    truth = seq.track(x0, y0, start)
    rows = []
    for k in range(start + 1, len(outputs)):
        p = outputs[k][qid]
        x, y, vis = truth[k]
        rows.append((k, math.hypot(p.u - x, p.v - y), p.visible, vis, p.confidence,
                     seq.occluder_distance(k, x)))
    return rows


def test_subpixel_before_occlusion_and_reacquired_after(sequence):
    seq, frames = sequence
    x0, y0 = 100.0, 300.0
    rows = errors(seq, run(KltTracker(), frames, {7: (x0, y0)}), 7, x0, y0)
    before = [e for k, e, _, _, _, d in rows if d > 25 and k < seq.occluder_start + 5]
    assert len(before) > 40
    assert np.mean(before) <= 0.5, "mean error before the occlusion %.3f px" % np.mean(before)
    assert all(vis for _, _, vis, _, _, d in rows[:len(before)])
    occluded = [k for k, _, _, gt, _, _ in rows if not gt]
    assert len(occluded) >= 4, "the occluder must cover the point"
    # While covered the tracker must say so.
    covered_reports = [vis for k, _, vis, gt, _, _ in rows if not gt]
    assert not any(covered_reports), "reported visible under the occluder"
    assert all(c < 0.5 for _, _, vis, gt, c, _ in rows if not gt)
    # Re-acquired: visible and accurate within 3 frames after the occluder has left.
    last_occluded = max(occluded)
    after = [r for r in rows if r[0] > last_occluded + 3]
    assert len(after) >= 5
    assert all(vis for _, _, vis, _, _, _ in after), "not re-acquired after the occlusion"
    assert max(e for _, e, _, _, _, _ in after) < 1.0, "re-acquired at the wrong place"


def test_several_queries_added_and_removed_during_a_run(sequence):
    seq, frames = sequence
    tracker = KltTracker()
    pts = {1: (320.0, 240.0), 2: (500.0, 120.0)}
    late = (200.0, 150.0)
    for k in range(30):
        out = {p.id: p for p in tracker.update(frames[k], stamp=k)}
        if k == 0:
            for qid, (x, y) in pts.items():
                tracker.add_query(qid, x, y)
            assert tracker.query_ids == [1, 2]
        if k == 10:
            tracker.add_query(3, late[0], late[1])
        if k == 20:
            tracker.remove_query(1)
        if k == 25:
            assert set(out) == {2, 3}
            for qid, (x, y, k0) in {2: (*pts[2], 0), 3: (*late, 10)}.items():
                tx, ty, _ = seq.track(x, y, k0)[k]
                assert math.hypot(out[qid].u - tx, out[qid].v - ty) < 0.5
                assert out[qid].visible and out[qid].fresh and out[qid].confidence > 0.5
        elif 10 < k < 20:
            assert set(out) == {1, 2, 3}


def test_query_on_an_earlier_held_frame(sequence):
    seq, frames = sequence
    tracker = KltTracker(frame_buffer_size=10)
    for k in range(12):
        tracker.update(frames[k], stamp=1000 + k)
    x0, y0 = 250.0, 200.0  # picked on frame 7
    index, found = tracker.add_query(4, x0, y0, stamp=1007)
    assert (index, found) == (7, True)
    index, found = tracker.add_query(5, x0, y0, stamp=1000)  # no longer held
    assert (index, found) == (11, False)
    out = {p.id: p for p in tracker.update(frames[12], stamp=1012)}
    tx, ty, _ = seq.track(x0, y0, 7)[12]
    assert math.hypot(out[4].u - tx, out[4].v - ty) < 0.5
    tx, ty, _ = seq.track(x0, y0, 11)[12]
    assert math.hypot(out[5].u - tx, out[5].v - ty) < 0.5


@pytest.mark.parametrize("u, v, why", [
    (float("nan"), 10.0, "finite"), (10.0, float("inf"), "finite"), (-0.6, 10.0, "outside"),
    (640.0, 10.0, "outside"), (10.0, 480.0, "outside")])
def test_bad_queries_are_rejected_and_change_nothing(sequence, u, v, why):
    _, frames = sequence
    tracker = KltTracker()
    tracker.update(frames[0])
    tracker.add_query(1, 10.0, 10.0)
    with pytest.raises(QueryError, match=why):
        tracker.add_query(2, u, v)
    with pytest.raises(QueryError, match="already in use"):
        tracker.add_query(1, 20.0, 20.0)
    with pytest.raises(QueryError, match="no live query with id 9"):
        tracker.remove_query(9)
    assert tracker.query_ids == [1]
    assert [p.id for p in tracker.update(frames[1])] == [1]


def test_query_before_any_image_is_rejected():
    with pytest.raises(QueryError, match="no image"):
        KltTracker().add_query(1, 1.0, 1.0)


def test_no_query_gives_no_points(sequence):
    _, frames = sequence
    tracker = KltTracker()
    assert tracker.update(frames[0]) == [] and tracker.update(frames[1]) == []


def test_stays_locked_through_an_approach_zoom():
    """The camera approaching a branch from 0.55 m to 0.20 m zooms the target ~2.7x: the
    tracker must keep it visible and accurate (key-frame renewal), not drop it as lost."""
    frames_count = 100
    seq = MovingPlaneSequence(num_frames=frames_count, seed=5, occluder=False,
                              motion_amplitude=(15.0, 10.0), rotation_deg=1.0,
                              scale_amplitude=0.0, zoom_per_frame=0.010)
    frames = [seq.frame(k) for k in range(frames_count)]
    x0, y0 = 352.0, 223.0
    outputs = run(KltTracker(), frames, {1: (x0, y0)})
    rows = errors(seq, outputs, 1, x0, y0)
    assert (1.01 ** frames_count) > 2.6
    assert all(visible for _, _, visible, _, _, _ in rows), "lost during the zoom"
    mean_error = np.mean([e for _, e, _, _, _, _ in rows])
    assert mean_error < 1.0, "mean error through the zoom %.2f px" % mean_error


@pytest.mark.parametrize("x0, y0", [(352.0, 223.0), (300.0, 260.0), (340.0, 250.0)])
def test_no_drift_through_an_approach_zoom(x0, y0):
    """The error at the end of a 2.7x zoom is what the servo's final error is made of: the
    zoomed first frame anchors the point without the drift that renewed key frames add up
    (1.2-3.2 px at the end with scale_anchor false on these points, 0.09-0.13 px with it)."""
    frames_count = 100
    seq = MovingPlaneSequence(num_frames=frames_count, seed=5, occluder=False,
                              motion_amplitude=(15.0, 10.0), rotation_deg=1.0,
                              scale_amplitude=0.0, zoom_per_frame=0.010)
    frames = [seq.frame(k) for k in range(frames_count)]
    final = {}
    for scale_anchor in (True, False):
        tracker = KltTracker(KltOptions(scale_anchor=scale_anchor))
        rows = errors(seq, run(tracker, frames, {1: (x0, y0)}), 1, x0, y0)
        assert all(visible for _, _, visible, _, _, _ in rows)
        final[scale_anchor] = rows[-1][1]
    assert final[True] < 0.4, "final error after the zoom %.2f px" % final[True]
    assert final[True] < final[False], final


def test_a_jump_beyond_the_motion_gate_is_not_followed():
    """An image displaced 12 px at once (more than max_motion_change_px): LK would follow it
    (on an orchard, onto another piece of the same bark); the gate reports the point invisible
    in that frame and the search re-acquires it at its place in the next."""
    frames_count, jump_frame, jump_px = 60, 30, 12
    seq = MovingPlaneSequence(num_frames=frames_count, seed=3, occluder=False)
    frames = [f if k < jump_frame else np.roll(f, jump_px, axis=1)
              for k, f in enumerate(seq.frame(k) for k in range(frames_count))]
    truth = seq.track(320.0, 240.0)
    gated = run(KltTracker(KltOptions(max_motion_change_px=5.0)), frames, {1: (320.0, 240.0)})
    ungated = run(KltTracker(KltOptions(max_motion_change_px=1e3)), frames, {1: (320.0, 240.0)})
    assert ungated[jump_frame][1].visible, "the test's jump must be one that LK follows"
    assert not gated[jump_frame][1].visible
    for k in range(jump_frame + 1, frames_count):
        point = gated[k][1]
        assert point.visible, "not re-acquired after the jump (frame %d)" % k
        error = math.hypot(point.u - truth[k][0] - jump_px, point.v - truth[k][1])
        assert error < 0.5, "frame %d: %.2f px from the truth" % (k, error)


STREAK_SIGMA = 25.0


def streaked_branch_sequence(frames_count, shift_per_frame, seed=11):
    """A horizontal branch 24 px thick whose bark is streaked along it (noise blurred much
    more along the branch than across it: little texture along its axis, the aperture
    problem) on a textured background, the whole scene translating by shift_per_frame (x, y)
    [px] per frame. Returns the colour frames and truth(k, x0, y0): the image position at
    frame k of the point (x0, y0) of frame 0."""
    width, height, margin = 640, 480, 150
    canvas = smooth_texture(height + 2 * margin, width + 2 * margin, seed).astype(np.float32)
    noise = np.random.default_rng(seed).standard_normal((24, width + 2 * margin))
    bark = cv2.GaussianBlur(noise.astype(np.float32), (0, 0), sigmaX=STREAK_SIGMA, sigmaY=1.5)
    top = margin + 228
    canvas[top:top + 24, :] = 128.0 + 40.0 * bark / bark.std()
    frames = []
    for k in range(frames_count):
        dx, dy = k * shift_per_frame[0], k * shift_per_frame[1]
        warp = np.float32([[1, 0, dx - margin], [0, 1, dy - margin]])
        gray = cv2.warpAffine(canvas, warp, (width, height), flags=cv2.INTER_LINEAR)
        frames.append(cv2.cvtColor(np.clip(gray, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR))
    return frames, lambda k, x0, y0: (x0 + k * shift_per_frame[0], y0 + k * shift_per_frame[1])


def test_a_point_on_a_streaked_branch_does_not_slide_along_it():
    """LK inside the point's window sees no motion along a streaked branch and stays behind
    (trial 23 of seeds 21000 ended 27 px off that way, 5.6 px here); the corners around the
    point (support points) see the motion and correct the estimate along the branch's axis."""
    frames_count = 80
    frames, truth = streaked_branch_sequence(frames_count, (0.75, 0.2))
    x0, y0 = 320.0, 240.0
    final = {}
    for support_points in (12, 0):
        outputs = run(KltTracker(KltOptions(support_points=support_points)), frames,
                      {1: (x0, y0)})
        x, y = truth(frames_count - 1, x0, y0)
        final[support_points] = math.hypot(outputs[-1][1].u - x, outputs[-1][1].v - y)
    assert final[0] > 3.0, "the test's branch must show the aperture problem: %r" % final
    assert final[12] < 0.5, "final error on the streaked branch %.2f px" % final[12]


def turning_bark_sequence(frames_count, degrees_per_frame, seed=4):
    """Fine-grained bark (noise blurred by 0.7 px) turning steadily about the image centre
    while it drifts, resampled without interpolation as a renderer's texture lookup is: the
    patch at the point changes by ~0.12 NCC from one frame to the next (aliasing) while its
    match with the first frame only falls slowly as it turns. Returns the colour frames and
    truth(k, x0, y0): where the point (x0, y0) of frame 0 is in frame k."""
    noise = np.random.default_rng(seed).standard_normal((900, 1100)).astype(np.float32)
    bark = cv2.GaussianBlur(noise, (0, 0), 0.7)
    bark = np.clip(128.0 + 45.0 * bark / bark.std(), 0, 255).astype(np.float32)
    warps = []
    for k in range(frames_count):
        angle = math.radians(degrees_per_frame * k)
        c, s = math.cos(angle), math.sin(angle)
        cx, cy = 320.0 + 0.6 * k, 240.0 + 0.3 * k  # the bark's centre (550, 450) goes here
        warps.append(np.array([[c, -s, cx - c * 550.0 + s * 450.0],
                               [s, c, cy - s * 550.0 - c * 450.0]]))
    frames = [cv2.cvtColor(cv2.warpAffine(bark, w, (640, 480), flags=cv2.INTER_NEAREST)
                           .astype(np.uint8), cv2.COLOR_GRAY2BGR) for w in warps]

    def truth(k, x0, y0):
        on_bark = np.linalg.solve(np.vstack([warps[0], [0.0, 0.0, 1.0]]), [x0, y0, 1.0])
        return warps[k] @ on_bark

    return frames, truth


def test_a_turning_aliased_point_stays_visible():
    """The arm turning the camera as it aligns changes the point's patch slowly, but on a
    rendered texture the patch also flickers from frame to frame (aliasing). The template is
    renewed when its match falls slowly (by <= 0.1 NCC a frame); a test on the frame-to-frame
    change itself (NCC >= 0.95) never renewed it there, so the point went invisible while still
    tracked (trial 7 of seeds 1000 on one path: frames 68-74, then re-acquired 40 px off)."""
    frames_count = 100
    frames, truth = turning_bark_sequence(frames_count, 0.3)
    x0, y0 = 330.0, 245.0
    outputs = run(KltTracker(), frames, {1: (x0, y0)})
    hidden = [k for k in range(1, frames_count) if not outputs[k][1].visible]
    assert not hidden, "reported invisible at frames %s" % hidden
    x, y = truth(frames_count - 1, x0, y0)
    final = math.hypot(outputs[-1][1].u - x, outputs[-1][1].v - y)
    assert final < 1.5, "final error after a 30 degree turn %.2f px" % final


@pytest.mark.parametrize("degrees_per_frame", [0.3, 0.6])
def test_a_turning_camera_is_followed_by_the_drift_anchor(degrees_per_frame):
    """The servo's cut orientation rolls the camera by up to 0.6 deg a frame. With
    follow_turns the support points' turn is fitted and the drift anchor's reference is turned
    with it; without (the default, a camera that keeps its orientation) the anchor cannot
    confirm the point and the frame-to-frame LK drifts (1.2-1.4 px after 100 frames here; 3-4 px
    mean tracker error in the servo's trials on the development seeds, 0.1-0.4 px with it)."""
    frames_count = 100
    frames, truth = turning_bark_sequence(frames_count, degrees_per_frame)
    x0, y0 = 330.0, 245.0
    final = {}
    for follow_turns in (True, False):
        outputs = run(KltTracker(KltOptions(follow_turns=follow_turns)), frames, {1: (x0, y0)})
        assert all(outputs[k][1].visible for k in range(1, frames_count))
        x, y = truth(frames_count - 1, x0, y0)
        final[follow_turns] = math.hypot(outputs[-1][1].u - x, outputs[-1][1].v - y)
    assert final[False] > 1.0, "the test must show the drift without the turn: %r" % final
    assert final[True] < 0.3, final


def test_turns_are_followed_only_when_asked_and_beyond_the_deadband():
    """Off by default (tracker.yaml, KltOptions); on, a turn below turn_deadband leaves the
    zoom-and-shift fit in charge: with the deadband above the sequence's turn the estimates are
    those of a tracker that does not follow turns."""
    assert KltOptions().follow_turns is False
    frames_count = 40
    frames, _ = turning_bark_sequence(frames_count, 0.3)
    tracks = []
    for options in (KltOptions(), KltOptions(follow_turns=True, turn_deadband=0.49),
                    KltOptions(follow_turns=True)):
        outputs = run(KltTracker(options), frames, {1: (330.0, 245.0)})
        tracks.append([(o[1].u, o[1].v, o[1].visible, o[1].confidence) for o in outputs[1:]])
    assert tracks[0] == tracks[1]
    assert tracks[2] != tracks[0]


def repeating_bark_sequence(frames_count, speed, stop_frame, hidden, period=18, seed=7):
    """A horizontal branch whose bark repeats every `period` px (a look-alike one period along)
    on a textured background, the scene moving right at `speed` px per frame until stop_frame,
    then still; a dark bar hides the point in the frames of `hidden`. Returns the colour
    frames and truth(k, x0, y0)."""
    width, height, margin = 640, 480, 200
    canvas = smooth_texture(height + 2 * margin, width + 2 * margin, seed).astype(np.float32)
    tile = np.random.default_rng(seed).uniform(60, 200, (20, period)).astype(np.float32)
    tile = cv2.GaussianBlur(np.tile(tile, (3, 3)), (0, 0), 1.0)[20:40, period:2 * period]
    top = margin + 230
    canvas[top:top + 20, :] = np.tile(tile, (1, canvas.shape[1] // period + 1))[:, :canvas.shape[1]]
    shifts = np.cumsum([0.0] + [speed if k < stop_frame else 0.0 for k in range(frames_count - 1)])
    frames = []
    for k in range(frames_count):
        warp = np.float32([[1, 0, shifts[k] - margin], [0, 1, -margin]])
        gray = cv2.warpAffine(canvas, warp, (width, height), flags=cv2.INTER_LINEAR)
        if k in hidden:
            centre = int(320 + shifts[k])
            gray[:, centre - 14:centre + 14] = 40.0
        frames.append(cv2.cvtColor(np.clip(gray, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR))
    return frames, lambda k, x0, y0: (x0 + shifts[k], y0)


def test_a_point_lost_while_the_motion_changes_is_found_where_its_support_says():
    """Hidden for 3 frames while the scene, moving 3 px a frame, stops: the last velocity
    predicts the point 9 px past its place, and the nearest look-alike of the repeating bark
    wins the search (18 px off, one period along, as trial 25 of seeds 21000 in closed loop).
    The support points, tracked through the loss, say the scene stopped: the search finds the
    point itself."""
    frames_count = 45
    frames, truth = repeating_bark_sequence(frames_count, 3.0, 20, {20, 21, 22})
    final = {}
    for support_points in (12, 0):
        outputs = run(KltTracker(KltOptions(support_points=support_points)), frames,
                      {1: (320.0, 240.0)})
        assert not any(outputs[k][1].visible for k in (20, 21, 22)), "visible under the bar"
        assert all(outputs[k][1].visible for k in range(23, frames_count)), "not re-acquired"
        x, y = truth(frames_count - 1, 320.0, 240.0)
        final[support_points] = math.hypot(outputs[-1][1].u - x, outputs[-1][1].v - y)
    assert final[0] > 15.0, "the test's look-alike must win without support: %r" % final
    assert final[12] < 0.5, "re-acquired %.2f px from the point" % final[12]


# -- support at another depth (docs/tracker.md, "Support at another depth") ------------------
BRANCH_POINT = np.array([200.0, 240.0])
BRANCH_MOTION = np.array([1.0, 0.5])  # px a frame, mostly along the branch (x)
KNOTS = (-17.0, 13.0, 29.0, -33.0)  # x of dark knots from the point, outside its window
SUPPORT_DEPTH = dict(support_parallax_memory=15, along_anchor_contrast=0.1)


def _branch_image(offset, knots=()):
    """Bark streaked along x (its pattern runs along the branch, the aperture problem at its
    worst for the point's window), with dark knots on the branch at the given x from
    BRANCH_POINT, all moved by offset."""
    ys, xs = np.mgrid[0:480, 0:640].astype(np.float64)
    xs, ys = xs - offset[0], ys - offset[1]
    image = 128.0 + 30.0 * np.sin(ys / 2.0)
    for dx in knots:
        image -= 90.0 * np.exp(-((xs - BRANCH_POINT[0] - dx) ** 2
                                 + (ys - BRANCH_POINT[1]) ** 2) / (2 * 2.5 ** 2))
    return np.clip(image, 0, 255).astype(np.uint8)


def _corrected_track(options, lk_sees_along, support_ratio, knots=(), frames=60):
    """The error along the branch after `frames` frames of _aperture_correction: the branch
    image moves by BRANCH_MOTION a frame; LK sees the motion across the branch (y) and
    `lk_sees_along` of the motion along it; the support says support_ratio times the true
    motion (1 = corners at the branch's depth, 1.1 = on a nearer trunk)."""
    tracker = KltTracker(options)
    query = _Query(BRANCH_POINT.copy())
    tracker._set_reference(query, _branch_image(np.zeros(2), knots), query.pos)
    truth, estimate = query.pos.copy(), query.pos.copy()
    for k in range(1, frames + 1):
        truth = truth + BRANCH_MOTION
        seen_by_lk = estimate + BRANCH_MOTION * np.array([lk_sees_along, 1.0])
        estimate = tracker._aperture_correction(query, _branch_image(k * BRANCH_MOTION, knots),
                                                seen_by_lk, estimate,
                                                support_ratio * BRANCH_MOTION)
    return abs(estimate[0] - truth[0])


@pytest.mark.parametrize("support_ratio", [1.1, 0.9])
def test_a_support_at_another_depth_is_not_followed_along_the_branch(support_ratio):
    """Corners on a nearer (or farther) trunk move more (less) than the point, along its branch
    as across it, and the correction along the branch then slides the point (trial 37 of seeds
    41000: 20.8 mm, with LK alone 0.5 mm on the same frames). With support_parallax_memory the
    support is not used once its motion across the branch, where the point's own LK is right,
    differs from the point's by more than support_parallax_max (5 %)."""
    off = _corrected_track(KltOptions(), 1.0, support_ratio)
    for options in (KltOptions(support_parallax_memory=15), KltOptions(**SUPPORT_DEPTH)):
        on = _corrected_track(options, 1.0, support_ratio)
        assert off > 4.0, "the test's support must mislead without the check: %.2f px" % off
        assert on < 1.0, "slid %.2f px along the branch with the check" % on


def test_a_support_at_the_branch_s_depth_still_carries_a_point_lk_cannot_move():
    """The check leaves a support that moves with the point alone: where LK sees no motion
    along the streaks, the support still carries the point (trial 23 of seeds 21000 needs it:
    8.0 mm without support points, 0.96 mm with them, with the check or without)."""
    for options in (KltOptions(), KltOptions(support_parallax_memory=15),
                    KltOptions(**SUPPORT_DEPTH)):
        assert _corrected_track(options, 0.0, 1.0) < 0.5


def test_without_its_support_the_point_is_held_by_the_knots_along_its_branch():
    """Where the check refuses the support and LK slides along the streaks (trial 24 of seeds
    81000: 3 px in 20 frames), the knots farther along the branch still pin the point: the
    drift anchor's reference seen as a strip along the branch has a clear peak there. Without
    knots the strip has none, and the point keeps LK's estimate, to the bit."""
    gate = _corrected_track(KltOptions(support_parallax_memory=15), 0.0, 1.1, KNOTS)
    held = _corrected_track(KltOptions(**SUPPORT_DEPTH), 0.0, 1.1, KNOTS)
    assert gate > 30.0, "the test's LK must slide without its support: %.2f px" % gate
    assert held < 0.5, "%.2f px off the point with the knots" % held
    assert (_corrected_track(KltOptions(**SUPPORT_DEPTH), 0.0, 1.1)
            == _corrected_track(KltOptions(support_parallax_memory=15), 0.0, 1.1))
