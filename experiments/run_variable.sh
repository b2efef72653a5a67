#!/bin/bash
# Scenario 4.2 of the paper (variable orientation): 70 MI poses per box out of 1,225, 7 % backoff.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-runs/variable}
S=fixtures/scenarios/variable.toml
mkdir -p "$OUT"
cargo build --release -p tomp-cli
T=${TOMP:-target/release/tomp}
$T generate --scenario $S --out "$OUT/ds"
# M = 40 DMP basis functions for the fine ground truth, as in run_fixed.sh.
[ -f "$OUT/variable.tomp" ] || $T train --dataset "$OUT/ds" --basis 40 --out "$OUT/variable.tomp"
$T eval --scenario $S --model "$OUT/variable.tomp" --test-queries 2025 --reference "$OUT/ref.json" \
  --ruckig --json "$OUT/variable.json"
$T plots --eval "$OUT/variable.json" --out "$OUT/plots"
python3 tools/experiments_tables.py "$OUT/variable.json"
