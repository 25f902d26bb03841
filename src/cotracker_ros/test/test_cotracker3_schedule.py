"""cotracker3 against the published online predictor's schedule (tiny resolution, no ROS).

The reference below is written from the rules of the published online loop
(facebookresearch/co-tracker: CoTrackerOnlinePredictor, CoTrackerThreeOnline.forward in online
mode, online_demo.py), not from its code, and from the network's own building blocks:
1. window k holds frames 8k .. 8k+15 and is refined once frame 8k+15 has arrived: the first
   refinement is on frames 0-15, whatever frame a query arrives on;
2. the queries (t, x, y) are known from the start (the predictor takes them on its first call);
   a query's features are sampled on its own frame when that frame first enters a window;
3. every window starts each track at its query pixel on all 16 frames, visibility and
   confidence logits 0, except the tracks whose query frame lies in the 8 frames the window
   shares with the previous one: those start from its estimates of those 8 frames, the last
   one repeated on the 8 new frames;
4. the window's estimates replace those of its 16 frames; visible = sigmoid(vis) *
   sigmoid(conf) > 0.6; pixels scaled by (W - 1) / (w - 1) per axis between image and model.
The backend must equal it on every refined frame, by default. The early first window
(cotracker3/early_first_window) must not, or this test could not tell the schedules apart.
"""

import math

import pytest
import torch
import torch.nn.functional as F

from point_tracking.cotracker3 import CoTracker3Options, CoTracker3Tracker
from point_tracking.cotracker3_model import CORR_RADIUS, STRIDE
from point_tracking.synthetic import MovingPlaneSequence

TINY = (64, 96)
ITERS = 2  # the published predictor uses 6; the schedule does not depend on it
NUM_FRAMES = 32  # refinements on frames 15, 23 and 31
S, STEP = 16, 8
QUERY_PIXELS = [(40.5, 50.5), (90.0, 30.0), (20.0, 70.0)]


@pytest.fixture(scope="module")
def frames():
    seq = MovingPlaneSequence(width=128, height=96, num_frames=NUM_FRAMES, occluder=True,
                              motion_amplitude=(6.0, 4.0), seed=5)
    return [seq.frame(k) for k in range(NUM_FRAMES)]


@pytest.fixture(scope="module")
def reference(active_network, frames):
    """reference(query_frames): the published schedule's estimates, computed once each."""
    cache = {}

    def get(query_frames):
        if query_frames not in cache:
            queries = [(t,) + QUERY_PIXELS[i] for i, t in enumerate(query_frames)]
            cache[query_frames] = published_online_reference(active_network, frames, queries)
        return cache[query_frames]
    return get


def published_online_reference(model, frames, queries, threshold=0.6):
    """{window end frame: {query index: {frame: (x, y, visible)}}} by the published rules.

    queries: [(t, x, y)] in image pixels, all known from the start (rule 2).
    """
    height, width = frames[0].shape[:2]
    hm, wm = TINY
    scale = torch.tensor([(wm - 1) / (width - 1), (hm - 1) / (height - 1)])
    video = torch.stack([torch.from_numpy(f).permute(2, 0, 1).float() for f in frames])
    video = 2.0 * (F.interpolate(video, TINY, mode="bilinear", align_corners=True) / 255.0) - 1.0
    t_query = [t for t, _, _ in queries]
    xy_query = torch.tensor([[x, y] for _, x, y in queries]) * scale / STRIDE
    n = len(queries)
    feats = [None] * n
    estimates = {}  # frame -> [n, 4] (x, y, vis logit, conf logit) in feature pixels
    result = {}
    with torch.inference_mode():
        for start in range(0, len(frames) - S + 1, STEP):
            pyramid = model.encode(video[start:start + S])  # re-encoded every window
            for i in range(n):
                if feats[i] is None and start <= t_query[i] < start + S:
                    own = [level[t_query[i] - start][None] for level in pyramid]
                    feats[i] = [f[0] for f in model.query_features(own, xy_query[i:i + 1])]
            # A query whose frame has not entered a window yet takes part with zero features.
            zero = [torch.zeros((2 * CORR_RADIUS + 1) ** 2, level.shape[1]) for level in pyramid]
            query_feats = [torch.stack([(feats[i] or zero)[lvl] for i in range(n)])
                           for lvl in range(len(pyramid))]
            init = torch.cat([xy_query, torch.zeros(n, 2)], dim=1).expand(S, n, 4).clone()
            for i in range(n):
                if start > 0 and t_query[i] < start + STEP:  # rule 3: the shared frames
                    shared = [estimates[f][i] for f in range(start, start + STEP)]
                    init[:, i] = torch.stack(shared + [shared[-1]] * STEP)
            coords, vis, conf = model.forward_window(
                pyramid, query_feats, init[..., :2], init[..., 2], init[..., 3], ITERS,
                pyramid[0].shape[-2:])
            out = torch.cat([coords, vis[..., None], conf[..., None]], dim=-1)
            for j in range(S):
                estimates[start + j] = out[j]
            result[start + S - 1] = {
                i: {f: (float(estimates[f][i, 0] * STRIDE / scale[0]),
                        float(estimates[f][i, 1] * STRIDE / scale[1]),
                        float(torch.sigmoid(estimates[f][i, 2]) * torch.sigmoid(
                            estimates[f][i, 3])) > threshold)
                    for f in range(start, start + S) if f >= t_query[i]}
                for i in range(n)}
    return result


def run_backend(model, frames, query_frames, **options):
    """Feeds the frames; query i arrives after the update of frame query_frames[i] (the node
    takes a query between images), on that frame. Returns (tracker, outputs per frame)."""
    tracker = CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY, iters=ITERS,
                                                         **options))
    outputs = []
    for k, frame in enumerate(frames):
        outputs.append(tracker.update(frame))
        for i, t in enumerate(query_frames):
            if t == k:
                tracker.add_query(i, *QUERY_PIXELS[i])
    return tracker, outputs


def deviation(outputs, reference):
    """(largest track difference [px], visibility flags differing, flags compared) on the
    refined frames of the backend's outputs."""
    worst, flips, count = 0.0, 0, 0
    for end, per_query in reference.items():
        for p in outputs[end]:
            if end not in per_query[p.id]:
                continue
            x, y, visible = per_query[p.id][end]
            worst = max(worst, math.hypot(p.u - x, p.v - y))
            flips += p.visible != visible
            count += 1
    return worst, flips, count


# The first query arrives with the first frame (the node's way), two more within the first
# window; or one after the first window.
@pytest.mark.parametrize("query_frames", [(0, 5, 12), (20,)],
                         ids=["from_the_first_frame", "after_the_first_window"])
def test_default_schedule_equals_the_published_online_predictor(
        active_network, frames, reference, query_frames):
    reference = reference(query_frames)
    tracker, outputs = run_backend(active_network, frames, query_frames)
    first = 15 if query_frames[0] < 15 else 23
    for k, out in enumerate(outputs):
        assert all(p.fresh == (k >= first and (k + 1) % STEP == 0) for p in out), k
    worst, flips, count = deviation(outputs, reference)
    assert count == sum(1 for end in reference for i, t in enumerate(query_frames)
                        if end >= t and end >= first)
    print("against the published schedule: %.2g px, %d of %d visibility flags differ"
          % (worst, flips, count))
    assert worst < 1e-3 and flips == 0, (worst, flips)
    # The held window's estimates are the reference's last window, frame by frame.
    last = reference[NUM_FRAMES - 1]
    for i in range(len(query_frames)):
        held = tracker.history(i)
        assert sorted(held) == sorted(last[i])
        for f, (x, y, visible, _) in held.items():
            rx, ry, rvis = last[i][f]
            assert math.hypot(x - rx, y - ry) < 1e-3 and visible == rvis, (i, f)
    moved = max(math.hypot(p.u - QUERY_PIXELS[p.id][0], p.v - QUERY_PIXELS[p.id][1])
                for out in outputs for p in out)
    assert moved > 2.0, "the tracks must move for the comparison to mean anything"


def test_early_first_window_is_fresh_8_frames_sooner_and_departs_from_the_published(
        active_network, frames, reference):
    _, outputs = run_backend(active_network, frames, (0, 5, 12), early_first_window=True)
    assert [k for k, out in enumerate(outputs) if out and out[0].fresh] == [7, 15, 23, 31]
    worst, flips, count = deviation(outputs, reference((0, 5, 12)))
    print("early first window against the published schedule: %.3f px, %d of %d visibility "
          "flags differ" % (worst, flips, count))
    assert worst > 0.05, worst
