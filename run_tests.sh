#!/usr/bin/env bash
# Runs every test of the workspace: gtest and rostest of each package (catkin_make run_tests),
# the ROS-free Python unit tests (pytest, src/*/test/test_*.py and tests/test_*.py) and the
# top-level rostest integration tests (tests/*.test). Installs and builds first
# (catkin_ws_setup.sh). The last line is "N passed, N failed"; the exit code is non-zero
# on any failure or when no test ran.
#
#   ./run_tests.sh [-k PATTERN]     (-k: only pytest tests whose name matches, no rostest)
set -uo pipefail

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PYTEST_FILTER=()
if [ "${1:-}" = "-k" ] && [ $# -ge 2 ]; then PYTEST_FILTER=(-k "$2"); fi

# Inside the namespace (below) the setup has run already.
[ -n "${PRUNING_TESTS_IN_NAMESPACE:-}" ] || "$WORKSPACE/catkin_ws_setup.sh" ||
  { echo "setup failed"; echo "0 passed, 1 failed"; exit 1; }

# shellcheck disable=SC1091
source "$WORKSPACE/workspace_env.bash"
# The tests (their masters, nodes and campaigns) run in a network namespace with only loopback:
# nothing they start answers from the network (docs/network.md). The setup above needed it.
if [ -z "${PRUNING_TESTS_IN_NAMESPACE:-}" ] && [ ${#LOOPBACK_ONLY[@]} -gt 0 ]; then
  require_loopback_only run_tests.sh
  export PRUNING_TESTS_IN_NAMESPACE=1
  exec "${LOOPBACK_ONLY[@]}" "$WORKSPACE/run_tests.sh" "$@"
fi
# tests/ is a package for rospack only (rostest resolves a .test file's package).
export ROS_PACKAGE_PATH="$WORKSPACE/tests:$ROS_PACKAGE_PATH"
export PYTHONDONTWRITEBYTECODE=1

RESULTS="$WORKSPACE/build/test_results"
rm -rf "$RESULTS"
mkdir -p "$RESULTS/pytest" "$RESULTS/integration"
cd "$WORKSPACE"

record_failure() {  # name message: a JUnit file with one failed test case
  printf '<testsuite name="%s" tests="1" failures="1"><testcase classname="run_tests" name="%s"><failure message="%s"/></testcase></testsuite>\n' \
    "$1" "$1" "$2" > "$RESULTS/failure-$1.xml"
}

phase_started=$SECONDS
phase_took() {  # phase_took NAME: how long the phase took (the CI's time budget is watched)
  echo "=== $1 took $((SECONDS - phase_started)) s"
  phase_started=$SECONDS
}

if [ ${#PYTEST_FILTER[@]} -eq 0 ]; then
  echo "=== gtest and package rostests (catkin_make run_tests)"
  catkin_make run_tests -j"$(nproc)" 2>&1 | grep -vE '^\[ *[0-9]+%\]|^Scanning|^Consolidate'
  # A test that does not build must count as failed, not vanish from the count.
  [ "${PIPESTATUS[0]}" -eq 0 ] || record_failure "catkin_make_run_tests" "building or running the package tests failed (see above)"
  phase_took "gtest and package rostests"
fi

echo "=== Python unit tests (pytest)"
mapfile -t pytest_files < <(ls src/*/test/test_*.py tests/test_*.py 2>/dev/null)
if [ ${#pytest_files[@]} -gt 0 ]; then
  /usr/bin/python3 -m pytest -q -p no:cacheprovider --import-mode=importlib --durations=12 \
    --junitxml="$RESULTS/pytest/pytest.xml" "${PYTEST_FILTER[@]}" "${pytest_files[@]}"
  status=$?
  # Exit 5 is "nothing collected" (a -k filter); 0/1 are counted from the XML.
  [ $status -le 1 ] || [ $status -eq 5 ] || record_failure "pytest" "pytest stopped with exit status $status"
  phase_took "Python tests"
fi

if [ ${#PYTEST_FILTER[@]} -eq 0 ]; then
  echo "=== integration tests (tests/*.test under rostest)"
  for launch in tests/*.test; do
    [ -e "$launch" ] || continue
    name="$(basename "$launch" .test)"
    rostest --results-filename="$name.xml" --results-base-dir="$RESULTS/integration" "$launch" \
      || [ -s "$RESULTS/integration/$name.xml" ] || record_failure "$name" "rostest $launch failed without a result file"
    phase_took "rostest $launch"
  done
fi

exec /usr/bin/python3 "$WORKSPACE/tests/summarize_results.py" "$RESULTS"
