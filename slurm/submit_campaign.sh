#!/usr/bin/env bash
# A campaign as a Slurm job array: one task per shard (slurm/campaign_shard.sbatch, which runs
# run_campaign.sh ... shard:=i/n) and a merge job that starts when the array has ended
# (slurm/merge_campaign.sbatch: analyze_bags over the shard folders, the report of all
# trials). The workspace must be on a file system the nodes share, built and with its
# packages installed on every node (docs/cluster.md).
#
#   slurm/submit_campaign.sh [--cpus N] [--wait] RUN_NAME SHARDS [roslaunch args]
#
# --cpus: CPUs per shard (default 2: the simulator, tracker and servo of one campaign keep about
# two cores busy). --wait: return when the merge job has ended, with its exit status. Other
# sbatch options through sbatch's own variables (SBATCH_PARTITION, SBATCH_ACCOUNT, ...).
# Submitted again with the same RUN_NAME and SHARDS, each shard resumes where it stopped.
set -euo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
die() { echo "submit_campaign.sh: error: $*" >&2; exit 2; }
CPUS=2
WAIT=""
while [ $# -gt 0 ]; do
  case "$1" in
    --cpus) [ $# -ge 2 ] && [[ "$2" =~ ^[1-9][0-9]*$ ]] || die "--cpus needs a positive number"; CPUS="$2"; shift 2 ;;
    --wait) WAIT=1; shift ;;
    -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option '$1' (try --help)" ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || die "usage: $0 [--cpus N] [--wait] RUN_NAME SHARDS [roslaunch args]"
RUN_NAME="$1"
SHARDS="$2"
shift 2
[[ "$RUN_NAME" =~ ^[A-Za-z0-9._-]+$ ]] || die "RUN_NAME '$RUN_NAME': letters, digits, '.', '_' and '-' only (a folder under results/)"
# campaign_shard.sbatch gives each array job 100 master ports: at most 99 shards.
[[ "$SHARDS" =~ ^[1-9][0-9]?$ ]] || die "SHARDS '$SHARDS': a number from 1 to 99"
for arg in "$@"; do
  case "$arg" in
    shard:=*) die "$arg: the job array chooses each task's shard" ;;
    *:=*) ;;
    *) die "'$arg' is not a roslaunch argument (name:=value)" ;;
  esac
done
command -v sbatch >/dev/null || die "sbatch is missing: this is not a Slurm submit host (./catkin_ws_setup.sh --with-slurm installs the client)"

# Built once here, so that the shards' own setup runs are incremental no-ops.
"$WORKSPACE/catkin_ws_setup.sh" >/dev/null
RUN_DIR="$WORKSPACE/results/$RUN_NAME"
mkdir -p "$RUN_DIR"
array_job="$(sbatch --parsable --array="0-$((SHARDS - 1))" --cpus-per-task="$CPUS" \
  --job-name="pruning-$RUN_NAME" --output="$RUN_DIR/slurm-%A_%a.log" \
  "$WORKSPACE/slurm/campaign_shard.sbatch" "$WORKSPACE" "$RUN_NAME" "$@")"
array_job="${array_job%%;*}"  # "ID;cluster" on a federation
echo "submit_campaign.sh: campaign $RUN_NAME: job array $array_job ($SHARDS shards, $CPUS CPUs each), logs $RUN_DIR/slurm-${array_job}_*.log"
merge=(sbatch --parsable --dependency="afterany:$array_job" --cpus-per-task=1
       --job-name="pruning-$RUN_NAME-merge" --output="$RUN_DIR/slurm-merge-%j.log")
if [ -z "$WAIT" ]; then
  merge_job="$("${merge[@]}" "$WORKSPACE/slurm/merge_campaign.sbatch" "$WORKSPACE" "$RUN_NAME" "$SHARDS")"
  echo "submit_campaign.sh: merge job ${merge_job%%;*} runs when the array has ended; the report: $RUN_DIR/report/report.md"
  echo "  watch with: squeue -j $array_job,${merge_job%%;*}"
  exit 0
fi
merge_job="$("${merge[@]}" "$WORKSPACE/slurm/merge_campaign.sbatch" "$WORKSPACE" "$RUN_NAME" "$SHARDS")"
merge_job="${merge_job%%;*}"
echo "submit_campaign.sh: waiting for merge job $merge_job (the report: $RUN_DIR/report/report.md)"
# Polled each second (sbatch --wait's own polling backs off to tens of seconds). A finished job
# stays known to the controller for MinJobAge (300 s by default); a controller that does not
# answer for 60 s in a row ends the wait.
unanswered=0
while true; do
  job="$(scontrol -o show job "$merge_job" 2>/dev/null || true)"
  state="$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<< "$job")"
  case "$state" in
    PENDING|CONFIGURING|RUNNING|COMPLETING|SUSPENDED|REQUEUED|RESIZING) unanswered=0 ;;
    "") unanswered=$((unanswered + 1)); [ "$unanswered" -lt 60 ] || break ;;
    *) break ;;
  esac
  sleep 1
done
code="$(sed -n 's/.* ExitCode=\([0-9]*\):.*/\1/p' <<< "$job")"
echo "submit_campaign.sh: merge job $merge_job ended ${state:-in an unknown state}, exit status ${code:-unknown}; its log's end:"
tail -n 4 "$RUN_DIR/slurm-merge-$merge_job.log" 2>/dev/null || true
[ "$state" = COMPLETED ] && [ "${code:-1}" -eq 0 ]
