"""The trial manager's parameters as one typed, validated struct (config/trial_manager.yaml).

Every key is read here and checked once; a bad value raises ConfigError naming the key, and
the node exits with that message.
"""
import dataclasses
import math
import re

from pruning_eval.target_selection import SelectionRules

# A control law's name as the servo registers it (paper, ibvs, or one a user added); the servo
# checks it against its registry and the campaign stops at the first refusal.
CONTROL_LAW_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# World seeds (docs/evaluation.md, "Seeds"): trial i of base seed B uses world B + i; when that
# world has no eligible target it falls back to worlds of its own, FALLBACK_SEEDS +
# MAX_SEED_ATTEMPTS * (B + i) + k, which no primary seed and no other world's fallback uses.
FALLBACK_SEEDS = 2 ** 31
MAX_SEED_ATTEMPTS = 16
MAX_PRIMARY_SEED = (2 ** 32 - FALLBACK_SEEDS) // MAX_SEED_ATTEMPTS - 1  # fallbacks stay in uint32


class ConfigError(ValueError):
    """A parameter that is missing or out of range; the message names it."""


@dataclasses.dataclass(frozen=True)
class CampaignConfig:
    run_dir: str
    trials: int = 40
    only_trials: tuple = ()
    shard: tuple = ()  # (i, n): of those trials this campaign runs the i-th, (i+n)-th, ...
    base_seed: int = 1000
    seed_attempts: int = 5
    control_law: str = ""
    tracker_backend: str = "klt"
    trial_timeout: float = 30.0
    wall_timeout: float = 300.0
    lockstep_retries: int = 2
    settle_frames: int = 3
    trial_epoch: float = 1000.0
    lost_grace: float = 2.0
    rest_speed: float = 0.002
    rest_frames: int = 5
    rest_timeout: float = 3.0
    preview_every: int = 3
    preview_scale: float = 0.5
    jpeg_quality: int = 80
    shoulder_position: tuple = (0.0, 0.0, 0.9925)
    min_reach: float = 0.35
    max_reach: float = 1.0
    analyse_at_end: bool = True
    # Only choose each trial's world and target and list them (selection.csv); no run.
    selection_only: bool = False
    view_attempts: int = 6
    good_enough_px: float = 60.0
    # (joint name, half range [rad]) pairs, sorted by name
    start_pose_jitter: tuple = (("shoulder_pan_joint", 0.25), ("wrist_1_joint", 0.18),
                                ("wrist_2_joint", 0.08))
    selection: SelectionRules = SelectionRules()
    # Several cuts per tree (docs/evaluation.md, "Several cuts"): > 0 makes trial i tree i,
    # cut up to this many times; 0 = one cut per trial, the campaign of the paper.
    cuts_per_tree: int = 0
    cut_epoch: float = 100.0          # [s, simulated] cut k of tree i starts at
    #                                   trial_epoch (i + 1) + (k + 1) cut_epoch, its retreat
    #                                   half a cut_epoch later
    retreat_joint_speed: float = 0.6  # [rad/s] of every joint along the retreat
    retreat_timeout: float = 20.0     # [s, simulated] to reach the view pose after the retreat


def _number(params, key, kind, low=-math.inf, high=math.inf, strict_low=False,
            defaults=None):
    """params[key] as a number of `kind` within the bounds; absent: the dataclass default
    (CampaignConfig's, or those of `defaults`, a dataclass instance), the one place it is
    written."""
    value = params.get(key, getattr(defaults or _DEFAULTS, key))
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or (kind is int and value != int(value))):
        raise ConfigError("%s: must be %s, got %r"
                          % (key, "an integer" if kind is int else "a number", value))
    value = kind(value)
    if not math.isfinite(value) or value > high or (value <= low if strict_low else value < low):
        raise ConfigError("%s: must be %s %g%s, got %r" % (
            key, ">" if strict_low else ">=", low,
            "" if high == math.inf else " and <= %g" % high, value))
    return value


_DEFAULTS = CampaignConfig(run_dir="")  # the defaults, as the dataclass writes them
_SELECTION_DEFAULTS = SelectionRules()


def _jitter(value):
    """start_pose_jitter: {joint name: half range [rad]} -> sorted ((name, half range), ...)."""
    if not isinstance(value, dict):
        raise ConfigError("start_pose_jitter: must map joint names to half ranges [rad], got %r"
                          % (value,))
    for name, half in value.items():
        if isinstance(half, bool) or not isinstance(half, (int, float)) or not 0.0 <= half <= 0.5:
            raise ConfigError("start_pose_jitter.%s: must be in [0, 0.5] rad, got %r"
                              % (name, half))
    return tuple(sorted((str(name), float(half)) for name, half in value.items()))


def _trial_indices(value, trials):
    """only_trials: a list of trial indices in [0, trials); empty = every trial."""
    if not isinstance(value, (list, tuple)) or not all(
            isinstance(i, int) and not isinstance(i, bool) and 0 <= i < trials for i in value):
        raise ConfigError("only_trials: must be a list of trial indices in [0, %d), got %r"
                          % (trials, value))
    return tuple(sorted(set(value)))


def _shard(value):
    """shard: "i/n" (shard i of n, 0 <= i < n) -> (i, n); "" = the whole campaign."""
    if value in ("", None):
        return ()
    parts = str(value).split("/")
    if len(parts) == 2 and all(p.strip().isdigit() for p in parts):
        index, count = int(parts[0]), int(parts[1])
        if 0 <= index < count:
            return () if count == 1 else (index, count)
    raise ConfigError("shard: must be i/n with 0 <= i < n (shard i of n), or empty, got %r"
                      % (value,))


def campaign_trials(config):
    """The trial indices this campaign runs, in order: only_trials (or every trial) and, of
    those, with a shard (i, n), the i-th, (i+n)-th, ... (round robin: the n shards of a campaign
    share its trials evenly and together run each once; docs/evaluation.md, "Shards")."""
    indices = list(config.only_trials or range(config.trials))
    if config.shard:
        index, count = config.shard
        indices = indices[index::count]
    return indices


def load_campaign_config(params, source="trial_manager.yaml"):
    """CampaignConfig from a flat dict of parameters (the node's private namespace)."""
    known = {field.name for field in dataclasses.fields(CampaignConfig)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ConfigError("unknown parameter(s) %s in %s" % (", ".join(unknown), source))
    run_dir = params.get("run_dir", "")
    if not isinstance(run_dir, str) or not run_dir:
        raise ConfigError("run_dir: must name the results folder (results/<run>)")
    control_law = params.get("control_law", "")
    if not isinstance(control_law, str) or not (
            control_law == "" or CONTROL_LAW_NAME.match(control_law)):
        raise ConfigError("control_law: must be a control law's name (paper, ibvs, ...) "
                          "or empty (the servo's own), got %r" % (control_law,))
    selection = params.get("selection", {}) or {}
    if not isinstance(selection, dict):
        raise ConfigError("selection: must be a mapping")
    try:
        rules = SelectionRules(
            min_offset_px=_number(selection, "min_offset_px", float, 0.0,
                                  defaults=_SELECTION_DEFAULTS),
            max_offset_px=_number(selection, "max_offset_px", float, 0.0, strict_low=True,
                                  defaults=_SELECTION_DEFAULTS),
            border_px=_number(selection, "border_px", float, 0.0, defaults=_SELECTION_DEFAULTS))
    except ValueError as error:
        raise ConfigError("selection.%s" % error) from error
    shoulder = params.get("shoulder_position", list(CampaignConfig.shoulder_position))
    if not (isinstance(shoulder, (list, tuple)) and len(shoulder) == 3
            and all(isinstance(v, (int, float)) for v in shoulder)):
        raise ConfigError("shoulder_position: must be [x, y, z] in metres (world), got %r"
                          % (shoulder,))
    trials = _number(params, "trials", int, 1)
    config = CampaignConfig(
        run_dir=run_dir,
        trials=trials,
        only_trials=_trial_indices(params.get("only_trials", []), trials),
        shard=_shard(params.get("shard", "")),
        base_seed=_number(params, "base_seed", int, 0),
        seed_attempts=_number(params, "seed_attempts", int, 1, MAX_SEED_ATTEMPTS),
        control_law=control_law,
        tracker_backend=str(params.get("tracker_backend", _DEFAULTS.tracker_backend)),
        trial_timeout=_number(params, "trial_timeout", float, 0.0, strict_low=True),
        wall_timeout=_number(params, "wall_timeout", float, 0.0, strict_low=True),
        lockstep_retries=_number(params, "lockstep_retries", int, 0, 10),
        settle_frames=_number(params, "settle_frames", int, 1),
        trial_epoch=_number(params, "trial_epoch", float, 0.0),
        lost_grace=_number(params, "lost_grace", float, 0.0),
        rest_speed=_number(params, "rest_speed", float, 0.0, 0.1, strict_low=True),
        rest_frames=_number(params, "rest_frames", int, 1, 300),
        rest_timeout=_number(params, "rest_timeout", float, 0.0, strict_low=True),
        preview_every=_number(params, "preview_every", int, 1),
        preview_scale=_number(params, "preview_scale", float, 0.0, 1.0, strict_low=True),
        jpeg_quality=_number(params, "jpeg_quality", int, 1, 100),
        shoulder_position=tuple(float(v) for v in shoulder),
        min_reach=_number(params, "min_reach", float, 0.0),
        max_reach=_number(params, "max_reach", float, 0.0, strict_low=True),
        analyse_at_end=bool(params.get("analyse_at_end", _DEFAULTS.analyse_at_end)),
        selection_only=bool(params.get("selection_only", _DEFAULTS.selection_only)),
        view_attempts=_number(params, "view_attempts", int, 1),
        good_enough_px=_number(params, "good_enough_px", float, 0.0),
        start_pose_jitter=_jitter(params.get("start_pose_jitter",
                                             dict(_DEFAULTS.start_pose_jitter))),
        selection=rules,
        cuts_per_tree=_number(params, "cuts_per_tree", int, 0, 100),
        cut_epoch=_number(params, "cut_epoch", float, 0.0, strict_low=True),
        retreat_joint_speed=_number(params, "retreat_joint_speed", float, 0.0, 3.14,
                                    strict_low=True),
        retreat_timeout=_number(params, "retreat_timeout", float, 0.0, strict_low=True))
    if config.base_seed + config.trials - 1 > MAX_PRIMARY_SEED:
        raise ConfigError("base_seed: base_seed + trials - 1 must be <= %d, got %d"
                          % (MAX_PRIMARY_SEED, config.base_seed + config.trials - 1))
    if config.cuts_per_tree and (config.cuts_per_tree + 1) * config.cut_epoch > config.trial_epoch:
        raise ConfigError("cut_epoch: a tree's view and its cuts ((cuts_per_tree + 1) x cut_epoch "
                          "= %g s) must fit in a trial_epoch (%g s)"
                          % ((config.cuts_per_tree + 1) * config.cut_epoch, config.trial_epoch))
    if config.selection_only and config.cuts_per_tree:
        raise ConfigError("selection_only: lists one target per trial, not the cuts of a tree "
                          "(cuts_per_tree > 0)")
    if config.min_reach >= config.max_reach:
        raise ConfigError("min_reach (%g) must be < max_reach (%g)"
                          % (config.min_reach, config.max_reach))
    return config


def world_seeds(base_seed, trial_index, attempts):
    """The world seeds trial trial_index may use, in the order it tries them: its own seed
    base_seed + trial_index, then that seed's own fallbacks (see FALLBACK_SEEDS)."""
    primary = base_seed + trial_index
    return [primary] + [FALLBACK_SEEDS + MAX_SEED_ATTEMPTS * primary + k
                        for k in range(1, attempts)]


def is_reachable(config, position):
    """A coarse workspace test: the target lies in the shell the shear can reach."""
    distance = math.dist(config.shoulder_position, position)
    return config.min_reach <= distance <= config.max_reach
