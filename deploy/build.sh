#!/usr/bin/env bash
# Builds the tomp container image from the Dockerfile at the repository root, and pushes it when
# PUSH=1.
#
#   deploy/build.sh                                      # builds tomp:0.2.0
#   IMAGE=registry.example.org/lab/tomp:0.2.0 PUSH=1 deploy/build.sh
#   deploy/build.sh --dry-run                            # prints the commands only
#
# The image has `tomp` on the PATH and the fixtures in /opt/tomp/fixtures (see the Dockerfile).
set -euo pipefail

dry=0
case ${1:-} in
  "") ;;
  --dry-run) dry=1 ;;
  *)
    echo "usage: [IMAGE=name:tag] [PUSH=1] $0 [--dry-run]" >&2
    exit 2
    ;;
esac
cd "$(dirname "$0")/.."
image=${IMAGE:-tomp:0.2.0}
cmds=("docker build -t $image .")
if [[ ${PUSH:-0} == 1 ]]; then
  cmds+=("docker push $image")
fi

if ((dry)); then
  echo "build.sh: would run in $(pwd):"
  printf '  %s\n' "${cmds[@]}"
  exit 0
fi
if ! command -v docker >/dev/null; then
  echo "build.sh: docker not found: install Docker (or run with --dry-run to see the commands)" >&2
  exit 1
fi
echo "build.sh: docker build -t $image ."
docker build -t "$image" .
if [[ ${PUSH:-0} == 1 ]]; then
  echo "build.sh: docker push $image"
  docker push "$image"
fi
echo "build.sh: built $image"
