#!/bin/bash
# Starts as a robot reads them: the 4.1 and UR5e models asked from starts with encoder noise and
# from poses of an inverse kinematics tomp does not use, as recorded in EXPERIMENTS.md
# ("Measured starts"). Every step is resumable: rerun after an interruption and finished work is
# kept. OUT defaults to runs (not committed); the datasets are the ones run_fixed.sh and
# run_ur5e.sh generate (generated here when absent).
#
# Per cell: the shipped model (the flags of run_fixed.sh / run_ur5e.sh), then
#   eval-noise1e-4.json  1,000 test queries, every start joint moved by uniform noise of +-1e-4 rad,
#                        each also planned from its exact start (the `start_noise` block);
#   eval.json            2,025 test queries with the default noise of +-1e-5 rad;
#   eval-indep.json      1,000 poses solved by damped least squares on Pinocchio's kinematics
#                        (tools/independent_queries.py), the same noise, against the same optimal
#                        reference as the generator's own queries.
#   torque-noise1e-4.json the plans of eval-noise1e-4.json made again through the Python module and
#                        their torque recomputed by Pinocchio at 1 kHz (tools/pinocchio_torque_check.py).
# Needs Pinocchio and the module: python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pin numpy
# maturin, then the module as tools/pinocchio_torque_check.py says; PYTHON=/tmp/venv/bin/python.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs}
PY=${PYTHON:-python3}
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
cell() {
  local name=$1 scenario=$2 urdf=$3 flags=$4
  local dir="$OUT/$name"
  mkdir -p "$dir"
  $T generate --scenario "$scenario" --out "$dir/ds"
  [ -f "$dir/$name.tomp" ] || $T train --dataset "$dir/ds" $flags --out "$dir/$name.tomp"
  $T model info "$dir/$name.tomp"
  $T eval --scenario "$scenario" --model "$dir/$name.tomp" --test-queries 1000 --seed 777 \
    --start-noise 1e-4 --reference "$dir/ref1000-noise1e-4.json" --json "$dir/eval-noise1e-4.json"
  $PY tools/pinocchio_torque_check.py "$urdf" "$dir/$name.tomp" "$dir/eval-noise1e-4.json" \
    --tomp "$T" --out "$dir/torque-noise1e-4.json"
  $T eval --scenario "$scenario" --model "$dir/$name.tomp" --test-queries 2025 \
    --reference "$dir/ref.json" --json "$dir/eval.json"
  $T sample --scenario "$scenario" --out "$dir/pools.json"
  [ -f "$dir/indep.csv" ] || $PY tools/independent_queries.py "$scenario" "$dir/pools.json" \
    --count 1000 --seed 4242 --out "$dir/indep.csv"
  $T eval --scenario "$scenario" --model "$dir/$name.tomp" --queries "$dir/indep.csv" \
    --reference "$dir/ref-indep.json" --json "$dir/eval-indep.json"
  $PY tools/pinocchio_torque_check.py "$urdf" "$dir/$name.tomp" "$dir/eval-indep.json" \
    --tomp "$T" --out "$dir/torque-indep.json"
}
# CELLS picks the cells (default both); the summary is written once both are there.
for c in ${CELLS:-fixed ur5e}; do
  case $c in
    fixed) cell fixed fixtures/scenarios/fixed.toml fixtures/robots/irb1100_4_058.urdf \
      "--basis 40 --inducing 4250 --components 100 --correct-targets 1.0" ;;
    ur5e) cell ur5e fixtures/scenarios/ur5e.toml fixtures/robots/ur5e.urdf \
      "--basis 40 --inducing 4250 --components 100 --correct-targets 1.0 --compression-metric acceleration" ;;
    *) echo "unknown cell $c (fixed, ur5e)" >&2; exit 2 ;;
  esac
done
cells=()
for c in fixed ur5e; do [ -f "$OUT/$c/eval-indep.json" ] && cells+=("$OUT/$c"); done
python3 tools/measured_starts_summary.py "${cells[@]}" --out experiments/measured_starts.json
