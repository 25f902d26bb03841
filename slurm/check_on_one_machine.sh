#!/usr/bin/env bash
# Tries the job-array campaign for real on this machine (docs/cluster.md): starts a one-machine
# Slurm (slurm/local_cluster.sh), runs a TRIALS-trial campaign in one go (run_campaign.sh),
# then the same trials as SHARDS shards through Slurm (slurm/submit_campaign.sh --wait), and
# compares the merged trials.csv with the one-go one (byte for byte) and the wall-clock times.
#
#   slurm/check_on_one_machine.sh [TRIALS (4)] [SHARDS (2)]
#
# Needs root and ./catkin_ws_setup.sh --with-slurm. Writes results/slurm_check_one_go/ and
# results/slurm_check_sharded/ (emptied first, so neither resumes an earlier check). Exit
# status 0 when the files are identical. CPUs per shard: this machine's CPUs / SHARDS.
set -euo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

WORKSPACE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TRIALS="${1:-4}"
SHARDS="${2:-2}"
[[ "$TRIALS" =~ ^[1-9][0-9]*$ ]] && [[ "$SHARDS" =~ ^[1-9][0-9]?$ ]] || {
  echo "usage: $0 [TRIALS] [SHARDS]" >&2; exit 2; }
CPUS=$(( $(nproc) / SHARDS > 0 ? $(nproc) / SHARDS : 1 ))
CLUSTER_DIR="$(mktemp -d /tmp/pruning-slurm.XXXXXX)"
trap '"$WORKSPACE/slurm/local_cluster.sh" stop "$CLUSTER_DIR" >/dev/null; rm -rf "$CLUSTER_DIR"' EXIT
"$WORKSPACE/slurm/local_cluster.sh" start "$CLUSTER_DIR"
export SLURM_CONF="$CLUSTER_DIR/slurm.conf"
"$WORKSPACE/catkin_ws_setup.sh" >/dev/null  # not inside the timed runs
rm -rf "$WORKSPACE/results/slurm_check_one_go" "$WORKSPACE/results/slurm_check_sharded"

started=$(date +%s)
ROS_MASTER_URI=http://localhost:11611 "$WORKSPACE/run_campaign.sh" slurm_check_one_go \
  "trials:=$TRIALS" > "$CLUSTER_DIR/one_go.log" 2>&1 || { tail -n 20 "$CLUSTER_DIR/one_go.log"; exit 1; }
one_go=$(( $(date +%s) - started ))
echo "check_on_one_machine.sh: $TRIALS trials in one go: $one_go s"

started=$(date +%s)
"$WORKSPACE/slurm/submit_campaign.sh" --cpus "$CPUS" --wait slurm_check_sharded "$SHARDS" "trials:=$TRIALS"
sharded=$(( $(date +%s) - started ))
echo "check_on_one_machine.sh: the same $TRIALS trials as $SHARDS shards through Slurm ($CPUS CPUs each), merged: $sharded s"

one_go_csv="$WORKSPACE/results/slurm_check_one_go/report/trials.csv"
sharded_csv="$WORKSPACE/results/slurm_check_sharded/report/trials.csv"
cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//') ($(nproc) CPUs)"
if cmp -s "$one_go_csv" "$sharded_csv"; then
  echo "check_on_one_machine.sh: merged trials.csv identical to the one-go run's; $sharded s sharded against $one_go s in one go on $cpu"
  exit 0
fi
echo "check_on_one_machine.sh: error: the merged trials.csv differs from the one-go run's:" >&2
diff "$one_go_csv" "$sharded_csv" >&2 || true
exit 1
