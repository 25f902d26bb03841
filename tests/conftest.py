"""Fixtures of the top-level tests."""
import os

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def workspace(tmp_path):
    """A copy of the workspace's top level that runs the real launch files and build."""
    ws = tmp_path / "ws"
    ws.mkdir()
    with open(os.path.join(WORKSPACE, "run_campaign.sh")) as stream:
        (ws / "run_campaign.sh").write_text(stream.read())
    (ws / "catkin_ws_setup.sh").write_text("#!/bin/sh\n# the workspace is built (run_tests.sh)\n"
                                           "exit 0\n")
    (ws / "workspace_env.bash").write_text('source "%s/workspace_env.bash"\n' % WORKSPACE)
    for name in ("run_campaign.sh", "catkin_ws_setup.sh"):
        (ws / name).chmod(0o755)
    (ws / "launch").symlink_to(os.path.join(WORKSPACE, "launch"))
    return ws
