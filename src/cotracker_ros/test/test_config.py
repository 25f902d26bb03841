"""tracker.yaml loading and validation, and the backend factory (no ROS)."""

import os
import subprocess
import sys

import pytest
import yaml

from point_tracking.config import ConfigError, make_tracker, parse_config
from point_tracking.klt import KltTracker

CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config", "tracker.yaml")


def shipped():
    with open(CONFIG) as f:
        return yaml.safe_load(f)


def test_shipped_config_loads_and_defaults_to_klt_without_checkpoint():
    cfg = parse_config(shipped())
    assert cfg.backend == "auto" and cfg.resolved_backend == "klt"
    assert cfg.klt.win_size == 7 and cfg.cotracker3.model_resolution == [384, 512]
    assert isinstance(make_tracker(cfg), KltTracker)


def test_the_code_defaults_are_the_shipped_file_s_values():
    """A key left out of tracker.yaml must mean what the file says."""
    assert parse_config({}) == parse_config(shipped())


def test_every_shipped_key_is_known():
    # parse_config rejects unknown keys, so a typo in the file or here fails loudly.
    params = shipped()
    params["klt"]["win_sise"] = 21
    with pytest.raises(ConfigError, match=r"~klt/win_sise \(tracker.yaml\): unknown"):
        parse_config(params)


@pytest.mark.parametrize("key, value, message", [
    ("backend", "sift", "~backend"),
    ("frame_buffer_size", 0, "~frame_buffer_size"),
    ("frame_buffer_size", 2.5, "must be an integer"),
    ("publish_debug_image", "yes", "true or false"),
    ("max_queries", 0, r"~max_queries \(tracker.yaml\): must be in \[1, 256\], got 0"),
    ("max_queries", 1000, "must be in"),
    ("max_queries", 16.0, "must be an integer"),
    ("live", "on", "true or false"),
    ("live_max_frame_age_s", 0.0, "~live_max_frame_age_s"),
    ("klt/win_size", 20, "~klt/win_size"),
    ("klt/fb_threshold_px", -1.0, "~klt/fb_threshold_px"),
    ("klt/fb_threshold_px", float("nan"), "finite"),
    ("klt/ncc_reacquire", 0.5, "~klt/ncc_reacquire"),
    ("klt/max_search_radius_px", 10.0, "~klt/max_search_radius_px"),
    ("klt/support_points", -1, "~klt/support_points"),
    ("klt/support_radius_px", 5.0, r"must be > klt/win_size"),
    ("klt/aperture_ratio", 1.5, "~klt/aperture_ratio"),
    ("klt/support_agreement_px", 0.0, "~klt/support_agreement_px"),
    ("klt/support_parallax_memory", -1, "~klt/support_parallax_memory"),
    ("klt/support_parallax_prior_px2", 0.0, "~klt/support_parallax_prior_px2"),
    ("klt/support_parallax_max", 0.0, "~klt/support_parallax_max"),
    ("klt/along_anchor_contrast", -0.1, "~klt/along_anchor_contrast"),
    ("klt/along_anchor_contrast", 0.1, r"needs klt/support_parallax_memory > 0"),
    ("klt/along_anchor_half_length_px", 0, "~klt/along_anchor_half_length_px"),
    ("klt/along_anchor_half_width_px", -1, "~klt/along_anchor_half_width_px"),
    ("klt/along_anchor_search_px", 0, "~klt/along_anchor_search_px"),
    ("cotracker3/device", "tpu", "~cotracker3/device"),
    ("cotracker3/model_resolution", [380, 512], "~cotracker3/model_resolution"),
    ("cotracker3/iters", 0, "~cotracker3/iters"),
    ("cotracker3/encoder_precision", "float16", "~cotracker3/encoder_precision"),
    ("cotracker3/support_grid_size", 1, "~cotracker3/support_grid_size"),
    ("cotracker3/early_first_window", 1, "true or false"),
])
def test_bad_values_name_the_key(key, value, message):
    params = shipped()
    section, _, leaf = key.rpartition("/")
    (params[section] if section else params)[leaf] = value
    with pytest.raises(ConfigError, match=message) as err:
        parse_config(params)
    assert "~" + key in str(err.value) and "tracker.yaml" in str(err.value)


def test_cotracker3_without_checkpoint_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))  # an empty hub cache
    params = shipped()
    params["backend"] = "cotracker3"
    with pytest.raises(ConfigError, match=r"~cotracker3/checkpoint .*scaled_online.pth"):
        parse_config(params)
    params["cotracker3"]["checkpoint"] = str(tmp_path / "missing.pth")
    with pytest.raises(ConfigError, match="missing.pth does not exist"):
        parse_config(params)


def test_the_factory_passes_the_cotracker3_section_to_a_strictly_loaded_tracker(
        tmp_path, cpuinfo):
    import torch
    from point_tracking.cotracker3_model import CoTrackerThreeOnline
    checkpoint = tmp_path / "scaled_online.pth"
    torch.save(CoTrackerThreeOnline().state_dict(), str(checkpoint))
    params = shipped()
    params["backend"] = "cotracker3"
    params["cotracker3"].update(checkpoint=str(checkpoint), device="cpu", num_threads=2,
                                model_resolution=[64, 96], iters=2,
                                encoder_precision="bfloat16", early_first_window=True)
    cpuinfo("xeon_sapphire_rapids")
    tracker = make_tracker(parse_config(params))
    assert tracker.name == "cotracker3"
    assert tracker.opt.model_resolution == (64, 96) and tracker.opt.iters == 2
    assert tracker.opt.encoder_precision == "bfloat16" and tracker.opt.early_first_window
    assert tracker.model.fnet.conv1.weight.dtype == torch.bfloat16
    # Without bfloat16 units: the startup error names the key (before loading the weights).
    cpuinfo("amd_epyc_avx2")
    with pytest.raises(ConfigError, match=r"^~cotracker3/encoder_precision \(tracker.yaml\): "
                                          r"bfloat16 needs a CPU with bfloat16 units .* AMD EPYC "
                                          r"\(sse4_2 avx avx2 fma; no bfloat16 units\) has none"):
        make_tracker(parse_config(params))


def test_core_modules_import_without_ros():
    code = ("import sys; import point_tracking.klt, point_tracking.cotracker3, "
            "point_tracking.config, point_tracking.overlay, point_tracking.synthetic; "
            "assert 'rospy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, env=dict(os.environ))
