"""Typed, validated configuration of the tracker node and the backend factory (no ROS).

The node hands its private parameters (config/tracker.yaml, loaded with <rosparam>) to
parse_config(); every key is checked once here (type, range, rules between keys) and any
problem raises ConfigError naming the key, e.g. "~klt/win_size (tracker.yaml): must be odd,
got 20". make_tracker() then builds the configured backend.
"""

import math
from dataclasses import dataclass, field, fields

from point_tracking.klt import KltOptions, KltTracker

BACKENDS = ("auto", "klt", "cotracker3")
DEVICES = ("auto", "cpu", "cuda")
PRECISIONS = ("float32", "bfloat16")  # cotracker3/encoder_precision (CoTracker3Tracker._encode)
# Upper bound of max_queries: at ~2 ms per klt query (tracker.yaml) 256 queries already
# make a frame last ~17 frame periods; a larger cap is a typo, not a use.
MAX_QUERIES_LIMIT = 256


class ConfigError(ValueError):
    """A parameter with a bad value; the message names the key."""


@dataclass
class CoTracker3Section:
    """cotracker3: section of tracker.yaml."""

    checkpoint: str = ""
    device: str = "auto"
    num_threads: int = 0
    model_resolution: list = field(default_factory=lambda: [384, 512])
    iters: int = 6
    per_frame: bool = False
    cache_features: bool = True
    visibility_threshold: float = 0.6
    support_grid_size: int = 0
    support_grid_span_px: float = 50.0
    global_grid_size: int = 0
    encoder_precision: str = "float32"
    early_first_window: bool = False


@dataclass
class TrackerConfig:
    """The whole node configuration."""

    backend: str = "auto"
    frame_buffer_size: int = 15
    max_queries: int = 16
    publish_debug_image: bool = True
    live: bool = False
    live_max_frame_age_s: float = 0.1
    klt: KltOptions = field(default_factory=KltOptions)
    cotracker3: CoTracker3Section = field(default_factory=CoTracker3Section)

    @property
    def resolved_backend(self):
        """auto -> cotracker3 when a checkpoint is configured, else klt."""
        if self.backend != "auto":
            return self.backend
        return "cotracker3" if self.cotracker3.checkpoint else "klt"


def _convert(key, value, default, source):
    def fail(why):
        raise ConfigError("~%s (%s): %s, got %r" % (key, source, why, value))
    if isinstance(default, bool):
        if not isinstance(value, bool):
            fail("must be true or false")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            fail("must be an integer")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            fail("must be a number")
        if not math.isfinite(value):
            fail("must be finite")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            fail("must be a string")
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            fail("must be a list")
        return list(value)
    raise AssertionError("unsupported default for %s" % key)


def _fill(obj, params, prefix, source):
    known = {f.name for f in fields(obj)}
    for key, value in params.items():
        if key not in known:
            raise ConfigError("~%s%s (%s): unknown parameter" % (prefix, key, source))
        default = getattr(obj, key)
        if hasattr(default, "__dataclass_fields__"):
            if not isinstance(value, dict):
                raise ConfigError("~%s%s (%s): must be a mapping, got %r"
                                  % (prefix, key, source, value))
            _fill(default, value, prefix + key + "/", source)
        else:
            setattr(obj, key, _convert(prefix + key, value, default, source))


def parse_config(params, source="tracker.yaml"):
    """dict of parameters (missing keys keep their defaults) -> validated TrackerConfig."""
    cfg = TrackerConfig()
    _fill(cfg, dict(params or {}), "", source)

    def check(ok, key, why, value):
        if not ok:
            raise ConfigError("~%s (%s): %s, got %r" % (key, source, why, value))

    check(cfg.backend in BACKENDS, "backend", "must be one of %s" % (BACKENDS,), cfg.backend)
    check(cfg.frame_buffer_size >= 1, "frame_buffer_size", "must be >= 1",
          cfg.frame_buffer_size)
    check(1 <= cfg.max_queries <= MAX_QUERIES_LIMIT, "max_queries",
          "must be in [1, %d]" % MAX_QUERIES_LIMIT, cfg.max_queries)
    check(cfg.live_max_frame_age_s > 0, "live_max_frame_age_s", "must be > 0",
          cfg.live_max_frame_age_s)
    k = cfg.klt
    check(k.win_size >= 5 and k.win_size % 2 == 1, "klt/win_size", "must be odd and >= 5",
          k.win_size)
    check(0 <= k.max_level <= 6, "klt/max_level", "must be in [0, 6]", k.max_level)
    check(k.max_iterations >= 1, "klt/max_iterations", "must be >= 1", k.max_iterations)
    check(k.epsilon > 0, "klt/epsilon", "must be > 0", k.epsilon)
    check(k.fb_threshold_px > 0, "klt/fb_threshold_px", "must be > 0", k.fb_threshold_px)
    check(k.anchor_max_jump_px > 0, "klt/anchor_max_jump_px", "must be > 0",
          k.anchor_max_jump_px)
    check(k.template_size >= 7 and k.template_size % 2 == 1, "klt/template_size",
          "must be odd and >= 7", k.template_size)
    check(-1.0 <= k.ncc_visible <= 1.0, "klt/ncc_visible", "must be in [-1, 1]", k.ncc_visible)
    check(k.ncc_visible <= k.ncc_reacquire <= 1.0, "klt/ncc_reacquire",
          "must be in [klt/ncc_visible, 1]", k.ncc_reacquire)
    check(k.ncc_visible <= k.ncc_refresh <= 1.0, "klt/ncc_refresh",
          "must be in [klt/ncc_visible, 1]", k.ncc_refresh)
    check(k.max_motion_change_px > 0, "klt/max_motion_change_px", "must be > 0",
          k.max_motion_change_px)
    check(0.005 <= k.scale_step <= 0.1, "klt/scale_step", "must be in [0.005, 0.1]",
          k.scale_step)
    check(1.0 < k.reanchor_scale <= 4.0, "klt/reanchor_scale", "must be in (1, 4]",
          k.reanchor_scale)
    check(k.search_radius_px > 0, "klt/search_radius_px", "must be > 0", k.search_radius_px)
    check(k.search_growth_px >= 0, "klt/search_growth_px", "must be >= 0", k.search_growth_px)
    check(0 <= k.search_distance_penalty <= 1, "klt/search_distance_penalty",
          "must be in [0, 1]", k.search_distance_penalty)
    check(k.max_search_radius_px >= k.search_radius_px, "klt/max_search_radius_px",
          "must be >= klt/search_radius_px", k.max_search_radius_px)
    check(0.0 <= k.velocity_smoothing < 1.0, "klt/velocity_smoothing", "must be in [0, 1)",
          k.velocity_smoothing)
    check(0 <= k.support_points <= 100, "klt/support_points", "must be in [0, 100] (0 = off)",
          k.support_points)
    check(k.support_radius_px > k.win_size, "klt/support_radius_px", "must be > klt/win_size",
          k.support_radius_px)
    check(k.support_min_distance_px > 0, "klt/support_min_distance_px", "must be > 0",
          k.support_min_distance_px)
    check(0.0 < k.support_corner_ratio <= 1.0, "klt/support_corner_ratio", "must be in (0, 1]",
          k.support_corner_ratio)
    check(k.support_outlier_px > 0, "klt/support_outlier_px", "must be > 0",
          k.support_outlier_px)
    check(0.0 <= k.aperture_ratio <= 1.0, "klt/aperture_ratio", "must be in [0, 1]",
          k.aperture_ratio)
    check(k.support_agreement_px > 0, "klt/support_agreement_px", "must be > 0",
          k.support_agreement_px)
    check(0.0 <= k.along_anchor_contrast <= 2.0, "klt/along_anchor_contrast",
          "must be in [0, 2] (0 = off)", k.along_anchor_contrast)
    check(k.along_anchor_half_length_px >= 1, "klt/along_anchor_half_length_px", "must be >= 1",
          k.along_anchor_half_length_px)
    check(k.along_anchor_half_width_px >= 0, "klt/along_anchor_half_width_px", "must be >= 0",
          k.along_anchor_half_width_px)
    check(k.along_anchor_search_px >= 1, "klt/along_anchor_search_px", "must be >= 1",
          k.along_anchor_search_px)
    check(k.support_parallax_memory >= 0, "klt/support_parallax_memory",
          "must be >= 0 (0 = off)", k.support_parallax_memory)
    check(k.support_parallax_prior_px2 > 0, "klt/support_parallax_prior_px2", "must be > 0",
          k.support_parallax_prior_px2)
    check(k.support_parallax_max > 0, "klt/support_parallax_max", "must be > 0",
          k.support_parallax_max)
    check(k.along_anchor_contrast == 0 or k.support_parallax_memory > 0,
          "klt/along_anchor_contrast", "acts only where the parallax check refuses the support:"
          " needs klt/support_parallax_memory > 0", k.along_anchor_contrast)
    check(0.0 <= k.turn_deadband < 0.5, "klt/turn_deadband", "must be in [0, 0.5)",
          k.turn_deadband)
    c = cfg.cotracker3
    check(c.device in DEVICES or c.device.startswith("cuda:"), "cotracker3/device",
          "must be auto, cpu, cuda or cuda:N", c.device)
    check(c.num_threads >= 0, "cotracker3/num_threads", "must be >= 0 (0 = all cores)",
          c.num_threads)
    res = c.model_resolution
    check(len(res) == 2 and all(isinstance(r, int) and not isinstance(r, bool) and r >= 64
                                and r % 32 == 0 for r in res),
          "cotracker3/model_resolution", "must be [height, width], multiples of 32, >= 64", res)
    check(1 <= c.iters <= 12, "cotracker3/iters", "must be in [1, 12]", c.iters)
    check(0.0 <= c.visibility_threshold <= 1.0, "cotracker3/visibility_threshold",
          "must be in [0, 1]", c.visibility_threshold)
    check(c.support_grid_size == 0 or 2 <= c.support_grid_size <= 16,
          "cotracker3/support_grid_size", "must be 0 (off) or in [2, 16]", c.support_grid_size)
    check(c.support_grid_span_px > 0, "cotracker3/support_grid_span_px", "must be > 0",
          c.support_grid_span_px)
    check(c.global_grid_size == 0 or 2 <= c.global_grid_size <= 10,
          "cotracker3/global_grid_size", "must be 0 (off) or in [2, 10]", c.global_grid_size)
    check(c.encoder_precision in PRECISIONS, "cotracker3/encoder_precision",
          "must be one of %s" % ", ".join(PRECISIONS), c.encoder_precision)
    if cfg.resolved_backend == "cotracker3":
        # Imported here so that the klt backend works without torch.
        from point_tracking.cotracker3 import find_checkpoint
        try:
            c.checkpoint = find_checkpoint(c.checkpoint)
        except FileNotFoundError as err:
            raise ConfigError("~cotracker3/checkpoint (%s): backend cotracker3 needs the "
                              "scaled_online.pth weights: %s" % (source, err)) from None
    return cfg


def make_tracker(cfg, source="tracker.yaml"):
    """Builds the backend of a validated TrackerConfig.

    Raises ConfigError naming the key behind a failure: ~cotracker3/checkpoint for the file,
    ~cotracker3/device for the device, ~cotracker3/encoder_precision for bfloat16 on hardware
    without bfloat16 units.
    """
    if cfg.resolved_backend == "klt":
        return KltTracker(cfg.klt, cfg.frame_buffer_size)
    from point_tracking import cotracker3
    c = cfg.cotracker3
    options = cotracker3.CoTracker3Options(
        model_resolution=tuple(c.model_resolution), iters=c.iters, per_frame=c.per_frame,
        cache_features=c.cache_features, visibility_threshold=c.visibility_threshold,
        support_grid_size=c.support_grid_size, support_grid_span_px=c.support_grid_span_px,
        global_grid_size=c.global_grid_size, encoder_precision=c.encoder_precision,
        early_first_window=c.early_first_window)
    blame = ((cotracker3.CheckpointError, "checkpoint"), (FileNotFoundError, "checkpoint"),
             (cotracker3.DeviceError, "device"), (cotracker3.PrecisionError, "encoder_precision"))
    try:
        return cotracker3.make_tracker(options, c.checkpoint, c.device, c.num_threads,
                                       cfg.frame_buffer_size)
    except tuple(error for error, _ in blame) as err:
        key = next(key for error, key in blame if isinstance(err, error))
        raise ConfigError("~cotracker3/%s (%s): %s" % (key, source, err)) from None
