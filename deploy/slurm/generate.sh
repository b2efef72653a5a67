#!/usr/bin/env bash
# Slurm array task: one slice of a ground-truth generation.
#
#   sbatch --array=0-$((N-1)) deploy/slurm/generate.sh SCENARIO OUTDIR N
#
# Task K runs `tomp generate --shards N` (K comes from SLURM_ARRAY_TASK_ID) into OUTDIR/shard-K.
# OUTDIR must be on a path that every node sees. A requeued task (node failure, preemption,
# `scontrol requeue`) starts again into the same folder: generate keeps the finished chunks and
# solves only the missing ones. deploy/slurm/submit.sh submits this array and the merge job.
#
# tomp: $TOMP if set (an absolute path on the shared file system), else `tomp` on the PATH.
#SBATCH --job-name=tomp-generate
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail

if [[ $# -ne 3 ]]; then
  echo "usage: sbatch --array=0-\$((N-1)) $0 SCENARIO OUTDIR N" >&2
  exit 2
fi
scenario=$1 outdir=$2 n=$3
if ! [[ $n =~ ^[1-9][0-9]*$ ]]; then
  echo "generate.sh: N must be a positive integer, got '$n'" >&2
  exit 2
fi
if [[ -z ${SLURM_ARRAY_TASK_ID:-} ]]; then
  echo "generate.sh: SLURM_ARRAY_TASK_ID is not set; submit with sbatch --array=0-$((n - 1))" >&2
  exit 2
fi
k=$SLURM_ARRAY_TASK_ID
if ((k >= n)); then
  echo "generate.sh: array task $k is outside 0-$((n - 1))" >&2
  exit 2
fi
if [[ ! -f $scenario ]]; then
  echo "generate.sh: scenario $scenario not found (from $(pwd) on $(hostname))" >&2
  exit 1
fi

tomp=${TOMP:-}
if [[ -z $tomp ]]; then
  tomp=$(command -v tomp || true)
  if [[ -z $tomp ]]; then
    echo "generate.sh: no tomp binary: set TOMP=/path/to/tomp or put tomp on the PATH" >&2
    exit 1
  fi
elif [[ ! -x $tomp ]]; then
  echo "generate.sh: TOMP=$tomp is not an executable file on $(hostname)" >&2
  exit 1
fi

# The slice index comes from Slurm only.
unset JOB_COMPLETION_INDEX
# One solver thread per allocated CPU (the node may not pin tasks to their CPUs).
if [[ -n ${SLURM_CPUS_PER_TASK:-} && -z ${RAYON_NUM_THREADS:-} ]]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi

echo "generate.sh: task ${SLURM_ARRAY_JOB_ID:-?}_$k (job ${SLURM_JOB_ID:-?}, restart ${SLURM_RESTART_COUNT:-0})" \
  "on $(hostname) with ${RAYON_NUM_THREADS:-all} threads: shard $k/$n of $scenario into $outdir/shard-$k"
mkdir -p "$outdir"
exec "$tomp" generate --scenario "$scenario" --shards "$n" --out "$outdir/shard-$k"
