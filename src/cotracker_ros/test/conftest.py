"""Fixtures shared by the cotracker3 tests (pytest loads this file for every test here)."""

import pytest


@pytest.fixture(scope="module")
def active_network():
    """A random CoTracker3 network (seed 1, 2 threads) whose update heads move the tracks.

    The published initialisation (std 1e-3) barely moves the tracks; larger heads make
    comparisons between two computations sensitive (several px of motion and visibly changing
    logits). Much larger ones (0.05) make this random network chaotic: any rounding is
    amplified.
    """
    import torch
    from point_tracking.cotracker3_model import CoTrackerThreeOnline
    torch.manual_seed(1)
    torch.set_num_threads(2)
    model = CoTrackerThreeOnline().eval()
    with torch.no_grad():
        model.updateformer.flow_head.weight.normal_(std=0.02)
        model.updateformer.vis_conf_head.weight.normal_(std=0.02)
    return model
