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
