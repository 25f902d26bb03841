"""The trial manager's configuration: the shipped file loads, bad values name their key."""
import os

import pytest
import yaml

from pruning_eval import campaign_config

CONFIG = os.path.join(os.path.dirname(__file__), "..", "config", "trial_manager.yaml")


def shipped(**changes):
    params = yaml.safe_load(open(CONFIG))
    params["run_dir"] = "/tmp/run"
    params.update(changes)
    return params


def test_shipped_config_loads():
    config = campaign_config.load_campaign_config(shipped())
    assert config.trials == 40 and config.selection.max_offset_px == 350.0
    assert campaign_config.is_reachable(config, (0.0, 0.7, 1.2))
    assert not campaign_config.is_reachable(config, (0.0, 2.0, 1.0))
    assert dict(config.start_pose_jitter)["shoulder_pan_joint"] == 0.25


def test_the_code_defaults_are_the_shipped_file_s_values():
    """A key left out of trial_manager.yaml must mean what the file says: the configuration
    loaded from the file equals the one loaded from nothing but run_dir."""
    from_file = campaign_config.load_campaign_config(shipped())
    from_code = campaign_config.load_campaign_config({"run_dir": "/tmp/run"})
    differ = {field: (getattr(from_code, field), getattr(from_file, field))
              for field in from_file.__dataclass_fields__
              if getattr(from_code, field) != getattr(from_file, field)}
    assert differ == {}


def test_the_shards_of_a_campaign_run_each_of_its_trials_once():
    for only in ([], [2, 5, 6, 9, 11]):
        whole = campaign_config.campaign_trials(
            campaign_config.load_campaign_config(shipped(trials=12, only_trials=only)))
        shards = [campaign_config.campaign_trials(campaign_config.load_campaign_config(
            shipped(trials=12, only_trials=only, shard="%d/3" % i))) for i in range(3)]
        assert sorted(sum(shards, [])) == whole
        assert max(map(len, shards)) - min(map(len, shards)) <= 1
    assert shards[1] == [5, 11]
    assert campaign_config.load_campaign_config(shipped(shard="0/1")).shard == ()


def test_only_trials_selects_indices_in_order():
    config = campaign_config.load_campaign_config(shipped(only_trials=[30, 17, 30]))
    assert config.only_trials == (17, 30)
    assert campaign_config.load_campaign_config(shipped()).only_trials == ()


@pytest.mark.parametrize("key, value, message", [
    ("trials", 0, "trials: must be >= 1"),
    ("trials", 2.5, "trials: must be an integer"),
    ("trial_timeout", -1.0, "trial_timeout: must be > 0"),
    ("control_law", "p i d", "control_law: must be a control law's name"),
    ("preview_scale", 2.0, "preview_scale"),
    ("run_dir", "", "run_dir"),
    ("shoulder_position", [0, 1], "shoulder_position"),
    ("max_reach", 0.2, "min_reach (0.35) must be < max_reach"),
    ("selection", {"min_offset_px": 400.0}, "selection."),
    ("colour", 1, "unknown parameter(s) colour"),
    ("view_attempts", 0, "view_attempts: must be >= 1"),
    ("shard", "3/3", "shard: must be i/n with 0 <= i < n"),
    ("shard", "1", "shard: must be i/n"),
    ("shard", "-1/2", "shard: must be i/n"),
    ("lockstep_retries", -1, "lockstep_retries: must be >= 0"),
    ("only_trials", [3, 40], "only_trials: must be a list of trial indices in .0, 40)"),
    ("only_trials", "17", "only_trials: must be a list"),
    ("start_pose_jitter", {"elbow_joint": 1.0}, "start_pose_jitter.elbow_joint: must be in"),
    ("start_pose_jitter", [0.1], "start_pose_jitter: must map joint names"),
    ("cuts_per_tree", -1, "cuts_per_tree: must be >= 0"),
    ("cuts_per_tree", 10, "= 1100 s) must fit in a trial_epoch (1000 s)"),
    ("retreat_joint_speed", 0.0, "retreat_joint_speed: must be > 0"),
    ("retreat_joint_speed", 4.0, "retreat_joint_speed: must be > 0 and <= 3.14"),
])
def test_bad_values_are_named(key, value, message):
    with pytest.raises(campaign_config.ConfigError,
                       match=message.replace("(", r"\(").replace(")", r"\)")):
        campaign_config.load_campaign_config(shipped(**{key: value}))


def test_world_seeds_of_different_trials_and_base_seeds_never_overlap():
    seen = {}
    for base in (1000, 1040, 7000, 9000):
        for index in range(40):
            for seed in campaign_config.world_seeds(base, index, campaign_config.MAX_SEED_ATTEMPTS):
                world = base + index
                # only its own world's
                assert seen.setdefault(seed, world) == world, (seed, base, index)
                assert 0 <= seed < 2 ** 32
    assert campaign_config.world_seeds(1000, 3, 2)[0] == 1003


def test_seeds_beyond_the_fallback_range_are_refused():
    with pytest.raises(campaign_config.ConfigError, match="base_seed"):
        campaign_config.load_campaign_config({"run_dir": "/tmp/x",
                                              "base_seed": campaign_config.MAX_PRIMARY_SEED})
    with pytest.raises(campaign_config.ConfigError, match="seed_attempts"):
        campaign_config.load_campaign_config({"run_dir": "/tmp/x", "seed_attempts": 17})


def test_the_shipped_campaign_is_one_cut_per_trial_and_nine_cuts_fit_a_tree():
    assert campaign_config.load_campaign_config(shipped()).cuts_per_tree == 0
    assert campaign_config.load_campaign_config(shipped(cuts_per_tree=9)).cuts_per_tree == 9


def test_selection_only_is_off_by_default_and_not_for_several_cuts_per_tree():
    assert not campaign_config.load_campaign_config(shipped()).selection_only
    assert campaign_config.load_campaign_config(shipped(selection_only=True)).selection_only
    with pytest.raises(campaign_config.ConfigError, match="selection_only: lists one target"):
        campaign_config.load_campaign_config(shipped(selection_only=True, cuts_per_tree=3))
