#!/bin/bash
# Scenario 4.2 of the paper (variable orientation): 70 MI poses per box out of 1,225, 7 % backoff,
# the fine transcription ([generate] optimal = "fine"). Every step is resumable. OUT defaults to
# runs/variable (not committed).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/variable}
S=fixtures/scenarios/variable.toml
mkdir -p "$OUT"
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
$T generate --scenario $S --out "$OUT/ds"
# M = 40 DMP basis functions for the fine ground truth, m = 4,250 inducing points and k = 100
# principal components: on 4.1 they plan as well as m = 8,500 with the 175 components the PCA
# tolerance keeps, at half the latency (BENCHMARKS.md, "Latency by model").
[ -f "$OUT/variable.tomp" ] || $T train --dataset "$OUT/ds" --basis 40 --inducing 4250 \
  --components 100 --out "$OUT/variable.tomp"
$T eval --scenario $S --model "$OUT/variable.tomp" --test-queries 2025 --reference "$OUT/ref.json" \
  --ruckig --warm-start 100 --outside 100 --json "$OUT/eval.json"
# TOPP-RA on the straight line (unlimited and jerk-limited) on the first 200 test queries (the
# jerk-limited variant takes about a second per query).
$T eval --scenario $S --model "$OUT/variable.tomp" --test-queries 200 --reference "$OUT/ref200.json" \
  --topp --json "$OUT/eval_topp.json"
python3 tools/merge_eval.py "$OUT/eval.json" --topp "$OUT/eval_topp.json" \
  --set 'ground_truth={"transcription": "fine", "intervals": 80, "jerk_penalty": 1e-08, "dmp_basis": 40, "inducing": 4250, "components": 100}' \
  --out "$OUT/variable.json"
$T plots --eval "$OUT/variable.json" --out "$OUT/plots"
python3 tools/experiments_tables.py "$OUT/variable.json"
# The shipped plans against the independent IPOPT transcription (96 intervals, exact 1 kHz check)
# on the first 50 test queries (about 35 s of CPU each; cached and resumable; needs casadi:
# python3 -m venv /tmp/venv && /tmp/venv/bin/pip install casadi numpy).
${PYTHON:-python3} tools/independent_reference.py fixtures/robots/irb1100_4_058.urdf "$OUT/variable.json" \
  --count 50 --jobs 2 --cache "$OUT/ipopt96.json"
