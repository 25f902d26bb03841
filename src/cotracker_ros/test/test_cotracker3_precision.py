"""cotracker3 with the bfloat16 encoder (cotracker3/encoder_precision) against float32 (no ROS).

bfloat16 is an approximation: the encoder's convolutions lose precision, while its features,
the refinement and the track state (coordinates, logits) stay float32. The tracks must stay
within a small fraction of a pixel of the float32 tracker on a random network whose update
heads move them visibly, and the caller's network must stay float32. On a CPU without
bfloat16 units (where it would be emulated, many times slower) bfloat16 is refused.
"""

import math

import pytest
import torch

from point_tracking.cotracker3 import CoTracker3Options, CoTracker3Tracker, PrecisionError
from point_tracking.synthetic import MovingPlaneSequence

TINY = (64, 96)
QUERY = (38.5, 48.5)


@pytest.fixture(scope="module")
def model(active_network):
    return active_network


@pytest.fixture(scope="module")
def runs(model):
    seq = MovingPlaneSequence(width=128, height=96, num_frames=24, occluder=True,
                              motion_amplitude=(6.0, 4.0), seed=3)
    frames = [seq.frame(k) for k in range(24)]
    result = {}
    for precision in ("float32", "bfloat16"):
        # Emulated bfloat16 where the CPU has no bfloat16 units: the same rounding, slower.
        tracker = CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY, iters=2,
                                                             encoder_precision=precision),
                                    allow_emulated_bfloat16=True)
        outputs = []
        for k, frame in enumerate(frames):
            outputs.append(tracker.update(frame))
            if k == 2:
                tracker.add_query(1, *QUERY)
        result[precision] = (tracker, outputs)
    return result


def test_bfloat16_encoder_tracks_stay_within_a_twentieth_of_a_pixel_of_float32(runs):
    exact, approx = runs["float32"][1], runs["bfloat16"][1]
    diffs = [math.hypot(a.u - b.u, a.v - b.v)
             for out_a, out_b in zip(exact, approx) for a, b in zip(out_a, out_b)]
    motion = max(math.hypot(a.u - QUERY[0], a.v - QUERY[1]) for out in exact for a in out)
    assert len(diffs) == 21  # frames 3..23: the query is added after frame 2
    assert motion > 5.0, "the random network must move the track for the test to mean much"
    assert max(diffs) < 0.05, diffs  # measured: 0.004 px (0.06 px at 384x512)
    assert max(diffs) > 0.0, "bfloat16 changed nothing: autocast did not run"
    conf = [abs(a.confidence - b.confidence)
            for out_a, out_b in zip(exact, approx) for a, b in zip(out_a, out_b)]
    assert max(conf) < 0.002


def test_bfloat16_encoder_keeps_features_state_and_the_callers_network_in_float32(model, runs):
    tracker = runs["bfloat16"][0]
    dtypes = {row.dtype for track in tracker._tracks.values() for row in track.history.values()}
    assert dtypes == {torch.float32}
    assert {level.dtype for _, pyramid in tracker._window for level in pyramid} == {torch.float32}
    assert tracker.model.fnet.conv2.weight.dtype == torch.bfloat16
    assert {p.dtype for p in model.parameters()} == {torch.float32}
    out = runs["bfloat16"][1][-1][0]
    assert isinstance(out.u, float) and isinstance(out.confidence, float)


@pytest.mark.parametrize("sample", ["amd_epyc_avx2", "xeon_ice_lake", "empty"])
def test_bfloat16_is_refused_on_a_cpu_without_bfloat16_units(model, cpuinfo, sample):
    cpuinfo(sample)
    with pytest.raises(PrecisionError, match=r"bfloat16 needs a CPU with bfloat16 units \(flags "
                                             r"amx_bf16 or avx512_bf16 or bf16 in /proc/cpuinfo\)"
                                             r"; .* has none, .*use float32"):
        CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY,
                                                   encoder_precision="bfloat16"))
    # float32 is never refused.
    CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY))


@pytest.mark.parametrize("sample", ["xeon_sapphire_rapids", "xeon_cooper_lake",
                                    "arm_neoverse_v1"])
def test_bfloat16_is_accepted_on_a_cpu_with_bfloat16_units(model, cpuinfo, sample):
    cpuinfo(sample)
    tracker = CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY,
                                                         encoder_precision="bfloat16"))
    assert tracker.model.fnet.conv1.weight.dtype == torch.bfloat16


def test_an_unknown_precision_is_rejected(model):
    with pytest.raises(ValueError, match="encoder_precision must be one of float32, bfloat16"):
        CoTracker3Tracker(model, CoTracker3Options(model_resolution=TINY,
                                                   encoder_precision="half"))
