"""cotracker3 fast kernels against the plain formulation (tiny resolution, no ROS).

The fast mode (CoTrackerThreeOnline.set_fast, the default) must compute the same function as
the plain one up to float rounding: tracks within 1e-3 px, visibility and confidence within
1e-4, for a single query (the single-key attention shortcut) and with support grids.
"""

import copy

import pytest
import torch
import torch.nn.functional as F

from point_tracking.cotracker3 import CoTracker3Options, CoTracker3Tracker
from point_tracking.cotracker3_model import MultiHeadAttention, gelu_tanh_fast, norm_relu
from point_tracking.synthetic import MovingPlaneSequence

TINY = (64, 96)


@pytest.fixture(scope="module")
def models(active_network):
    """(plain, fast) copies of one random model whose update heads move the tracks visibly."""
    return (copy.deepcopy(active_network).set_fast(False),
            copy.deepcopy(active_network).set_fast(True))


@pytest.fixture(scope="module")
def frames():
    seq = MovingPlaneSequence(width=128, height=96, num_frames=16, occluder=True,
                              motion_amplitude=(6.0, 4.0), seed=3)
    return [seq.frame(k) for k in range(16)]


def run(model, frames, **kwargs):
    tracker = CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY, iters=2,
                                                         **kwargs))
    outputs = []
    for k, frame in enumerate(frames):
        outputs.append(tracker.update(frame))
        if k == 2:
            tracker.add_query(1, 40.5, 50.5)
    return tracker, outputs


def raw_history(tracker):
    """{(track key, frame): (x, y, p_vis, p_conf)} of every internal track (support too)."""
    return {(key, f): (float(r[0]), float(r[1]), float(torch.sigmoid(r[2])),
                       float(torch.sigmoid(r[3])))
            for key, t in tracker._tracks.items() for f, r in t.history.items()}


@pytest.mark.parametrize("grid", [0, 3], ids=["one_query", "support_grid"])
def test_fast_online_output_matches_the_plain_computation(models, frames, grid):
    plain, fast = models
    kwargs = dict(support_grid_size=grid, support_grid_span_px=20.0, global_grid_size=grid)
    tracker_p, out_p = run(plain, frames, **kwargs)
    tracker_f, out_f = run(fast, frames, **kwargs)
    moved = 0.0
    for a_step, b_step in zip(out_p, out_f):
        assert [p.id for p in a_step] == [p.id for p in b_step]
        for a, b in zip(a_step, b_step):
            assert abs(a.u - b.u) <= 1e-3 and abs(a.v - b.v) <= 1e-3
            assert abs(a.confidence - b.confidence) <= 1e-4
            assert a.fresh == b.fresh
            moved = max(moved, abs(a.u - 40.5) + abs(a.v - 50.5))
    assert moved > 0.5, "the tracks must move for the comparison to mean anything"
    hist_p, hist_f = raw_history(tracker_p), raw_history(tracker_f)
    assert hist_p.keys() == hist_f.keys() and len(hist_p) >= 16 * (1 + 2 * grid * grid)
    for key, (x, y, p_vis, p_conf) in hist_p.items():
        xf, yf, p_vis_f, p_conf_f = hist_f[key]
        # Feature pixels (4 model px): 2.5e-4 of them is well within 1e-3 image px.
        assert abs(x - xf) <= 2.5e-4 and abs(y - yf) <= 2.5e-4, key
        assert abs(p_vis - p_vis_f) <= 1e-4 and abs(p_conf - p_conf_f) <= 1e-4, key


def test_fast_encoder_matches_instance_norm_encoder(models):
    plain, fast = models
    torch.manual_seed(2)
    frames = torch.rand(2, 3, 64, 96) * 2 - 1
    with torch.no_grad():
        pyr_p, pyr_f = plain.encode(frames), fast.encode(frames)
        # Batched and one frame at a time give the same per-frame features.
        single = fast.encode(frames[1:])
    for lvl_p, lvl_f, lvl_s in zip(pyr_p, pyr_f, single):
        assert (lvl_p - lvl_f).abs().max() <= 1e-5
        assert (lvl_f[1:] - lvl_s).abs().max() <= 1e-5


def test_fast_kernels_match_their_definitions():
    torch.manual_seed(3)
    x = torch.randn(50, 384) * 3
    assert (gelu_tanh_fast(x) - F.gelu(x, approximate="tanh")).abs().max() <= 1e-5
    y = torch.randn(2, 8, 12, 10)
    assert torch.allclose(norm_relu(y.clone(), fast=True), F.relu(F.instance_norm(y)),
                          atol=1e-5)
    assert torch.allclose(norm_relu(y.clone(), relu=False, fast=True), F.instance_norm(y),
                          atol=1e-5)
    attn = MultiHeadAttention(384).eval()
    q, context = torch.randn(3, 64, 384), torch.randn(3, 1, 384)
    with torch.no_grad():
        fast = attn(q, context)
        attn.fast = False
        plain = attn(q, context)
    assert fast.shape == plain.shape == (3, 64, 384)
    assert (fast - plain).abs().max() <= 1e-5
