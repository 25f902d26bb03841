#!/usr/bin/env bash
# Prints the speed figures of every package (run on an otherwise idle machine):
# IK (trac_ik protocol and per-cycle cost), simulator (RGB-D fps against a MuJoCo peer) and
# trackers (klt and CoTracker3 ms per frame, peak memory). Installs and builds first.
#
#   ./run_benchmarks.sh [ik|sim|trackers ...]   (default: all three)
set -euo pipefail
WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$WORKSPACE/catkin_ws_setup.sh"
# shellcheck disable=SC1091
source "$WORKSPACE/workspace_env.bash"
selected=("$@")
[ ${#selected[@]} -gt 0 ] || selected=(ik sim trackers)
for name in "${selected[@]}"; do
  echo "=== benchmark: $name ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg))"
  case "$name" in
    ik) "$WORKSPACE/src/pruning_visp_servo/scripts/benchmark_ik" ;;
    sim) "$WORKSPACE/src/pruning_sim/scripts/benchmark_sim" ;;
    trackers) "$WORKSPACE/src/cotracker_ros/scripts/benchmark_trackers" ;;
    *) echo "unknown benchmark '$name' (ik, sim, trackers)" >&2; exit 1 ;;
  esac
done
