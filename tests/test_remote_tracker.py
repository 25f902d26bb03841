"""The tracker on another machine (docs/network.md, "The tracker on another machine"):
tests/remote_tracker_check.py, in a network namespace of its own, makes a second namespace the
"GPU host" (its own address on a veth pair, an SSH server), and roslaunch starts tracker_node
there through tracker_node.launch host:=10.77.0.2 and its env-loader; the probe here sends
images and times the answers, once with the tracker here and once there."""
import json
import os
import shutil
import subprocess
import sys

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHECK = os.path.join(WORKSPACE, "tests", "remote_tracker_check.py")


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root: network namespaces and an sshd")
@pytest.mark.skipif(not os.environ.get("ROS_PACKAGE_PATH"),
                    reason="source devel/setup.bash first (run_tests.sh does)")
def test_the_tracker_runs_on_the_other_host_and_answers_every_image(tmp_path):
    assert shutil.which("sshd") or os.path.exists("/usr/sbin/sshd"), \
        "openssh-server is missing: ./catkin_ws_setup.sh installs it (debian_packages.txt)"
    out = tmp_path / "remote_tracker.json"
    result = subprocess.run(["unshare", "--net", "--", sys.executable, CHECK, str(out),
                             "--frames", "50"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    figures = json.loads(out.read_text())
    local, remote = figures["local"], figures["remote"]
    # Started where it was told: here, then in the tracker host's namespace, advertising the
    # address the env-loader found on the route to the master.
    assert local["namespace_inode"] == figures["here_namespace_inode"]
    assert local["advertised_host"] == figures["here"]
    assert remote["namespace_inode"] == figures["remote_namespace_inode"]
    assert remote["advertised_host"] == figures["tracker_host"]
    for run in (local, remote):
        assert run["frames"] == 40  # every image answered (the first ten are the warm-up)
        assert 0.0 < run["processing_ms_median"] < run["round_trip_ms_median"]
        assert run["transport_ms_median"] > 0.0
