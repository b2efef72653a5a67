#!/bin/bash
# The UR5e cell: scenario 4.1's experiment on a UR5e, end to end, as recorded in
# EXPERIMENTS.md. Every step is resumable: rerun the script after an interruption and finished
# work is kept. OUT defaults to runs/ur5e (not committed).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/ur5e}
S=fixtures/scenarios/ur5e.toml
mkdir -p "$OUT"
cargo build --release -p tomp-cli
cargo build --release -p tomp-benches --example utilisation
T=${TOMP:-target/release/tomp}
# Ground truth: full enumeration 64 x 64 x 6 = 24,576 queries at 3 % torque backoff, fine
# transcription (about 25 min on 2 cores).
$T generate --scenario $S --out "$OUT/ds"
# The IRB 1100's model size (M = 40 for the fine transcription, m = 4,250, k = 100): the UR5e
# cell has 2/3 of its queries and the same input dimension.
# The encodings brought within the limits first (--correct-targets 1.0) and the components chosen
# in each joint's decoded acceleration (--compression-metric acceleration): 2.02 -> 1.76 % mean
# sub-optimality at the same GP size (EXPERIMENTS.md, UR5e); the committed ur5e.json (version
# 0.1.2) 1.35 %.
M="--basis 40 --inducing 4250 --components 100 --correct-targets 1.0 --compression-metric acceleration"
[ -f "$OUT/ur5e.tomp" ] || $T train --dataset "$OUT/ds" $M --out "$OUT/ur5e.tomp"
# What limits the ground-truth motions, joint by joint (torque, speed), on 1,000 of them.
target/release/examples/utilisation "$OUT/ur5e.tomp" "$OUT/ds" 1000 > "$OUT/utilisation.json"
# Fig. 2: MI, entropy and random subsets of the 4 x 4 x 4 grids (64 poses per box) against the
# full enumeration; the same encoding and model size as the full model.
$T sweep --scenario $S --dataset "$OUT/ds" --reference "$OUT/ref.json" --test-queries 2025 \
  --counts 8,12,16,24,32,40,48,56 --full-model "$OUT/ur5e.tomp" $M \
  --hyper-from "$OUT/ur5e.report.json" --out "$OUT/sweep.json"
# Table 1, tuned Ruckig (Fig. 4, 5), warm start, outside-the-box queries.
$T eval --scenario $S --model "$OUT/ur5e.tomp" --test-queries 2025 --reference "$OUT/ref.json" \
  --ruckig --warm-start 100 --outside 100 --sweep "$OUT/sweep.json" --json "$OUT/eval.json"
# TOPP-RA on the straight line (unlimited and jerk-limited) on the first 200 test queries.
$T eval --scenario $S --model "$OUT/ur5e.tomp" --test-queries 200 --reference "$OUT/ref200.json" \
  --topp --json "$OUT/eval_topp.json"
python3 tools/merge_eval.py "$OUT/eval.json" --topp "$OUT/eval_topp.json" \
  --attach utilisation="$OUT/utilisation.json" \
  --attach dataset="$OUT/ds/dataset.json" \
  --set 'model={"dmp_basis": 40, "inducing": 4250, "components": 100, "slowdown_ramp_s": 0.05, "corrected_targets": 1.0, "compression_metric": "acceleration"}' \
  --out "$OUT/ur5e.json"
$T plots --eval "$OUT/ur5e.json" --out "$OUT/plots"
python3 tools/experiments_tables.py "$OUT/ur5e.json"
