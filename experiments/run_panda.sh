#!/bin/bash
# The Panda cell (fixtures/scenarios/panda.toml): scenario 4.1's experiment on a redundant 7-joint
# arm whose motions ride its velocity limits, end to end, as recorded in EXPERIMENTS.md. Every step
# is resumable: rerun the script after an interruption and finished work is kept. OUT defaults to
# runs/panda (not committed).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/panda}
S=fixtures/scenarios/panda.toml
URDF=fixtures/robots/franka_panda_dh.urdf
mkdir -p "$OUT"
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
# Ground truth: full enumeration 64 x 64 x 7 = 28,672 queries at 3 % torque backoff, the accurate
# transcription.
$T generate --scenario $S --out "$OUT/ds"
# The model size of the IRB 1100 and UR5e cells (M = 40, m = 4,250, k = 100), the encodings brought
# within the limits first and the components chosen in each joint's decoded acceleration.
M="--basis 40 --inducing 4250 --components 100 --correct-targets 1.0 --compression-metric acceleration"
[ -f "$OUT/panda.tomp" ] || $T train --dataset "$OUT/ds" $M --out "$OUT/panda.tomp"
$T model info "$OUT/panda.tomp"
# Table 1 with tuned Ruckig, warm start and outside-the-box queries (2,025 test queries, the start
# moved by the default encoder noise).
$T eval --scenario $S --model "$OUT/panda.tomp" --test-queries 2025 --reference "$OUT/ref.json" \
  --ruckig --warm-start 100 --outside 100 --json "$OUT/eval.json"
python3 tools/merge_eval.py "$OUT/eval.json" --attach dataset="$OUT/ds/dataset.json" \
  --set 'model={"dmp_basis": 40, "inducing": 4250, "components": 100, "corrected_targets": 1.0, "compression_metric": "acceleration"}' \
  --out "$OUT/panda.json"
$T plots --eval "$OUT/panda.json" --out "$OUT/plots"
python3 tools/experiments_tables.py "$OUT/panda.json"
# The shipped plans against the independent IPOPT transcription (96 intervals, exact 1 kHz check) on
# the first 100 test queries (cached and resumable), written into panda.json as
# `independent_reference` (needs casadi: python3 -m venv /tmp/venv && /tmp/venv/bin/pip install
# casadi numpy).
${PYTHON:-python3} tools/independent_reference.py $URDF "$OUT/panda.json" \
  --count 100 --jobs 2 --cache "$OUT/ipopt96.json"
