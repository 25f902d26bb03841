"""benchmark_trackers --device: the GPU path says when the machine has no such device.

The speed figures themselves are the benchmark's output, not a test's (docs/tracker.md,
"Speed"); what is tested here is that a CUDA request on a machine without CUDA is named and
skipped (exit status 0, nothing timed), and that a device name torch does not know is too.
"""

import os
import subprocess
import sys

import pytest
import torch

BENCHMARK = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "scripts",
                         "benchmark_trackers")


def run_benchmark(*args):
    return subprocess.run([sys.executable, BENCHMARK, "--backend", "cotracker3", "--steps", "1"]
                          + list(args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=120)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA: nothing to skip")
def test_cuda_without_cuda_is_named_and_skipped():
    result = run_benchmark("--device", "cuda")
    assert result.returncode == 0, result.stdout
    assert "cotracker3 skipped on --device cuda" in result.stdout, result.stdout
    assert "CUDA is not available" in result.stdout, result.stdout
    assert "per 8-frame online step" not in result.stdout, result.stdout


def test_unknown_device_is_named_and_skipped():
    result = run_benchmark("--device", "tpu7")
    assert result.returncode == 0, result.stdout
    assert "cotracker3 skipped on --device tpu7" in result.stdout, result.stdout
    assert "per 8-frame online step" not in result.stdout, result.stdout
