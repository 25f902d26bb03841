#!/usr/bin/env bash
# The main job: installs and builds (catkin_ws_setup.sh), then runs the headless evaluation
# campaign (launch/campaign.launch) and writes bags, per-trial results and the report under
# results/<run>/. Started again with the same run name, a campaign resumes where it stopped.
#
#   ./run_campaign.sh [RUN_NAME] [roslaunch args, e.g. trials:=5 control_law:=paper]
set -euo pipefail

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
RUN_NAME="campaign-$(date +%Y%m%d-%H%M%S)"
if [ $# -gt 0 ] && [[ "$1" != *":="* ]]; then RUN_NAME="$1"; shift; fi
"$WORKSPACE/catkin_ws_setup.sh"

# shellcheck disable=SC1091
source "$WORKSPACE/workspace_env.bash"

RUN_DIR="$WORKSPACE/results/$RUN_NAME"
mkdir -p "$RUN_DIR"
echo "run_campaign.sh: campaign $RUN_NAME -> $RUN_DIR"
started=$(date +%s)
roslaunch "$WORKSPACE/launch/campaign.launch" run_dir:="$RUN_DIR" "$@" 2>&1 | tee "$RUN_DIR/campaign.log"
echo "run_campaign.sh: campaign took $(( $(date +%s) - started )) s wall clock"
if [ ! -f "$RUN_DIR/report/report.md" ]; then
  echo "run_campaign.sh: no report was written (see $RUN_DIR/campaign.log)" >&2
  exit 1
fi
cat "$RUN_DIR/report/report.md"
echo "run_campaign.sh: report in $RUN_DIR/report/ (report.md, trials.csv, summary.json, figures)"
