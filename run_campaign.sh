#!/usr/bin/env bash
# The main job. Installs and builds (catkin_ws_setup.sh), then runs what the stack can run
# headless today and writes it under results/<run>/:
#   - the robot description check (URDF parse, frame tree, generator in sync).
# The 40-trial evaluation campaign (issue #6) will take this script's place as the main job.
#
#   ./run_campaign.sh [RUN_NAME]
set -euo pipefail

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
RUN_NAME="${1:-$(date +%Y%m%d-%H%M%S)}"
"$WORKSPACE/catkin_ws_setup.sh"

export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
set +u  # Debian's ROS profile scripts read unset variables
# shellcheck disable=SC1091
source "$WORKSPACE/devel/setup.bash"
set -u

RUN_DIR="$WORKSPACE/results/$RUN_NAME"
mkdir -p "$RUN_DIR"
URDF="$WORKSPACE/src/pruning_description/urdf/ur5e_pruning.urdf"
REPORT="$RUN_DIR/description_check.txt"
{
  echo "# Robot description check ($(date -u +%FT%TZ))"
  check_urdf "$URDF"
  generated="$(mktemp)"
  # Debian 12 packages no rosrun: call the devel-space wrapper directly.
  "$WORKSPACE/devel/lib/pruning_description/generate_urdf" --output "$generated"
  if cmp -s "$generated" "$URDF"; then
    echo "urdf/ur5e_pruning.urdf is the generator's output for config/*.yaml"
  else
    echo "urdf/ur5e_pruning.urdf differs from the generator's output: regenerate it"
    exit 1
  fi
  rm -f "$generated"
} | tee "$REPORT"
echo "run_campaign.sh: report written to $REPORT"
echo "run_campaign.sh: the 40-trial evaluation campaign is not implemented yet (issue #6)"
