#!/usr/bin/env bash
# Submits a sharded ground-truth generation to Slurm: an array of N `tomp generate` tasks
# (deploy/slurm/generate.sh) and a merge job (deploy/slurm/merge.sh) that starts once every task
# has succeeded (--dependency=afterok) and writes OUTDIR/merged.
#
#   TOMP=/shared/bin/tomp deploy/slurm/submit.sh SCENARIO OUTDIR N [SBATCH_OPTION...]
#
# SCENARIO and OUTDIR must be on a file system that every node sees, and so must TOMP (default:
# `tomp` on the PATH). Further options go to both sbatch calls (e.g. --partition=cpu); they
# override the #SBATCH lines of the scripts (e.g. --cpus-per-task=4). Logs: OUTDIR/logs/.
# Prints "ARRAYJOBID MERGEJOBID" on stdout. If a task fails, the merge job is cancelled; running
# the same command again resumes every shard and merges.
set -euo pipefail

if [[ $# -lt 3 ]]; then
  echo "usage: [TOMP=/path/to/tomp] $0 SCENARIO OUTDIR N [SBATCH_OPTION...]" >&2
  exit 2
fi
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
scenario=$1 outdir=$2 n=$3
shift 3
if ! [[ $n =~ ^[1-9][0-9]*$ ]]; then
  echo "submit.sh: N must be a positive integer, got '$n'" >&2
  exit 2
fi
if ! command -v sbatch >/dev/null; then
  echo "submit.sh: sbatch not found: run this on a Slurm login node" >&2
  exit 1
fi
if [[ ! -f $scenario ]]; then
  echo "submit.sh: scenario $scenario not found" >&2
  exit 1
fi
tomp=${TOMP:-$(command -v tomp || true)}
if [[ -z $tomp ]]; then
  echo "submit.sh: no tomp binary: set TOMP=/path/to/tomp or put tomp on the PATH" >&2
  exit 1
fi
if [[ ! -x $tomp ]]; then
  echo "submit.sh: TOMP=$tomp is not an executable file" >&2
  exit 1
fi
tomp=$(realpath "$tomp")
scenario=$(realpath "$scenario")
mkdir -p "$outdir/logs"
outdir=$(realpath "$outdir")

array=$(sbatch --parsable --array="0-$((n - 1))" --chdir="$outdir" \
  --output="$outdir/logs/shard-%a.log" --export="ALL,TOMP=$tomp" "$@" \
  "$here/generate.sh" "$scenario" "$outdir" "$n")
array=${array%%;*}
echo "submit.sh: array job $array: tasks ${array}_0 .. ${array}_$((n - 1)) write $outdir/shard-K," \
  "logs $outdir/logs/shard-K.log" >&2
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --chdir="$outdir" --output="$outdir/logs/merge.log" --export="ALL,TOMP=$tomp" "$@" \
  "$here/merge.sh" "$outdir" "$n")
merge=${merge%%;*}
echo "submit.sh: merge job $merge (after $array succeeds) writes $outdir/merged," \
  "log $outdir/logs/merge.log" >&2
echo "$array $merge"
