#!/usr/bin/env bash
# Installs every Debian package the pruning stack needs (debian_packages.txt), the few PyPI
# packages Debian lacks into .venv (pypi_packages.txt), and builds the catkin workspace
# (Release, Debian's /usr/bin/python3). Idempotent: when everything is installed it only
# runs an incremental build. Works from any directory. --with-slurm also installs a
# single-node-capable Slurm (slurm_packages.txt: slurmctld, slurmd, munge) for the job-array
# campaigns of slurm/ (docs/cluster.md); nothing else needs it.
#
#   ./catkin_ws_setup.sh [--no-build] [--jobs N] [--with-slurm]
set -euo pipefail

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PACKAGE_LIST="${PRUNING_DEBIAN_PACKAGES:-$WORKSPACE/debian_packages.txt}"  # overridable for the tests
PYPI_LIST="$WORKSPACE/pypi_packages.txt"
SLURM_PACKAGE_LIST="${PRUNING_SLURM_PACKAGES:-$WORKSPACE/slurm_packages.txt}"  # overridable for the tests
VENV="$WORKSPACE/.venv"
OS_RELEASE_FILE="${PRUNING_OS_RELEASE_FILE:-/etc/os-release}"  # overridable for the tests
CATKIN_MAKE="${PRUNING_CATKIN_MAKE:-catkin_make}"  # overridable for the tests
BUILD=1
JOBS="$(nproc)"
WITH_SLURM=0

die() { echo "catkin_ws_setup.sh: error: $*" >&2; exit 1; }
log() { echo "catkin_ws_setup.sh: $*"; }

while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) BUILD=0 ;;
    --jobs) [ $# -ge 2 ] || die "--jobs needs a number"; JOBS="$2"; shift ;;
    --with-slurm) WITH_SLURM=1 ;;
    -h|--help) sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (try --help)" ;;
  esac
  shift
done

# ROS 1 is packaged by Debian 12 under /usr; a pyenv or venv python3 first on PATH has no rospy.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

[ -r "$OS_RELEASE_FILE" ] || die "cannot read $OS_RELEASE_FILE: this stack needs Debian 12 (bookworm)"
os_id="$(. "$OS_RELEASE_FILE" && echo "${ID:-}")"
os_version="$(. "$OS_RELEASE_FILE" && echo "${VERSION_ID:-}")"
if [ "$os_id" != "debian" ] || [ "$os_version" != "12" ]; then
  die "this stack needs Debian 12 (bookworm), whose own packages provide ROS 1; found '${os_id:-unknown} ${os_version:-unknown}'"
fi

package_lists=("$PACKAGE_LIST")
[ "$WITH_SLURM" -eq 0 ] || package_lists+=("$SLURM_PACKAGE_LIST")
mapfile -t packages < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "${package_lists[@]}" | grep -v '^$')
missing=()
for package in "${packages[@]}"; do
  if [ "$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null)" != "install ok installed" ]; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    as_root=()
  elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    as_root=(sudo)
  else
    die "${#missing[@]} Debian packages are missing (${missing[*]}); run as root or with sudo to install them"
  fi
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update -q
  "${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  log "all ${#packages[@]} Debian packages are installed"
fi

# PyPI packages Debian lacks (benchmark peers) go into .venv, which sees Debian's packages.
mapfile -t pypi_packages < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$PYPI_LIST" | grep -v '^$' || true)
if [ ${#pypi_packages[@]} -gt 0 ]; then
  wanted="$(sha256sum "$PYPI_LIST" | cut -d' ' -f1)"
  if [ "$(cat "$VENV/.pypi_packages.sha256" 2>/dev/null)" != "$wanted" ]; then
    log "installing ${#pypi_packages[@]} PyPI packages into $VENV: ${pypi_packages[*]}"
    [ -x "$VENV/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$VENV"
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check "${pypi_packages[@]}"
    echo "$wanted" > "$VENV/.pypi_packages.sha256"
  else
    log "all ${#pypi_packages[@]} PyPI packages are installed in $VENV"
  fi
fi

[ "$BUILD" -eq 1 ] || exit 0

cd "$WORKSPACE"
# One build of this workspace at a time: two campaigns started together (on two master ports)
# would otherwise run catkin_make in the same build folder at once and break each other's build.
# The lock is released when this script exits.
exec 9>"$WORKSPACE/.catkin_ws_setup.lock"
if ! flock -n 9; then
  log "waiting for another build of this workspace to finish"
  flock 9
fi
log "building the workspace (Release, -j$JOBS)"
"$CATKIN_MAKE" -j"$JOBS" \
  -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCATKIN_ENABLE_TESTING=ON
log "done; use the workspace with: source $WORKSPACE/devel/setup.bash"
