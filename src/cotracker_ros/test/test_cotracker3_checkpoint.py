"""cotracker3 checkpoint loading: strict, weights-only, one clear error per bad file (no ROS).

Every bad file is made here in a temporary directory; each must raise CheckpointError naming
the file and what is wrong with it, and through the factory the startup error naming
~cotracker3/checkpoint (tracker.yaml), never ~cotracker3/device.
"""

import os
import pickle

import numpy as np
import pytest
import torch
import yaml

from point_tracking.config import ConfigError, make_tracker, parse_config
from point_tracking.cotracker3 import CheckpointError, find_checkpoint, load_model
from point_tracking.cotracker3_model import CoTrackerThreeOnline

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config", "tracker.yaml")


@pytest.fixture(scope="module")
def state():
    torch.manual_seed(0)
    return CoTrackerThreeOnline().state_dict()


class _RunsCode:
    """Unpickling it would create the file `marker` (what a malicious checkpoint could do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def without(state, key):
    return {k: v for k, v in state.items() if k != key}


# name -> (writes the file at path, given the valid state dict; what the error must say)
BAD_FILES = {
    "zero_length": (lambda path, state: open(path, "wb").close(), "is empty (0 bytes)"),
    "text": (lambda path, state: open(path, "w").write("scaled_online.pth\n"),
             "is not a torch checkpoint: it starts with b'scal'"),
    "random_bytes": (lambda path, state: open(path, "wb").write(
        np.random.default_rng(7).integers(0, 0x7f, 4096, dtype=np.uint8).tobytes()),
        "is not a torch checkpoint"),
    "truncated": (lambda path, state: open(path, "wb").write(_saved(state)[:100_000]),
                  "is a zip archive that torch cannot load"),
    "bare_tensor": (lambda path, state: torch.save(torch.zeros(3, 4), path),
                    "holds a bare tensor of shape [3, 4], not a state dict"),
    "list": (lambda path, state: torch.save([torch.zeros(1), torch.zeros(2)], path),
             "holds a list of 2 items, not a state dict"),
    "dict_with_a_number": (lambda path, state: torch.save(dict(state, epoch=3), path),
                           "is not a state dict: 1 of its 189 entries are not name -> tensor: "
                           "epoch (int)"),
    "missing_key": (lambda path, state: torch.save(without(state, "updateformer.virual_tracks"),
                                                   path),
                    "1 missing key: updateformer.virual_tracks"),
    "extra_keys": (lambda path, state: torch.save(dict(state, extra=torch.zeros(1),
                                                       also=torch.zeros(2)), path),
                   "2 extra keys: also, extra"),
    "misshaped_key": (lambda path, state: torch.save(dict(state, time_emb=torch.zeros(1, 8, 1110)),
                                                     path),
                      "1 mis-shaped key: time_emb [1, 8, 1110] (expected [1, 16, 1110])"),
}


def _saved(state):
    import io
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return buffer.getvalue()


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_a_bad_checkpoint_raises_one_error_naming_the_file_and_the_problem(state, tmp_path, name):
    write, message = BAD_FILES[name]
    path = str(tmp_path / (name + ".pth"))
    write(path, state)
    with pytest.raises(CheckpointError) as err:
        load_model(path)
    assert err.value.path == path
    assert str(err.value).startswith("checkpoint %s " % path)
    assert message in str(err.value), str(err.value)


def test_a_malicious_pickle_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "code_ran"
    path = str(tmp_path / "evil.pth")
    with open(path, "wb") as f:
        pickle.dump({"fnet.conv1.weight": _RunsCode(str(marker))}, f, protocol=2)
    with pytest.raises(CheckpointError, match="refused by the weights-only loader") as err:
        load_model(path)
    assert not marker.exists()
    assert "weights_only` set to `False" not in str(err.value)  # torch's unsafe advice


def test_missing_extra_and_misshaped_keys_are_listed_together(state, tmp_path):
    bad = without(dict(state, extra=torch.zeros(1)), "corr_mlp.fc2.bias")
    bad["fnet.conv3.weight"] = torch.zeros(1, 1)
    path = tmp_path / "bad.pth"
    torch.save(bad, path)
    with pytest.raises(CheckpointError) as err:
        load_model(str(path))
    assert str(err.value).endswith(
        "does not match the CoTracker3 online network (scaled_online.pth, 188 keys): "
        "1 missing key: corr_mlp.fc2.bias; 1 extra key: extra; "
        "1 mis-shaped key: fnet.conv3.weight [1, 1] (expected [128, 256, 1, 1])")
    # A state dict of another network: the counts, and only the first keys.
    torch.save({"layer%d.weight" % i: torch.zeros(1) for i in range(20)}, path)
    with pytest.raises(CheckpointError, match=r"188 missing keys: .*\(180 more\); 20 extra "
                                              r"keys: layer0.weight, .*\(12 more\)$"):
        load_model(str(path))


def test_a_random_state_dict_round_trips_through_a_strict_weights_only_load(state, tmp_path):
    path = tmp_path / "scaled_online.pth"
    torch.save(state, path)
    loaded = load_model(str(path)).state_dict()
    assert all(torch.equal(loaded[key], value) for key, value in state.items())
    # The {"model": state_dict} wrapper of training checkpoints is accepted too.
    torch.save({"model": state}, tmp_path / "wrapped.pth")
    assert torch.equal(load_model(str(tmp_path / "wrapped.pth")).fnet.conv1.weight,
                       state["fnet.conv1.weight"])


def test_checkpoint_found_in_the_torch_hub_cache_and_never_downloaded(tmp_path):
    old = torch.hub.get_dir()
    try:
        torch.hub.set_dir(str(tmp_path))
        with pytest.raises(FileNotFoundError, match="never"):
            find_checkpoint("")
        with pytest.raises(FileNotFoundError, match="does not exist"):
            find_checkpoint(str(tmp_path / "nope.pth"))
        with pytest.raises(FileNotFoundError, match="is a directory"):
            find_checkpoint(str(tmp_path))
        (tmp_path / "checkpoints").mkdir()
        (tmp_path / "checkpoints" / "scaled_online.pth").write_bytes(b"x")
        assert find_checkpoint("") == str(tmp_path / "checkpoints" / "scaled_online.pth")
    finally:
        torch.hub.set_dir(old)


@pytest.mark.parametrize("name", ["zero_length", "text", "bare_tensor", "misshaped_key"])
def test_the_node_s_startup_error_names_the_checkpoint_key_not_the_device(state, tmp_path,
                                                                          name):
    write, message = BAD_FILES[name]
    path = str(tmp_path / "scaled_online.pth")
    write(path, state)
    with open(CONFIG) as f:
        params = yaml.safe_load(f)
    params["cotracker3"].update(checkpoint=path, device="cpu")
    cfg = parse_config(params)
    assert cfg.resolved_backend == "cotracker3"
    with pytest.raises(ConfigError) as err:
        make_tracker(cfg)
    assert str(err.value).startswith("~cotracker3/checkpoint (tracker.yaml): checkpoint %s "
                                     % path)
    assert message in str(err.value) and "device" not in str(err.value)


@pytest.mark.skipif(torch.cuda.is_available(), reason="needs a machine without CUDA")
def test_a_device_error_names_the_device_key(state, tmp_path):
    path = str(tmp_path / "scaled_online.pth")
    torch.save(state, path)
    with open(CONFIG) as f:
        params = yaml.safe_load(f)
    params["cotracker3"].update(checkpoint=path, device="cuda:1")
    with pytest.raises(ConfigError, match=r"^~cotracker3/device \(tracker.yaml\): device cuda:1 "
                                          r"requested but CUDA is not available$"):
        make_tracker(parse_config(params))
