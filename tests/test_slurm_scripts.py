"""The job-array scripts of slurm/ refuse what they cannot run, before anything is submitted
(docs/cluster.md). The whole path, a one-machine Slurm running a sharded campaign, is
slurm/check_on_one_machine.sh: it needs root and the Slurm packages, which the CI does not
install."""
import os
import subprocess

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SUBMIT = os.path.join(WORKSPACE, "slurm", "submit_campaign.sh")
SHARD = os.path.join(WORKSPACE, "slurm", "campaign_shard.sbatch")
ENV = {key: value for key, value in os.environ.items() if not key.startswith("SLURM_")}


def run(*command):
    return subprocess.run(list(command), env=ENV, capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize("args, message", [
    (["run", "0"], "SHARDS '0': a number from 1 to 99"),
    (["run", "100"], "SHARDS '100': a number from 1 to 99"),
    (["run", "two"], "SHARDS 'two'"),
    (["../up", "2"], "RUN_NAME '../up'"),
    (["run", "2", "shard:=0/2"], "shard:=0/2: the job array chooses each task's shard"),
    (["run", "2", "trials"], "'trials' is not a roslaunch argument"),
    (["--cpus", "0", "run", "2"], "--cpus needs a positive number"),
    (["--frobnicate", "run", "2"], "unknown option '--frobnicate'"),
    (["run"], "usage:"),
])
def test_submit_refuses_bad_arguments_before_submitting(args, message):
    result = run(SUBMIT, *args)
    assert result.returncode == 2, result.stdout + result.stderr
    assert message in result.stderr


def test_a_shard_script_outside_a_job_array_refuses():
    result = run(SHARD, WORKSPACE, "run")
    assert result.returncode == 2
    assert "not a task of a job array" in result.stderr
