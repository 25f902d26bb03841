#!/usr/bin/env bash
# The report of all shards of a campaign, once the job array has ended (slurm/submit_campaign.sh
# submits it with --dependency=afterany on the array; docs/cluster.md). It writes the report of
# the bags there are, and fails (exit 1, naming them) when a shard did not finish: that
# shard's task failed or was cancelled; resubmitting the same campaign resumes it.
#
#   sbatch slurm/merge_campaign.sbatch WORKSPACE RUN_NAME SHARDS
#SBATCH --job-name=pruning-merge
set -euo pipefail

[ $# -eq 3 ] || { echo "merge_campaign.sbatch: usage: sbatch $0 WORKSPACE RUN_NAME SHARDS" >&2; exit 2; }
WORKSPACE="$1"
RUN_DIR="$WORKSPACE/results/$2"
SHARDS="$3"
unfinished=()
for ((i = 0; i < SHARDS; i++)); do
  # run_campaign.sh prints the shard's report once its last trial is done.
  [ -f "$RUN_DIR/shard_${i}_of_${SHARDS}/report/report.md" ] || unfinished+=("shard_${i}_of_${SHARDS}")
done
# shellcheck disable=SC1091
source "$WORKSPACE/workspace_env.bash"
"$WORKSPACE/devel/lib/pruning_eval/analyze_bags" "$RUN_DIR" --no-progress
cat "$RUN_DIR/report/report.md"
if [ ${#unfinished[@]} -gt 0 ]; then
  echo "merge_campaign.sbatch: error: ${#unfinished[@]} of $SHARDS shards did not finish (${unfinished[*]}):" >&2
  echo "  the report above lacks their remaining trials; see $RUN_DIR/slurm-*.log" >&2
  exit 1
fi
echo "merge_campaign.sbatch: report of all $SHARDS shards in $RUN_DIR/report/"
