#!/usr/bin/env bash
# The main job of the quick start: installs what is missing, builds, trains L-PPO on
# ColonNavSafe-v0 in the short colon S0 (a few minutes on 2 cores), then evaluates and films the
# trained policy. Writes to OUT_DIR (default runs/quickstart):
#   train/      the run: config.json, progress.csv, checkpoints, curves.png, summary.json
#   curves.png  the learning curves (return; cost against the limit d = 500)
#   metrics.json  the trained policy's evaluation (3 episodes)
#   rollout.mp4   the trained policy from the tip and from outside; frame.png one frame
# Rerunning continues (or reuses) the same run.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/quickstart}
./tools/build.sh
# A crash (the software renderer's, see the README's Rendering section) loses nothing: the run
# resumes from its last checkpoint, at most twice.
for attempt in 1 2 3; do
  rc=0
  build/bin/surgym train --env ColonNavSafe-v0 --env-arg colon=S0 --algo lppo --seed 1 \
    --total-steps 250000 --num-envs 4 --threads 2 --out "$out/train" --resume || rc=$?
  if [ "$rc" -le 128 ] || [ "$rc" -eq 130 ] || [ "$attempt" -eq 3 ]; then break; fi
  echo "surgym quickstart: training died of signal $((rc - 128)); resuming it" >&2
done
[ "$rc" -eq 0 ] || exit "$rc"
cp "$out/train/curves.png" "$out/curves.png"
build/bin/surgym eval --checkpoint "$out/train/final.ckpt" --episodes 3 --json "$out/metrics.json"
build/bin/surgym video --checkpoint "$out/train/final.ckpt" --camera tip+overview --size 384 \
  --max-frames 1500 --out "$out/rollout.mp4" --snapshot "$out/frame.png" --snapshot-frame 600
echo "surgym quickstart: curves $out/curves.png, metrics $out/metrics.json, video $out/rollout.mp4"
