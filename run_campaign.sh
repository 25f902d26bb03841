#!/usr/bin/env bash
# The main job: installs and builds (catkin_ws_setup.sh), then runs the headless evaluation
# campaign (launch/campaign.launch) and writes bags, per-trial results and the report under
# results/<run>/. Started again with the same run name, a campaign resumes where it stopped.
#
#   ./run_campaign.sh [RUN_NAME] [roslaunch args, e.g. trials:=5 control_law:=paper]
#
# With shard:=i/n it runs shard i of n (every n-th trial from trial i) in results/<run>/shard_i_of_n/
# on master port BASE+1+i (BASE: ROS_MASTER_URI's, 11311 by default), so that the n shards of a
# campaign run side by side; `analyze_bags results/<run>` then writes the report of them all
# (docs/evaluation.md, "Shards").
#
# One campaign per ROS master port (ROS_MASTER_URI, default http://localhost:11311): when a
# master already answers there, or processes of an earlier run on that port are alive, it
# refuses (exit status 2) and says what runs; a campaign must not share the master and nodes
# of another. Its own master and nodes die with it: Ctrl-C or a kill of this script shuts
# roslaunch down in order (SIGINT, the trial manager sees it), then kills what is left after
# CAMPAIGN_STOP_TIMEOUT seconds (default 30).
set -euo pipefail

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
RUN_NAME="campaign-$(date +%Y%m%d-%H%M%S)"
if [ $# -gt 0 ] && [[ "$1" != *":="* ]]; then RUN_NAME="$1"; shift; fi
STOP_TIMEOUT="${CAMPAIGN_STOP_TIMEOUT:-30}"

export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
uri_port() {  # uri_port VAR URI: VAR := the port of a ROS master URI (11311 when it names none)
  local hostport="${2#*://}"
  hostport="${hostport%%/*}"
  if [[ "$hostport" == *:* ]]; then printf -v "$1" '%s' "${hostport##*:}"; else printf -v "$1" '11311'; fi
}
MASTER_PORT=""
uri_port MASTER_PORT "$ROS_MASTER_URI"
MASTER_HOST="${ROS_MASTER_URI#*://}"
MASTER_HOST="${MASTER_HOST%%/*}"
MASTER_HOST="${MASTER_HOST%:*}"
if ! [[ "$MASTER_PORT" =~ ^[0-9]+$ ]] || [ -z "$MASTER_HOST" ]; then
  echo "run_campaign.sh: error: cannot tell the host and port of ROS_MASTER_URI=$ROS_MASTER_URI" >&2
  exit 2
fi
SHARD=""
for arg in "$@"; do
  case "$arg" in shard:=*) SHARD="${arg#shard:=}" ;; esac
done
RUN_SUBDIR=""
if [ -n "$SHARD" ]; then
  if ! [[ "$SHARD" =~ ^([0-9]+)/([0-9]+)$ ]] || [ "${BASH_REMATCH[1]}" -ge "${BASH_REMATCH[2]}" ]; then
    echo "run_campaign.sh: error: shard:=$SHARD: must be i/n with 0 <= i < n (shard i of n)" >&2
    exit 2
  fi
  # Each shard its own master (BASE+1+i) and folder: shards of one campaign never share either.
  MASTER_PORT=$((MASTER_PORT + 1 + BASH_REMATCH[1]))
  ROS_MASTER_URI="http://$MASTER_HOST:$MASTER_PORT"
  RUN_SUBDIR="/shard_${BASH_REMATCH[1]}_of_${BASH_REMATCH[2]}"
fi

# The processes of a campaign on this master port, one "PID STARTTIME SESSION COMMAND ARGS"
# line each: those whose environment's ROS_MASTER_URI names the port and that are the
# workspace's programs (devel/, src/), ROS's (rosmaster, roslaunch, roscore, rosout) or nodes
# roslaunch started (__name:=), and any rosmaster/roslaunch/roscore given this port (-p).
# Not this shell nor its ancestors (a test that runs the campaign shares its environment).
campaign_processes() {
  local - dir pid stat port name program skip=" " next=$$ is_tool is_node is_ours has_port entry i line
  local -a argv envv fields
  set +e
  while [ -n "$next" ] && [ "$next" -gt 1 ] 2>/dev/null; do
    skip+="$next "
    read -r stat 2>/dev/null < "/proc/$next/stat" || break
    read -ra fields <<< "${stat##*) }"
    next="${fields[1]}"
  done
  skip+="$BASHPID "
  for dir in /proc/[0-9]*; do
    pid="${dir#/proc/}"
    [[ "$skip" == *" $pid "* ]] && continue
    mapfile -d '' -t argv 2>/dev/null < "$dir/cmdline" || continue
    [ ${#argv[@]} -gt 0 ] || continue
    program="${argv[0]}"
    if [[ "${program##*/}" == python* ]]; then  # a script: the interpreter's first non-option
      for ((i = 1; i < ${#argv[@]}; i++)); do
        case "${argv[$i]}" in -c|-m) break ;; -*) ;; *) program="${argv[$i]}"; break ;; esac
      done
    fi
    name="${program##*/}"
    is_tool=""; is_node=""; is_ours=""; has_port=""; port=""
    case "$program" in "$WORKSPACE"/devel*/*|"$WORKSPACE"/src/*) is_ours=1 ;; esac
    case "$name" in rosmaster|roslaunch|roscore|rosout) is_tool=1 ;; esac
    for ((i = 1; i < ${#argv[@]}; i++)); do
      case "${argv[$i]}" in
        __name:=*) is_node=1 ;;
        -p|--port) [ "${argv[$((i + 1))]:-}" = "$MASTER_PORT" ] && has_port=1 ;;
        --port="$MASTER_PORT") has_port=1 ;;
        # roslaunch asked about a launch file (a lint or a test does that): it starts nothing
        --dump-params|--nodes|--files|--args|--find-node|--ros-args) [ "$name" = roslaunch ] && continue 2 ;;
      esac
    done
    if ! { [ -n "$is_tool" ] && [ -n "$has_port" ]; }; then
      [ -n "$is_tool$is_node$is_ours" ] || continue
      mapfile -d '' -t envv 2>/dev/null < "$dir/environ" || continue
      for entry in "${envv[@]}"; do
        if [[ "$entry" == ROS_MASTER_URI=* ]]; then uri_port port "${entry#ROS_MASTER_URI=}"; break; fi
      done
      [ "$port" = "$MASTER_PORT" ] || continue
    fi
    read -r stat 2>/dev/null < "$dir/stat" || continue
    read -ra fields <<< "${stat##*) }"
    line="$pid ${fields[19]} ${fields[3]} $name ${argv[*]:1:6}"
    echo "${line//$'\n'/ }"
  done
}

still_running() {  # still_running "PID STARTTIME ...": the same process (not a reused PID) is alive
  local pid start rest stat
  local -a fields
  read -r pid start rest <<< "$1"
  read -r stat 2>/dev/null < "/proc/$pid/stat" || return 1
  read -ra fields <<< "${stat##*) }"
  [ "${fields[19]}" = "$start" ] && [ "${fields[0]}" != Z ]
}

refuse_if_port_in_use() {
  local listening="" listener="" processes pids pid rest
  # A TCP connect, bounded in time (a host that does not answer).
  # shellcheck disable=SC2016  # $1 and $2 are the inner shell's
  if timeout 3 bash -c 'exec 3<>"/dev/tcp/$1/$2"' _ "$MASTER_HOST" "$MASTER_PORT" 2>/dev/null; then
    listening=1
    if command -v ss >/dev/null 2>&1; then
      listener="$(ss -Hltnp "sport = :$MASTER_PORT" 2>/dev/null | grep -o 'pid=[0-9]*' | sort -u | tr '\n' ' ' || true)"
    fi
  fi
  processes="$(campaign_processes)"
  [ -z "$listening" ] && [ -z "$processes" ] && return 0
  pids="$(echo "$processes" | awk 'NF {print $1}' | tr '\n' ' ')${listener//pid=/}"
  pids="$(echo "$pids" | tr ' ' '\n' | awk 'NF && !seen[$0]++' | tr '\n' ' ')"
  {
    echo "run_campaign.sh: error: ROS master port $MASTER_PORT (ROS_MASTER_URI=$ROS_MASTER_URI) is in use;"
    echo "  a campaign started now would run with the master and nodes that are there."
    if [ -n "$listening" ]; then
      echo "  A server (a ROS master?) answers on $MASTER_HOST:$MASTER_PORT${listener:+ (${listener% })}."
    fi
    if [ -n "$processes" ]; then
      echo "  Processes of an earlier run on port $MASTER_PORT (PID, command):"
      while read -r pid _ _ rest; do
        echo "    $pid  $rest"
      done <<< "$processes"
    fi
    if [ -n "${pids// /}" ]; then
      echo "  Stop them first:  kill ${pids% }   (and kill -9 what is still there after 20 s)"
    fi
    echo "  or run this campaign on another port:  ROS_MASTER_URI=http://localhost:$((MASTER_PORT + 1)) $0 ..."
  } >&2
  exit 2
}

# Before the setup, so that a refusal costs no build; again before the launch (the build may
# take minutes).
refuse_if_port_in_use
"$WORKSPACE/catkin_ws_setup.sh"

# shellcheck disable=SC1091
source "$WORKSPACE/workspace_env.bash"

RUN_DIR="$WORKSPACE/results/$RUN_NAME$RUN_SUBDIR"
refuse_if_port_in_use
require_loopback_only run_campaign.sh
mkdir -p "$RUN_DIR"
echo "run_campaign.sh: campaign $RUN_NAME -> $RUN_DIR (ROS master port $MASTER_PORT)"
started=$(date +%s)

launch_alive() {  # roslaunch runs (started, not a zombie)
  local stat
  [ -n "${LAUNCH_PID:-}" ] && [ -z "${LAUNCH_REAPED:-}" ] || return 1
  read -r stat 2>/dev/null < "/proc/$LAUNCH_PID/stat" || return 1
  [[ "${stat##*) }" != Z* ]]
}

# The run's processes, as campaign_processes prints them: roslaunch and its descendants
# (while roslaunch lives), and the session leaders among the processes on this port
# (roslaunch starts every node in a session of its own; those of a roslaunch that was killed
# are nobody's children any more; a program started by hand on this port is not touched).
run_processes() {
  local - line pid ppid found="" sid
  local -a fields frontier
  declare -A children=()
  set +e
  if launch_alive; then
    for line in /proc/[0-9]*/stat; do
      read -r line 2>/dev/null < "$line" || continue
      pid="${line%% *}"
      read -ra fields <<< "${line##*) }"
      ppid="${fields[1]}"
      children[$ppid]+="$pid "
    done
    frontier=("$LAUNCH_PID")
    while [ ${#frontier[@]} -gt 0 ]; do
      found+="${frontier[*]} "
      read -ra frontier <<< "$(for pid in "${frontier[@]}"; do echo -n "${children[$pid]:-}"; done)"
    done
    for pid in $found; do
      read -r line 2>/dev/null < "/proc/$pid/stat" || continue
      read -ra fields <<< "${line##*) }"
      echo "$pid ${fields[19]} ${fields[3]} descendant"
    done
  fi
  while read -r line; do
    read -r pid _ sid _ <<< "$line"
    [ -n "$pid" ] && [ "$pid" = "$sid" ] && [[ " $found " != *" $pid "* ]] && echo "$line"
  done < <(campaign_processes)
}

# Stops the run: SIGINT to roslaunch's process group (roslaunch stops its nodes in order) or,
# when roslaunch is gone, to its orphaned nodes; after STOP_TIMEOUT s (or a second Ctrl-C)
# SIGKILL to whatever of the run is left. Idempotent.
LAUNCH_PID=""
LAUNCH_REAPED=""
TEE_PID=""
LOG_PIPE_DIR=""
STOPPED=""
HURRY=""
stop_campaign() {
  local - line deadline alive=""
  local -a processes
  set +e
  [ -z "$STOPPED" ] || return 0
  STOPPED=1
  trap 'HURRY=1' INT TERM HUP
  mapfile -t processes < <(run_processes)
  if launch_alive; then
    kill -INT -- "-$LAUNCH_PID" 2>/dev/null
  else
    for line in "${processes[@]}"; do still_running "$line" && kill -INT "${line%% *}" 2>/dev/null; done
  fi
  deadline=$((SECONDS + STOP_TIMEOUT))
  while [ -z "$HURRY" ] && [ "$SECONDS" -lt "$deadline" ]; do
    alive=""
    for line in "${processes[@]}"; do still_running "$line" && { alive=1; break; }; done
    [ -n "$alive" ] || break
    sleep 0.2
  done
  if [ -n "$alive" ]; then
    echo "run_campaign.sh: the campaign's processes did not stop within $STOP_TIMEOUT s: killing them" >&2
  fi
  # roslaunch's group, while its PID is not reaped (so not reused)
  [ -n "$LAUNCH_PID" ] && [ -z "$LAUNCH_REAPED" ] && kill -KILL -- "-$LAUNCH_PID" 2>/dev/null
  for line in "${processes[@]}"; do still_running "$line" && kill -KILL "${line%% *}" 2>/dev/null; done
  # and any started since (a node respawned during the shutdown)
  while read -r line; do
    [ -n "$line" ] && kill -KILL "${line%% *}" 2>/dev/null
  done < <(run_processes)
  if [ -n "$LAUNCH_PID" ] && [ -z "$LAUNCH_REAPED" ]; then
    wait "$LAUNCH_PID" 2>/dev/null
    LAUNCH_REAPED=1
  fi
  if [ -n "$TEE_PID" ]; then  # the log's last lines
    deadline=$((SECONDS + 5))
    while kill -0 "$TEE_PID" 2>/dev/null && [ "$SECONDS" -lt "$deadline" ]; do sleep 0.1; done
    kill "$TEE_PID" 2>/dev/null
    wait "$TEE_PID" 2>/dev/null
  fi
  [ -z "$LOG_PIPE_DIR" ] || rm -rf "$LOG_PIPE_DIR"
  trap - INT TERM HUP
  return 0
}
on_signal() {  # on_signal EXIT_STATUS
  stop_campaign
  trap - EXIT
  exit "$1"
}
trap 'on_signal 130' INT
trap 'on_signal 143' TERM
trap 'on_signal 129' HUP
trap 'stop_campaign' EXIT

# roslaunch in a session of its own (setsid): a Ctrl-C at the terminal reaches it through
# stop_campaign, which waits for its orderly shutdown. It starts the master on this port (-p)
# and every node in a session of its own as well, hence the port-wide clean-up above. All of
# them run in a network namespace with only loopback (LOOPBACK_ONLY, workspace_env.bash): no
# node answers from the network (docs/network.md).
LOG_PIPE_DIR="$(mktemp -d)"
mkfifo "$LOG_PIPE_DIR/log"
tee "$RUN_DIR/campaign.log" < "$LOG_PIPE_DIR/log" &
TEE_PID=$!
setsid "${LOOPBACK_ONLY[@]}" roslaunch -p "$MASTER_PORT" "$WORKSPACE/launch/campaign.launch" run_dir:="$RUN_DIR" "$@" \
  > "$LOG_PIPE_DIR/log" 2>&1 &
LAUNCH_PID=$!
launch_status=0
wait "$LAUNCH_PID" || launch_status=$?
LAUNCH_REAPED=1
stop_campaign  # normally nothing is left; it waits for the log's last lines
[ "$launch_status" -eq 0 ] || exit "$launch_status"
echo "run_campaign.sh: campaign took $(( $(date +%s) - started )) s wall clock"
if [ -f "$RUN_DIR/selection.csv" ]; then  # selection_only:=true: the targets, no run
  cat "$RUN_DIR/selection.csv"
  echo "run_campaign.sh: the worlds and targets of the campaign in $RUN_DIR/selection.csv"
  exit 0
fi
REPORT="$RUN_DIR/report/report.md"
[ -f "$REPORT" ] || REPORT="$RUN_DIR/report/trees.md"  # cuts_per_tree:=N (several cuts per tree)
if [ ! -f "$REPORT" ]; then
  echo "run_campaign.sh: no report was written (see $RUN_DIR/campaign.log)" >&2
  exit 1
fi
cat "$REPORT"
echo "run_campaign.sh: report in $RUN_DIR/report/ ($(cd "$RUN_DIR/report" && ls | tr '\n' ' '))"
if [ -n "$SHARD" ]; then
  echo "run_campaign.sh: shard $SHARD done; once every shard is, the report of them all:"
  echo "  source devel/setup.bash && devel/lib/pruning_eval/analyze_bags results/$RUN_NAME"
fi
