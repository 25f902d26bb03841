"""run_campaign.sh and an interrupted campaign (docs/bad_input.md: "interrupted campaign (Ctrl-C,
kill, crash) -> no stale node of the old run survives into the new one"): it refuses to start on a
ROS master port where a master or processes of an earlier run are alive, and its own master
and nodes die with it when it is killed.

The script runs from a throwaway copy of the workspace's top level (tests/conftest.py): its own
run_campaign.sh, results/ and a catkin_ws_setup.sh that does nothing, with the real launch
files and built workspace (devel/, which run_tests.sh builds first; a test must not build)."""
import os
import signal
import socket
import subprocess
import time

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""), ROS_IP="127.0.0.1")
needs_sourced_workspace = pytest.mark.skipif(
    not os.environ.get("ROS_PACKAGE_PATH"),
    reason="source devel/setup.bash first (run_tests.sh does)")
PORTS = range(11450, 11471)  # private ports: never the default 11311 another campaign may use


def _listening(port):
    with socket.socket() as probe:
        probe.settimeout(0.5)
        return probe.connect_ex(("127.0.0.1", port)) == 0


def free_port():
    for port in PORTS:
        if _listening(port) or processes_on(port):
            continue
        with socket.socket() as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                continue
        return port
    pytest.skip("no free port in %s..%s" % (PORTS[0], PORTS[-1]))


def processes_on(port):
    """{pid: command line} of the processes whose ROS_MASTER_URI names port, and of any
    rosmaster/roslaunch/roscore given it (-p), but this one."""
    found = {}
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) == os.getpid():
            continue
        try:
            with open("/proc/%s/cmdline" % name, "rb") as stream:
                argv = stream.read().split(b"\0")
            with open("/proc/%s/environ" % name, "rb") as stream:
                environ = stream.read().split(b"\0")
        except OSError:
            continue
        uri = next((entry.split(b"=", 1)[1] for entry in environ
                    if entry.startswith(b"ROS_MASTER_URI=")), b"")
        on_port = uri.rstrip(b"/").endswith(b":%d" % port)
        tool = (any(os.path.basename(arg) in (b"rosmaster", b"roslaunch", b"roscore")
                    for arg in argv[:2])
                and str(port).encode() in argv)
        if on_port or tool:
            found[int(name)] = b" ".join(argv).decode(errors="replace")
    return found


def kill_all_on(port):
    for pid in processes_on(port):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def env_for(port):
    return dict(ENV, ROS_MASTER_URI="http://127.0.0.1:%d" % port, CAMPAIGN_STOP_TIMEOUT="15")


def wait_until(condition, timeout, step=0.2):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(step)
    return condition()


@needs_sourced_workspace
def test_refuses_a_port_where_a_master_runs(workspace):
    port = free_port()
    master = subprocess.Popen(["roscore", "-p", str(port)], env=env_for(port),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        assert wait_until(lambda: _listening(port), 30), "roscore -p %d did not come up" % port
        started = time.time()
        result = subprocess.run([str(workspace / "run_campaign.sh"), "guard_test", "trials:=1"],
                                env=env_for(port), capture_output=True, text=True, timeout=60)
        elapsed = time.time() - started
        assert result.returncode == 2, result.stdout + result.stderr
        assert elapsed < 10, elapsed
        assert "port %d" % port in result.stderr and str(master.pid) in result.stderr, result.stderr
        assert "kill %d" % master.pid in result.stderr, result.stderr  # what to do
        assert "ROS_MASTER_URI=http://localhost:%d" % (port + 1) in result.stderr, result.stderr
        assert not (workspace / "results").exists()  # nothing started, nothing written
    finally:
        os.killpg(master.pid, signal.SIGINT)
        try:
            master.wait(15)
        except subprocess.TimeoutExpired:
            os.killpg(master.pid, signal.SIGKILL)
            master.wait(5)
        kill_all_on(port)  # the master's children, and a campaign that was not refused


@needs_sourced_workspace
def test_refuses_a_port_where_a_node_of_an_earlier_run_lives(workspace):
    """No master (it was killed), but a node that roslaunch started is still there."""
    port = free_port()
    node = subprocess.Popen(["python3", "-c", "import time; time.sleep(60)", "__name:=stale_node"],
                            env=env_for(port), start_new_session=True)
    # A roslaunch that only reads a launch file (roslaunch --nodes, as a lint does) starts
    # nothing and must not be reported.
    query_tool = os.path.join(str(workspace), "roslaunch")
    with open(query_tool, "w") as stream:
        stream.write("import time\ntime.sleep(60)\n")
    query = subprocess.Popen(["python3", query_tool, "--nodes", "campaign.launch"],
                             env=env_for(port), start_new_session=True)
    try:
        assert wait_until(lambda: node.pid in processes_on(port), 10)
        result = subprocess.run([str(workspace / "run_campaign.sh"), "guard_test"],
                                env=env_for(port), capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stdout + result.stderr
        assert ("    %d  " % node.pid in result.stderr
                and "__name:=stale_node" in result.stderr), result.stderr
        assert "kill %d" % node.pid in result.stderr, result.stderr
        assert str(query.pid) not in result.stderr, result.stderr
        assert not (workspace / "results").exists()
    finally:
        for process in (node, query):
            process.kill()
            process.wait(5)
        kill_all_on(port)  # a campaign that was not refused


@needs_sourced_workspace
@pytest.mark.parametrize("how", ["SIGTERM to the script", "Ctrl-C"])
def test_the_master_and_nodes_die_with_the_campaign_script(workspace, how):
    port = free_port()
    run_dir = workspace / "results" / "guard_run"
    log = open(str(workspace / "run_campaign.out"), "w")
    # Three trials: the campaign cannot end by itself between the test seeing a trial run and
    # the signal arriving, however loaded the machine.
    # SIGINT as a terminal leaves it: a test run started in the background (nohup, CI) passes
    # SIGINT on ignored, and bash cannot trap a signal ignored when it starts.
    campaign = subprocess.Popen([str(workspace / "run_campaign.sh"), "guard_run", "trials:=3"],
                                env=env_for(port), stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))

    def trial_running():
        return any(name.endswith(".bag.active")
                   for _, _, names in os.walk(str(run_dir)) for name in names)

    def nodes_up():
        if trial_running():
            return True
        try:
            listed = subprocess.run(["rosnode", "list"], env=env_for(port), capture_output=True,
                                    text=True, timeout=5).stdout.split()
        except subprocess.TimeoutExpired:
            return False
        return "/pruning_sim" in listed and "/trial_manager" in listed

    try:
        up = wait_until(lambda: campaign.poll() is not None or nodes_up(), 180, step=1.0)
        assert up and campaign.poll() is None, "the campaign ended before its nodes were up:\n" + \
            open(str(workspace / "run_campaign.out")).read()[-4000:]
        # Into the first trial if it gets there soon, so that the trial manager sees the
        # shutdown in the middle of it.
        in_trial = wait_until(trial_running, 30, step=0.5)
        assert processes_on(port)
        if how == "Ctrl-C":  # a terminal's Ctrl-C: SIGINT to the foreground process group
            os.killpg(campaign.pid, signal.SIGINT)
        else:
            os.kill(campaign.pid, signal.SIGTERM)  # the script only, not its process group
        campaign.wait(40)
        assert campaign.returncode == (130 if how == "Ctrl-C" else 143), campaign.returncode
        assert wait_until(lambda: not processes_on(port), 20), processes_on(port)
        assert not _listening(port)
        campaign_log = (run_dir / "campaign.log").read_text()
        assert "shutting down processing monitor" in campaign_log  # roslaunch's orderly shutdown
        if in_trial:  # the trial manager saw it: the trial cut short is not recorded
            assert "interrupted; not recorded" in campaign_log, campaign_log[-3000:]
            recorded = sorted(path.stem for path in run_dir.glob("trials/trial_*.json"))
            assert sorted(path.stem for path in run_dir.glob("bags/*.bag")) == recorded
            assert not list(run_dir.glob("bags/*.active"))
    finally:
        if campaign.poll() is None:
            os.killpg(campaign.pid, signal.SIGKILL)
            campaign.wait(10)
        kill_all_on(port)
        log.close()
