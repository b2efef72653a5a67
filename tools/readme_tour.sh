#!/usr/bin/env bash
# Runs README.md's five-minute tour as written: `tomp demo`, then every line of the tour's shell
# block, then its Python block (with PYTHON, which must have the `tomp` module). `.ci/run` calls it
# after the module is installed; `tomp` is taken from TOMP_DIR (default target/release) first.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/${TOMP_DIR:-target/release}:$PATH"
PY=${PYTHON:-python3}
command -v tomp >/dev/null || { echo "readme_tour.sh: no tomp binary (build it first)" >&2; exit 1; }
block() { # the first fenced block of language $2 after the heading $1
  awk -v h="$1" -v lang="$2" '
    $0 == h { inside = 1; next }
    inside && /^## / { exit }
    inside && $0 == "```" lang { code = 1; next }
    inside && code && $0 == "```" { exit }
    inside && code { print }
  ' README.md
}
sh_lines=$(block "## A five-minute tour" sh)
py_code=$(block "## A five-minute tour" python)
[ -n "$sh_lines" ] && [ -n "$py_code" ] || { echo "readme_tour.sh: the tour's blocks are missing" >&2; exit 1; }
echo "readme_tour.sh: tomp demo"
tomp demo --quiet > /dev/null
while IFS= read -r line; do
  [ -z "$line" ] && continue
  echo "readme_tour.sh: $line"
  eval "$line" > /dev/null
done <<< "$sh_lines"
for f in out/demo/traj.csv out/demo/traj.yaml; do
  [ -s "$f" ] || { echo "readme_tour.sh: $f was not written" >&2; exit 1; }
done
echo "readme_tour.sh: the Python block"
"$PY" -c "$py_code"
[ -s out/demo/traj_py.csv ] || { echo "readme_tour.sh: out/demo/traj_py.csv was not written" >&2; exit 1; }
echo "readme_tour.sh: the tour ran as written"
