#!/usr/bin/env bash
# The main job of the quick start: installs what is missing, builds, then rolls a policy out
# and writes its video and metrics to OUT_DIR (default runs/quickstart).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/quickstart}
./tools/build.sh
# Until the learners land: the rule-based P-controller under supervision navigating colon C0,
# filmed from the tip and from outside.
build/bin/surgym video ColonNav-v0 --policy pcontroller --supervise --env-arg colon=C0 \
  --camera tip+overview --size 384 --max-frames 900 \
  --out "$out/rollout.mp4" --metrics "$out/metrics.json" --snapshot "$out/frame.png" \
  --snapshot-frame 600
echo "surgym quickstart: video $out/rollout.mp4, metrics $out/metrics.json"
