"""cotracker3 backend: checkpoint compatibility and online behaviour (tiny resolution, no ROS)."""

import pytest
import torch

from point_tracking.cotracker3 import CoTracker3Options, CoTracker3Tracker
from point_tracking.cotracker3_model import CoTrackerThreeOnline, count_parameters
from point_tracking.synthetic import MovingPlaneSequence

TINY = (64, 96)  # model resolution that keeps the unit tests fast; same weights as published


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    torch.set_num_threads(2)
    return CoTrackerThreeOnline().eval()


@pytest.fixture(scope="module")
def frames():
    seq = MovingPlaneSequence(width=128, height=96, num_frames=26, occluder=False,
                              motion_amplitude=(6.0, 4.0))
    return [seq.frame(k) for k in range(26)]


def test_state_dict_names_and_shapes_match_the_published_checkpoint(model):
    state = model.state_dict()
    assert len(state) == 188
    assert count_parameters(model) == 25_385_700
    per_part = {p: sum(v.numel() for k, v in state.items() if k.startswith(p + "."))
                for p in ("fnet", "updateformer", "corr_mlp")}
    assert per_part == {"fnet": 2_632_288, "updateformer": 21_732_484, "corr_mlp": 1_020_928}
    buffers = [k for k, _ in model.named_buffers()]
    assert buffers == ["time_emb"]
    expected = {
        "time_emb": (1, 16, 1110),
        "updateformer.virual_tracks": (1, 64, 1, 384),
        "updateformer.input_transform.weight": (384, 1110),
        "updateformer.flow_head.weight": (2, 384),
        "updateformer.vis_conf_head.weight": (2, 384),
        "updateformer.time_blocks.2.attn.to_kv.weight": (768, 384),
        "updateformer.space_virtual2point_blocks.2.norm_context.weight": (384,),
        "updateformer.space_point2virtual_blocks.0.cross_attn.to_q.bias": (384,),
        "updateformer.space_virtual_blocks.1.mlp.fc1.weight": (1536, 384),
        "corr_mlp.fc1.weight": (384, 2401),
        "corr_mlp.fc2.weight": (256, 384),
        "fnet.conv1.weight": (64, 3, 7, 7),
        "fnet.layer2.0.downsample.0.weight": (96, 64, 1, 1),
        "fnet.layer4.1.conv2.weight": (128, 128, 3, 3),
        "fnet.conv2.weight": (256, 416, 3, 3),
        "fnet.conv3.weight": (128, 256, 1, 1),
    }
    for key, shape in expected.items():
        assert tuple(state[key].shape) == shape, key
    assert not any("norm1" in k or "norm2" in k for k in state), "norms carry no parameters"


def run(model, frames, **kwargs):
    tracker = CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY, iters=1,
                                                         **kwargs))
    outputs = []
    for k, frame in enumerate(frames):
        out = tracker.update(frame, stamp=100 + k)
        if k == 3:
            tracker.add_query(1, 40.5, 50.5, stamp=101)  # picked on an earlier held frame
            tracker.add_query(2, 90.0, 30.0)
        if k == 12:
            tracker.add_query(3, 10.0, 80.0, stamp=110)
        if k == 18:
            tracker.remove_query(2)
        outputs.append(out)
    return tracker, outputs


def test_online_output_identical_with_and_without_encoder_cache(model, frames):
    _, cached = run(model, frames, cache_features=True)
    _, uncached = run(model, frames, cache_features=False)
    assert cached == uncached
    # And the refinement did run: estimates moved away from the query pixels.
    assert cached[-1][0].u != 40.5


def test_outputs_shapes_freshness_and_bounded_history(model, frames):
    tracker, outputs = run(model, frames)
    for k, out in enumerate(outputs):
        ids = [p.id for p in out]
        # Queries added after the update of frame k appear from frame k + 1 on.
        expected = [] if k <= 3 else [1, 2] if k <= 12 else [1, 2, 3] if k <= 18 else [1, 3]
        assert ids == expected, k
        for p in out:
            # A step runs on the frames k with (k + 1) % 8 == 0 once the window holds 16 frames
            # (test_cotracker3_schedule.py); in between: repeated, not fresh.
            assert p.fresh == (k >= 15 and (k + 1) % 8 == 0), k
            assert 0.0 <= p.confidence <= 1.0
            assert isinstance(p.visible, bool)
            assert 0.0 <= p.u <= 128.0 and 0.0 <= p.v <= 96.0
    history = tracker.history(1)
    assert len(history) <= 16 and max(history) == len(frames) - 1 - (len(frames) % 8)
    assert all(len(t.history) <= 16 for t in tracker._tracks.values())
    assert len(tracker._window) == 16


def test_per_frame_mode_gives_a_fresh_estimate_every_frame(model, frames):
    _, outputs = run(model, frames[:18], per_frame=True)
    assert [k for k, out in enumerate(outputs) if out and out[0].fresh] == [15, 16, 17]
    # With the early first window: from the frame after the query's on.
    _, outputs = run(model, frames[:8], per_frame=True, early_first_window=True)
    assert [k for k, out in enumerate(outputs) if out and out[0].fresh] == [4, 5, 6, 7]


def test_support_grid_is_tracked_but_not_reported(model, frames):
    tracker = CoTracker3Tracker(model, CoTracker3Options(
        model_resolution=TINY, iters=1, support_grid_size=3, support_grid_span_px=20.0,
        global_grid_size=2))
    tracker.update(frames[0])
    tracker.add_query(5, 60.0, 40.0)
    assert len(tracker._tracks) == 1 + 9 + 4
    out = [tracker.update(f) for f in frames[1:16]][-1]
    assert [p.id for p in out] == [5] and out[0].fresh
    tracker.remove_query(5)
    assert not tracker._tracks
