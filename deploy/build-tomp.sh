#!/usr/bin/env bash
# Builds `tomp` as the container image ships it (release, locked dependencies) and stages the
# image's files: STAGE/bin/tomp and STAGE/fixtures (default STAGE: target/image). The Dockerfile's
# build stage runs this script, and so does .ci/run, so the commands that make the image are the
# ones CI runs.
#
#   deploy/build-tomp.sh [STAGE]
set -euo pipefail
cd "$(dirname "$0")/.."
stage=${1:-target/image}
cargo build --release --locked -p tomp-cli
rm -rf "$stage"
mkdir -p "$stage/bin"
cp target/release/tomp "$stage/bin/tomp"
cp -r fixtures "$stage/fixtures"
"$stage/bin/tomp" --version
echo "build-tomp.sh: staged $stage/bin/tomp and $stage/fixtures"
