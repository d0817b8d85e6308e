#!/bin/bash
# One shard of an armsim sweep as a Slurm array task, or (with `merge`) the merge.
#
#   armsim sweep plan SPEC --shards K --out DIR       # on a login node, DIR on a shared file system
#   deploy/slurm/submit.sh DIR [--wait]               # the array over K shards, then the merge
#
# or by hand:
#   sbatch --array=0-$((K-1)) deploy/slurm/sweep.sbatch DIR
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes deploy/slurm/sweep.sbatch DIR merge
#
# Each array task reads its shard from SLURM_ARRAY_TASK_ID. A task that is rerun (requeued, or the
# whole array resubmitted) skips the points its shard already wrote, so reruns are idempotent.
# ARMSIM names the binary (default: armsim on PATH); ARMSIM_CACHE (optional) a shared network cache.
#SBATCH --job-name=armsim-sweep
#SBATCH --cpus-per-task=2
#SBATCH --ntasks=1
set -euo pipefail
DIR=${1:?usage: sweep.sbatch DIR [merge]}
ARMSIM=${ARMSIM:-armsim}
if [ "${2:-}" = merge ]; then
  exec "$ARMSIM" sweep merge "$DIR"
fi
exec "$ARMSIM" sweep run "$DIR" --threads "${SLURM_CPUS_PER_TASK:-1}"
