#!/usr/bin/env bash
# One shard of a campaign: one task of the Slurm job array that slurm/submit_campaign.sh
# submits (docs/cluster.md). Task i of n runs `run_campaign.sh RUN_NAME ARGS shard:=i/n`,
# which writes results/RUN_NAME/shard_i_of_n/ in the (shared) workspace.
#
#   sbatch --array=0-(n-1) slurm/campaign_shard.sbatch WORKSPACE RUN_NAME [roslaunch args]
#SBATCH --job-name=pruning-campaign
set -euo pipefail

[ $# -ge 2 ] || { echo "campaign_shard.sbatch: usage: sbatch --array=0-N $0 WORKSPACE RUN_NAME [roslaunch args]" >&2; exit 2; }
WORKSPACE="$1"
RUN_NAME="$2"
shift 2
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ] || [ -z "${SLURM_ARRAY_TASK_COUNT:-}" ]; then
  echo "campaign_shard.sbatch: error: not a task of a job array (submit it with sbatch --array=0-N)" >&2
  exit 2
fi
# Shard i's master listens on BASE+1+i (run_campaign.sh). Each array job takes its own block of
# 100 ports, so that shards of two campaigns that land on one node do not meet; two jobs whose
# ids agree modulo 400 on one node do, and then the later shard refuses to start (exit 2,
# run_campaign.sh names the port) instead of sharing the other's master.
BASE_PORT=$((20000 + (SLURM_ARRAY_JOB_ID % 400) * 100))
export ROS_MASTER_URI="http://localhost:$BASE_PORT"
echo "campaign_shard.sbatch: job $SLURM_ARRAY_JOB_ID task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT on $(hostname -s)"
exec "$WORKSPACE/run_campaign.sh" "$RUN_NAME" "$@" "shard:=$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
