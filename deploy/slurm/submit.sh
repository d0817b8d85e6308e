#!/bin/bash
# deploy/slurm/submit.sh DIR [--wait] [SBATCH OPTION...]
#
# Submits sweep.sbatch as a job array over the shards of the planned sweep in DIR
# (`armsim sweep plan SPEC --shards K --out DIR`), then a merge job that runs once every shard has
# succeeded (and is cancelled if one fails). Prints the two job ids. With --wait it returns when the
# merge has finished, with its exit status. Further options (--partition, --time, --account...) go to
# both sbatch calls. Logs: DIR/logs/.
set -euo pipefail
DIR=${1:?usage: submit.sh DIR [--wait] [SBATCH OPTION...]}
shift
WAIT=()
if [ "${1:-}" = --wait ]; then
  WAIT=(--wait)
  shift
fi
HERE=$(cd "$(dirname "$0")" && pwd)
ARMSIM=${ARMSIM:-armsim}
export ARMSIM
DIR=$(cd "$DIR" && pwd)
K=$("$ARMSIM" sweep status "$DIR" --shards)
mkdir -p "$DIR/logs"
ARRAY=$(sbatch --parsable --array=0-$((K - 1)) --output="$DIR/logs/%A-shard-%a.out" "$@" \
  "$HERE/sweep.sbatch" "$DIR")
ARRAY=${ARRAY%%;*}
echo "shards: job $ARRAY (array 0-$((K - 1)))"
MERGE_ARGS=(--parsable --dependency=afterok:"$ARRAY" --kill-on-invalid-dep=yes
  --output="$DIR/logs/%j-merge.out" "$@")
if [ ${#WAIT[@]} -gt 0 ]; then
  # sbatch --wait prints the id only at the end; the id is in the log's name instead.
  echo "merge: submitted after $ARRAY, waiting"
  sbatch "${MERGE_ARGS[@]}" "${WAIT[@]}" "$HERE/sweep.sbatch" "$DIR" merge
else
  MERGE=$(sbatch "${MERGE_ARGS[@]}" "$HERE/sweep.sbatch" "$DIR" merge)
  echo "merge: job ${MERGE%%;*} (after $ARRAY)"
fi
