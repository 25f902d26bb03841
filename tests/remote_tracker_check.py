#!/usr/bin/env python3
"""The tracker on another machine, on one machine (docs/network.md, "The tracker on another
machine"): a second network namespace stands in for the GPU host, with its own address and an
SSH server; roslaunch starts tracker_node there through tracker_node.launch host:=ADDRESS and
the env-loader, as it would on a real second machine, and the rest stays here.

  unshare --net -- tests/remote_tracker_check.py OUT.json [--frames N]

Run as root in a network namespace of its own (unshare --net, as tests/test_remote_tracker.py
does): it adds a veth pair to the namespace it runs in. Here = 10.77.0.1 (the master, the
parent roslaunch, this probe), the tracker host = 10.77.0.2. It sends N synthetic 640x480
images to the tracker, first started here, then on the tracker host, one at a time (lockstep),
and writes per run: where the node ran (its advertised address and network namespace), and per
frame the round trip (image published here -> its TrackedPoints received here), the tracker's
own processing_time_s, and their difference, the transport (two 0.9 MB images' worth of TCP
over the veth or loopback, ROS serialisation). The added latency of the remote host is the
difference of the two runs' transports.
"""

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE, REMOTE = "10.77.0.1", "10.77.0.2"
MASTER_PORT = 11711
WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def sh(*command, netns_of=None):
    """Runs a command (in the network namespace of process netns_of), failing loudly."""
    prefix = ["nsenter", "--net=/proc/%d/ns/net" % netns_of] if netns_of else []
    result = subprocess.run(prefix + list(command), capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError("%s: %s" % (" ".join(command), result.stderr.strip()))
    return result.stdout


def make_tracker_host(tmp):
    """The second namespace, wired to this one, with an SSH server that lets root in by key.

    Returns (the namespace's holder process, sshd, the client's HOME)."""
    holder = subprocess.Popen(["unshare", "--net", "sleep", "infinity"])
    time.sleep(0.2)
    sh("ip", "link", "set", "lo", "up")
    sh("ip", "link", "add", "pr_here", "type", "veth", "peer", "name", "pr_remote",
       "netns", str(holder.pid))
    sh("ip", "addr", "add", HERE + "/24", "dev", "pr_here")
    sh("ip", "link", "set", "pr_here", "up")
    for command in (["ip", "link", "set", "lo", "up"],
                    ["ip", "addr", "add", REMOTE + "/24", "dev", "pr_remote"],
                    ["ip", "link", "set", "pr_remote", "up"]):
        sh(*command, netns_of=holder.pid)
    home = os.path.join(tmp, "home")
    os.makedirs(os.path.join(home, ".ssh"), mode=0o700)
    host_key = os.path.join(tmp, "host_key")
    client_key = os.path.join(home, ".ssh", "id_ed25519")
    for key in (host_key, client_key):
        sh("ssh-keygen", "-q", "-t", "ed25519", "-N", "", "-f", key)
    with open(os.path.join(tmp, "authorized_keys"), "w") as stream:
        stream.write(open(client_key + ".pub").read())
    with open(os.path.join(home, ".ssh", "known_hosts"), "w") as stream:
        stream.write("%s %s" % (REMOTE, open(host_key + ".pub").read()))
    os.makedirs("/run/sshd", exist_ok=True)  # sshd's privilege separation directory
    sshd = subprocess.Popen(
        ["nsenter", "--net=/proc/%d/ns/net" % holder.pid, "/usr/sbin/sshd", "-D", "-e",
         "-f", "/dev/null", "-h", host_key, "-o", "ListenAddress=%s:22" % REMOTE,
         "-o", "AuthorizedKeysFile=%s" % os.path.join(tmp, "authorized_keys"),
         "-o", "StrictModes=no", "-o", "PermitRootLogin=prohibit-password",
         "-o", "PasswordAuthentication=no", "-o", "UsePAM=no",
         "-o", "PidFile=%s" % os.path.join(tmp, "sshd.pid")],
        stdout=subprocess.DEVNULL, stderr=open(os.path.join(tmp, "sshd.log"), "w"))
    for _ in range(50):
        if subprocess.run(["bash", "-c", "exec 3<>/dev/tcp/%s/22" % REMOTE],
                          capture_output=True).returncode == 0:
            return holder, sshd, home
        time.sleep(0.1)
    raise RuntimeError("sshd on %s did not start: %s" % (
        REMOTE, open(os.path.join(tmp, "sshd.log")).read()))


class Probe:
    """Sends images to /camera/color/image_raw one at a time and times their answers."""

    def __init__(self):
        import rospy
        from pruning_msgs.msg import TrackedPoints
        from sensor_msgs.msg import Image
        self.rospy = rospy
        self.Image = Image
        self.answers = []
        self.cond = threading.Condition()
        rospy.init_node("remote_tracker_probe", disable_signals=True)
        self.pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=1)
        rospy.Subscriber("/tracker/points", TrackedPoints, self.on_points, queue_size=100)

    def on_points(self, msg):
        with self.cond:
            self.answers.append((time.perf_counter(), msg))
            self.cond.notify_all()

    def wait_for_tracker(self, timeout=60.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.pub.get_num_connections() > 0:
                time.sleep(0.5)  # the tracker's own subscription to /tracker/points settles
                return True
            time.sleep(0.1)
        return False

    def run(self, frames):
        from point_tracking.synthetic import MovingPlaneSequence
        from pruning_msgs.msg import TrackerQuery
        from pruning_msgs.srv import AddTrackerQuery
        seq = MovingPlaneSequence(num_frames=frames, seed=3, occluder=False)
        add_query = self.rospy.ServiceProxy("/tracker/add_query", AddTrackerQuery)
        add_query.wait_for_service(timeout=30.0)
        rows = []
        for k in range(frames):
            img = seq.frame(k)
            msg = self.Image(height=img.shape[0], width=img.shape[1], encoding="rgb8",
                             step=3 * img.shape[1], data=img.tobytes())
            msg.header.stamp = self.rospy.Time(1000 + k)
            msg.header.frame_id = "camera_color_optical_frame"
            with self.cond:
                count = len(self.answers)
            sent = time.perf_counter()
            self.pub.publish(msg)
            with self.cond:
                if not self.cond.wait_for(lambda: len(self.answers) > count, timeout=20.0):
                    raise RuntimeError("no /tracker/points for image %d within 20 s" % k)
                received, answer = self.answers[count]
            if answer.header.stamp != msg.header.stamp:
                raise RuntimeError("image %d answered with the stamp of another" % k)
            if k == 0:
                query = TrackerQuery(action=TrackerQuery.ADD, id=1, u=320.0, v=240.0)
                query.header.stamp = msg.header.stamp
                if not add_query(query).accepted:
                    raise RuntimeError("the tracker refused the query")
            rows.append({"round_trip_s": received - sent,
                         "processing_time_s": answer.processing_time_s,
                         "points": len(answer.points)})
        return rows


def tracker_location():
    """(advertised host, network namespace inode) of the running /tracker_node."""
    import rosgraph
    import xmlrpc.client
    from urllib.parse import urlparse
    uri = rosgraph.Master("/remote_tracker_probe").lookupNode("/tracker_node")
    _, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/remote_tracker_probe")
    return urlparse(uri).hostname, os.stat("/proc/%d/ns/net" % pid).st_ino


def summary(rows):
    """Medians over the frames after the first ten (the tracker and the connection warm)."""
    rows = rows[10:]
    transport = [r["round_trip_s"] - r["processing_time_s"] for r in rows]
    return {"frames": len(rows),
            "round_trip_ms_median": 1000 * statistics.median(r["round_trip_s"] for r in rows),
            "processing_ms_median": 1000 * statistics.median(r["processing_time_s"] for r in rows),
            "transport_ms_median": 1000 * statistics.median(transport),
            "transport_ms_p95": 1000 * sorted(transport)[int(0.95 * (len(transport) - 1))]}


def launch_tracker(env, host, log):
    command = ["roslaunch", "--wait", os.path.join(WORKSPACE, "src", "cotracker_ros", "launch",
                                                   "tracker_node.launch"), "backend:=klt",
               "host:=%s" % host, "host_user:=root"]
    return subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def stop(process, timeout=20.0):
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", help="JSON file of the figures")
    parser.add_argument("--frames", type=int, default=60)
    args = parser.parse_args()
    if os.geteuid() != 0:
        sys.exit("remote_tracker_check.py: needs root (network namespaces, sshd)")
    tmp = tempfile.mkdtemp(prefix="remote_tracker.")
    holder, sshd = None, None
    processes = []
    try:
        holder, sshd, home = make_tracker_host(tmp)
        env = dict(os.environ, ROS_IP=HERE, ROS_MASTER_URI="http://%s:%d" % (HERE, MASTER_PORT),
                   HOME=home, ROS_HOME=os.path.join(tmp, "ros"))
        env.pop("ROS_HOSTNAME", None)
        os.environ.update(env)
        os.environ.pop("ROS_HOSTNAME", None)
        master = subprocess.Popen(["roscore", "-p", str(MASTER_PORT)], env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)
        processes.append(master)
        probe = None
        result = {"here": HERE, "tracker_host": REMOTE,
                  "remote_namespace_inode": os.stat("/proc/%d/ns/net" % holder.pid).st_ino,
                  "here_namespace_inode": os.stat("/proc/self/ns/net").st_ino}
        for name, host in (("local", ""), ("remote", REMOTE)):
            log_path = os.path.join(tmp, "launch_%s.log" % name)
            with open(log_path, "w") as log:
                launch = launch_tracker(env, host, log)
                processes.append(launch)
                try:
                    if probe is None:
                        time.sleep(1.0)
                        probe = Probe()
                    if not probe.wait_for_tracker():
                        raise RuntimeError("the %s tracker did not subscribe: %s"
                                           % (name, open(log_path).read()[-3000:]))
                    address, namespace = tracker_location()
                    rows = probe.run(args.frames)
                    result[name] = dict(summary(rows), advertised_host=address,
                                        namespace_inode=namespace)
                finally:
                    stop(launch)
                    # the node gone from the master before the next run subscribes
                    time.sleep(1.0)
        result["added_latency_ms_median"] = (result["remote"]["transport_ms_median"]
                                             - result["local"]["transport_ms_median"])
        with open(args.out, "w") as stream:
            json.dump(result, stream, indent=1)
        print(json.dumps(result, indent=1))
        return 0
    finally:
        for process in processes:
            stop(process)
        for process in (sshd, holder):
            if process is not None:
                process.kill()
                process.wait()


if __name__ == "__main__":
    sys.exit(main())
