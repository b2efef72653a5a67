#!/usr/bin/env bash
# Plans every query of a file with one `tomp` binary and prints, per query, the plan's source, its
# duration and the SHA-256 of its samples (the `--out .csv` rows: t, q, qd, qdd, tau). Two binaries
# that print the same lines plan bit for bit the same.
#
#   tools/plan_digest.sh TOMP MODEL QUERIES > digest.txt
#
# QUERIES holds one query a line, q_start, q_goal, payload mass (the `tomp eval --queries` format).
set -euo pipefail
tomp=$1 model=$2 queries=$3
dof=$("$tomp" model info "$model" --json | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["joint_names"]))')
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
i=0
grep -v -E '^\s*(#|$|[a-zA-Z])' "$queries" | tr ' ' ',' | while IFS= read -r line; do
    IFS=, read -r -a x <<< "$line"
    qs=$(IFS=,; echo "${x[*]:0:dof}")
    qg=$(IFS=,; echo "${x[*]:dof:dof}")
    m=${x[$((2 * dof))]}
    summary=$("$tomp" plan --model "$model" --q-start="$qs" --q-goal="$qg" --payload-mass "$m" \
        --out "$tmp/plan.csv" 2>&1 || true)
    source=$(grep -o -m1 -E 'source[: ]+[a-z]+' <<< "$summary" | awk '{print $NF}' || true)
    duration=$(grep -o -m1 -E 'duration [0-9.e+-]+' <<< "$summary" | awk '{print $NF}' || true)
    digest=$(sha256sum "$tmp/plan.csv" 2>/dev/null | cut -c1-16 || echo none)
    echo "$i ${source:-?} ${duration:-?} $digest"
    rm -f "$tmp/plan.csv"
    i=$((i + 1))
done
