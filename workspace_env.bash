# Sourced by run_tests.sh, run_campaign.sh and run_benchmarks.sh after catkin_ws_setup.sh:
# Debian's python3 first on PATH (a pyenv or venv python3 has no rospy), the built workspace,
# and a ROS master bound to the loopback interface (docs/bad_input.md; ROS_MASTER_URI may be overridden).
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
set +u  # Debian's ROS profile scripts read unset variables
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/devel/setup.bash"
set -u
export ROS_HOSTNAME=localhost
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"

# The command prefix that runs a program in a network namespace of its own, whose only
# interface is loopback (up): nothing started through it answers from another machine.
# roscpp's XML-RPC and TCPROS servers listen on every interface whatever ROS_IP or
# ROS_HOSTNAME say (docs/network.md). It execs the program (the same PID, as a kill or a
# process group expects). PRUNING_NETWORK=host runs it in the machine's namespace instead.
LOOPBACK_ONLY=()
if [ "${PRUNING_NETWORK:-loopback}" != host ]; then
  LOOPBACK_ONLY=(unshare --net)
  [ "$(id -u)" -eq 0 ] || LOOPBACK_ONLY+=(--map-root-user)  # a user namespace grants the right
  # shellcheck disable=SC2016  # $@ is the inner shell's
  LOOPBACK_ONLY+=(-- /bin/bash -c 'ip link set lo up && exec "$@"' loopback_only)
fi
# require_loopback_only SCRIPT: exits with status 2 and says why when the kernel refuses it.
require_loopback_only() {
  [ ${#LOOPBACK_ONLY[@]} -eq 0 ] && return 0
  local error
  if ! error="$("${LOOPBACK_ONLY[@]}" true 2>&1)"; then
    echo "$1: error: cannot run the ROS nodes in a loopback-only network namespace: ${error:-unshare failed}" >&2
    echo "  (this kernel refuses network or user namespaces); PRUNING_NETWORK=host $1 ... runs them in" >&2
    echo "  the machine's namespace, where roscpp nodes listen on every interface (docs/network.md)" >&2
    exit 2
  fi
}
