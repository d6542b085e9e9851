#!/usr/bin/env bash
# The main job of the quick start: installs what is missing, builds, then rolls a policy out
# and writes its video and metrics to OUT_DIR (default runs/quickstart).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/quickstart}
./tools/build.sh
build/bin/surgym video Fixture-v0 --policy random --episodes 3 --size 512 \
  --out "$out/rollout.mp4" --metrics "$out/metrics.json"
echo "surgym quickstart: video $out/rollout.mp4, metrics $out/metrics.json"
