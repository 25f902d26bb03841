#!/usr/bin/env bash
# roslaunch's env-loader for a tracker_node started on another machine (tracker_node.launch
# host:=ADDRESS; docs/network.md, "The tracker on another machine"). roslaunch runs
# `env ROS_MASTER_URI=... remote_env.sh roslaunch -c ...` over SSH: this sets up the
# workspace this script belongs to (Debian's python3 first, devel/setup.bash) and the address
# the node advertises, then runs the command.
#
# ROS_IP: kept when the remote login sets it; else the address this machine uses to reach the
# master (the source address of its route there), so that the robot PC can reach the node back.
set -eo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# The first folder above this script with devel/setup.bash (the workspace, from
# src/cotracker_ros/scripts/) or setup.bash (an install space, from lib/cotracker_ros/).
SETUP=""
dir="$SCRIPT_DIR"
while [ "$dir" != / ] && [ -z "$SETUP" ]; do
  dir="$(dirname "$dir")"
  for candidate in "$dir/devel/setup.bash" "$dir/setup.bash"; do
    if [ -f "$candidate" ]; then SETUP="$candidate"; break; fi
  done
done
if [ -z "$SETUP" ]; then
  echo "remote_env.sh: error: no devel/setup.bash or setup.bash above $SCRIPT_DIR on $(hostname): build the workspace here (./catkin_ws_setup.sh)" >&2
  exit 1
fi
set +u  # Debian's ROS profile scripts read unset variables
# shellcheck disable=SC1090
source "$SETUP"
unset ROS_HOSTNAME
if [ -z "${ROS_IP:-}" ]; then
  master="${ROS_MASTER_URI:-}"  # roslaunch sets it for this command (env ROS_MASTER_URI=...)
  master_host="${master#*://}"
  master_host="${master_host%%/*}"
  master_host="${master_host%:*}"
  master_address="$(getent ahostsv4 "$master_host" 2>/dev/null | awk 'NR == 1 {print $1}')"
  ROS_IP="$(ip -4 route get "${master_address:-$master_host}" 2>/dev/null | sed -n 's/.* src \([0-9.]*\).*/\1/p')"
  [ -n "$ROS_IP" ] || { echo "remote_env.sh: error: no route from $(hostname) to the master '$master_host' (ROS_MASTER_URI '$master')" >&2; exit 1; }
  export ROS_IP
fi
exec "$@"
