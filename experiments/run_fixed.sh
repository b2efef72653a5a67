#!/bin/bash
# Scenario 4.1 of the paper (fixed orientation), end to end. Every step is resumable: rerun the
# script after an interruption and finished work is kept. OUT defaults to runs/fixed.
# Wall time on the shared 2-core machine: see EXPERIMENTS.md.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/fixed}
S=fixtures/scenarios/fixed.toml
mkdir -p "$OUT"
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
# Ground truth: full enumeration 64 x 64 x 9 = 36,864 queries at 3 % torque backoff.
$T generate --scenario $S --out "$OUT/ds"
# Nominal-limit ground truth for the no-intervention row, on the 31 MI poses per box.
$T generate --scenario $S --torque-scale 1.0 --subset mi --count 31 --out "$OUT/nominal-mi31-ds"
# Models: m = 8,500 inducing points (capped at n for the nominal subset).
[ -f "$OUT/fixed.tomp" ] || $T train --dataset "$OUT/ds" --out "$OUT/fixed.tomp"
[ -f "$OUT/nominal-mi31.tomp" ] || $T train --dataset "$OUT/nominal-mi31-ds" --out "$OUT/nominal-mi31.tomp"
# Fig. 2: MI, entropy and random subsets of the full enumeration against it (2,025 test queries;
# the optimal reference is solved once and cached in ref.json).
$T sweep --scenario $S --dataset "$OUT/ds" --reference "$OUT/ref.json" --test-queries 2025 \
  --counts 8,12,16,20,24,28,31,36,40,48,56 --full-model "$OUT/fixed.tomp" --out "$OUT/sweep.json"
# Table 1, Ruckig baseline (Fig. 4, 5), warm start, outside-the-box queries.
$T eval --scenario $S --model "$OUT/fixed.tomp" --nominal-model "$OUT/nominal-mi31.tomp" \
  --test-queries 2025 --reference "$OUT/ref.json" --ruckig --warm-start 100 --outside 200 \
  --sweep "$OUT/sweep.json" --json "$OUT/fixed.json"
$T plots --eval "$OUT/fixed.json" --out "$OUT/plots"
