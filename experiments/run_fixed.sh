#!/bin/bash
# Scenario 4.1 of the paper (fixed orientation), end to end, as recorded in EXPERIMENTS.md. Every
# step is resumable: rerun the script after an interruption and finished work is kept.
# OUT defaults to runs/fixed (not committed).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/fixed}
S=fixtures/scenarios/fixed.toml
mkdir -p "$OUT"
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
# Ground truth: full enumeration 64 x 64 x 9 = 36,864 queries at 3 % torque backoff, and the same
# queries at the nominal limits for the no-intervention row.
$T generate --scenario $S --out "$OUT/ds"
$T generate --scenario $S --torque-scale 1.0 --out "$OUT/nominal-ds"
# Models: M = 40 DMP basis functions per joint: the ground truth is on the fine transcription
# ([generate] optimal = "fine"), whose sharper acceleration profiles the default 30 encode with 10 %
# (median) acceleration error against 7 % with 40; measured on 100 of the test queries against IPOPT,
# the shipped plans are 1.13 % slower with 30 and 0.90 % with 40 (EXPERIMENTS.md, "4.1: measured
# variants and earlier versions").
# m = 4,250 inducing points and k = 100 principal components plan as well as the paper's m = 8,500
# with the 175 components the PCA tolerance keeps, at half the latency (BENCHMARKS.md, "Latency by model").
# --correct-targets 1.0: every encoded training motion is first brought within the limits at its own
# duration by the planner's corrections (0.705 -> 0.685 % from the IPOPT optimum). The committed
# fixed.json (version 0.2.0) ran every step below except the nominal-limit dataset and model and the
# sweep: its `active_learning` is 0.1.1's sweep, carried over (merge_eval.py --carry).
M="--basis 40 --inducing 4250 --components 100 --correct-targets 1.0"
[ -f "$OUT/fixed.tomp" ] || $T train --dataset "$OUT/ds" $M --out "$OUT/fixed.tomp"
[ -f "$OUT/nominal.tomp" ] || $T train --dataset "$OUT/nominal-ds" $M --out "$OUT/nominal.tomp"
# Fig. 2: MI, entropy and random subsets of the full enumeration against it (2,025 test queries;
# the optimal reference is solved once and cached in ref.json); every model with the full model's
# encoding, size and hyperparameters, so that they differ only in their data.
$T sweep --scenario $S --dataset "$OUT/ds" --reference "$OUT/ref.json" --test-queries 2025 \
  --counts 8,12,16,20,24,28,31,36,40,48,56 --full-model "$OUT/fixed.tomp" $M \
  --hyper-from "$OUT/fixed.report.json" --out "$OUT/sweep.json"
# Table 1, Ruckig baseline (Fig. 4, 5), warm start, outside-the-box queries.
$T eval --scenario $S --model "$OUT/fixed.tomp" --nominal-model "$OUT/nominal.tomp" \
  --test-queries 2025 --reference "$OUT/ref.json" --ruckig --warm-start 100 --outside 100 \
  --sweep "$OUT/sweep.json" --json "$OUT/eval.json"
# TOPP-RA on the straight line (unlimited and jerk-limited) on the first 200 test queries (the
# jerk-limited variant takes about a second per query), merged in as `topp`.
$T eval --scenario $S --model "$OUT/fixed.tomp" --test-queries 200 --reference "$OUT/ref200.json" \
  --topp --json "$OUT/eval_topp.json"
python3 tools/merge_eval.py "$OUT/eval.json" --topp "$OUT/eval_topp.json" \
  --attach dataset="$OUT/ds/dataset.json" \
  --set 'model={"dmp_basis": 40, "inducing": 4250, "components": 100, "corrected_targets": 1.0}' \
  --out "$OUT/fixed.json"
$T plots --eval "$OUT/fixed.json" --out "$OUT/plots"
python3 tools/experiments_tables.py "$OUT/fixed.json"
# The shipped plans against the independent IPOPT transcription (96 intervals, exact 1 kHz check) on
# the first 100 test queries (about 40 s of CPU per query; cached and resumable), written into
# fixed.json as `independent_reference` (needs casadi: python3 -m venv /tmp/venv && /tmp/venv/bin/pip
# install casadi numpy).
${PYTHON:-python3} tools/independent_reference.py fixtures/robots/irb1100_4_058.urdf "$OUT/fixed.json" \
  --count 100 --jobs 2 --cache "$OUT/ipopt96.json"
