#!/usr/bin/env bash
# Slurm job: joins the shard folders OUTDIR/shard-0 .. OUTDIR/shard-(N-1) into OUTDIR/merged.
#
#   sbatch --dependency=afterok:ARRAYJOBID deploy/slurm/merge.sh OUTDIR N
#
# deploy/slurm/submit.sh submits it after the generate array. `tomp merge` checks that the shards
# belong to one dataset and cover every chunk, then copies the chunks. Running it again is harmless.
#
# tomp: $TOMP if set, else `tomp` on the PATH.
#SBATCH --job-name=tomp-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --open-mode=append
set -euo pipefail

if [[ $# -ne 2 ]]; then
  echo "usage: sbatch $0 OUTDIR N" >&2
  exit 2
fi
outdir=$1 n=$2
if ! [[ $n =~ ^[1-9][0-9]*$ ]]; then
  echo "merge.sh: N must be a positive integer, got '$n'" >&2
  exit 2
fi

tomp=${TOMP:-}
if [[ -z $tomp ]]; then
  tomp=$(command -v tomp || true)
  if [[ -z $tomp ]]; then
    echo "merge.sh: no tomp binary: set TOMP=/path/to/tomp or put tomp on the PATH" >&2
    exit 1
  fi
elif [[ ! -x $tomp ]]; then
  echo "merge.sh: TOMP=$tomp is not an executable file on $(hostname)" >&2
  exit 1
fi

shards=()
for ((k = 0; k < n; k++)); do
  if [[ ! -f $outdir/shard-$k/dataset.json ]]; then
    echo "merge.sh: $outdir/shard-$k/dataset.json is missing (did array task $k run?)" >&2
    exit 1
  fi
  shards+=("$outdir/shard-$k")
done
echo "merge.sh: job ${SLURM_JOB_ID:-?} on $(hostname): merging $n shards into $outdir/merged"
exec "$tomp" merge --out "$outdir/merged" "${shards[@]}"
