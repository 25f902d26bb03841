"""Nothing of the stack answers from the network (docs/network.md): run_campaign.sh and
run_tests.sh start every master and node through LOOPBACK_ONLY (workspace_env.bash), a network
namespace whose only interface is loopback. roscpp's XML-RPC server listens on every interface
(0.0.0.0) whatever ROS_IP says; in that namespace "every interface" is loopback alone, and none
of the nodes' ports exists on the machine's own interfaces.

The campaign test runs a 1-trial campaign from a throwaway copy of the workspace's top level
(tests/conftest.py) and, while it runs, looks at the servo's sockets: the
roscpp node that a remote XML-RPC `shutdown` used to stop."""
import os
import socket
import subprocess
import time

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PATH="/usr/bin:/bin:/usr/sbin:/sbin:" + os.environ.get("PATH", ""))
ENV.pop("PRUNING_NETWORK", None)
needs_sourced_workspace = pytest.mark.skipif(
    not os.environ.get("ROS_PACKAGE_PATH"),
    reason="source devel/setup.bash first (run_tests.sh does)")
CAMPAIGN_PORT = 11481  # private: never the default 11311 another campaign may use


def interfaces(pid):
    """Names of the network interfaces in the namespace of process pid."""
    with open("/proc/%d/net/dev" % pid) as stream:
        return sorted(line.split(":")[0].strip() for line in stream.readlines()[2:])


def listening_sockets(pid, table_pid=None):
    """{inode: (local address hex, port)} of the TCP sockets in LISTEN state that pid owns, as
    the network namespace of table_pid (default: pid's own) lists them."""
    owned = set()
    for fd in os.listdir("/proc/%d/fd" % pid):
        try:
            target = os.readlink("/proc/%d/fd/%s" % (pid, fd))
        except OSError:
            continue
        if target.startswith("socket:["):
            owned.add(target[len("socket:["):-1])
    found = {}
    for table in ("tcp", "tcp6"):
        with open("/proc/%d/net/%s" % (table_pid or pid, table)) as stream:
            for line in stream.readlines()[1:]:
                fields = line.split()
                local, state, inode = fields[1], fields[3], fields[9]
                if state == "0A" and inode in owned:  # 0A = TCP_LISTEN
                    address, port = local.split(":")
                    found[inode] = (address, int(port, 16))
    return found


def run_listener(prefix_env):
    """A TCP server on 0.0.0.0 (as roscpp's) started through LOOPBACK_ONLY; returns (process,
    port)."""
    script = ("import socket, sys; s = socket.socket(); s.bind(('0.0.0.0', 0)); s.listen(1); "
              "print(s.getsockname()[1], flush=True); sys.stdin.read()")
    process = subprocess.Popen(
        ["bash", "-c", 'source "$0/workspace_env.bash" && exec "${LOOPBACK_ONLY[@]}" '
         '/usr/bin/python3 -c "$1"', WORKSPACE, script],
        env=dict(ENV, **prefix_env), stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    return process, int(process.stdout.readline())


def reachable(port):
    with socket.socket() as probe:
        probe.settimeout(2.0)
        return probe.connect_ex(("127.0.0.1", port)) == 0


@needs_sourced_workspace
def test_a_server_on_every_interface_is_unreachable_through_loopback_only():
    isolated, port = run_listener({})
    try:
        assert interfaces(isolated.pid) == ["lo"]
        sockets = listening_sockets(isolated.pid)
        assert [p for _, p in sockets.values()] == [port], sockets  # it does listen, in there
        assert listening_sockets(isolated.pid, table_pid=os.getpid()) == {}
        assert not reachable(port)
    finally:
        isolated.kill()
        isolated.wait(5)
    # The control: the same server in the machine's namespace (PRUNING_NETWORK=host) answers.
    shared, port = run_listener({"PRUNING_NETWORK": "host"})
    try:
        assert os.readlink("/proc/%d/ns/net" % shared.pid) == os.readlink("/proc/self/ns/net")
        assert reachable(port)
    finally:
        shared.kill()
        shared.wait(5)


def descendant(pid, command):
    """The PID of the first process named command (its /proc comm) among pid's descendants
    (run_campaign.sh -> roslaunch -> its nodes), or None."""
    frontier = [pid]
    while frontier:
        parent = frontier.pop()
        try:
            tasks = os.listdir("/proc/%d/task" % parent)
        except OSError:
            continue
        for task in tasks:
            try:
                with open("/proc/%d/task/%s/children" % (parent, task)) as stream:
                    children = [int(child) for child in stream.read().split()]
            except OSError:
                continue
            for child in children:
                try:
                    with open("/proc/%d/comm" % child) as stream:
                        if stream.read().strip() == command:
                            return child
                except OSError:
                    continue
                frontier.append(child)
    return None


@needs_sourced_workspace
def test_the_campaigns_roscpp_nodes_do_not_answer_from_the_machines_interfaces(workspace):
    port = CAMPAIGN_PORT
    env = dict(ENV, ROS_MASTER_URI="http://127.0.0.1:%d" % port, CAMPAIGN_STOP_TIMEOUT="15")
    with open(str(workspace / "run_campaign.out"), "w") as log:
        campaign = subprocess.Popen([str(workspace / "run_campaign.sh"), "net_test", "trials:=1"],
                                    env=env, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
        try:
            deadline = time.time() + 180
            pid = None
            while pid is None and campaign.poll() is None and time.time() < deadline:
                pid = descendant(campaign.pid, "visp_servo_node")
                time.sleep(0.5)
            assert pid, "no visp_servo_node came up:\n" + \
                (workspace / "run_campaign.out").read_text()[-3000:]
            # Its XML-RPC and TCPROS servers, once it has opened them.
            deadline = time.time() + 60
            own = {}
            while len(own) < 2 and time.time() < deadline:
                own = listening_sockets(pid)
                time.sleep(0.2)
            assert interfaces(pid) == ["lo"]
            assert any(address in ("00000000", "00000000000000000000000000000000")
                       for address, _ in own.values()), own  # roscpp: every interface
            assert listening_sockets(pid, table_pid=os.getpid()) == {}
            assert not any(reachable(p) for _, p in own.values())
            assert campaign.wait(300) == 0, (workspace / "run_campaign.out").read_text()[-3000:]
            assert (workspace / "results" / "net_test" / "report" / "trials.csv").exists()
        finally:
            if campaign.poll() is None:
                os.killpg(campaign.pid, 9)
                campaign.wait(10)
