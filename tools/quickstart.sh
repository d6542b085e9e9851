#!/usr/bin/env bash
# The main job of the quick start: installs what is missing, builds, then trains a constrained
# navigation policy for ColonNavSafe-v0 in the short colon S0 and shows it working:
#   1. a warm start: 20k steps of the grid controller (it steers towards the dark part of the
#      4x4 grid, the policy's own observation) cloned into the policy network;
#   2. L-PPO from that clone, 100k decisions on 8 envs (about 2 minutes on 2 cores), with the
#      thesis's cost limit d = 500 wall-contact steps per episode;
#   3. 10 greedy evaluation episodes and a video of one.
# Writes to OUT_DIR (default runs/quickstart):
#   train/        the run: config.json, bc.json, progress.csv, checkpoints, curves.png, summary.json
#   curves.png    the learning curves (return; cost against the limit d)
#   metrics.json  the trained policy's evaluation (10 episodes: success, cost, return, ...)
#   rollout.mp4   one episode, the tip camera and the colon from outside; frame.png one frame
# Rerunning continues (or reuses) the same run.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/quickstart}
./tools/build.sh
# The env and hyper-parameters of the E5 result (benchmarks/experiments/E5.toml; the reasons for
# each: docs/results/E5/README.md): the tip camera at 150 deg, a capsule endoscope's field of view;
# each action held for 4 env steps; stalls ended and charged; the critics given the simulator
# state (the reward critic the cells only); L-PPO's multiplier a PID controller. Only the colon
# (S0), the number of envs and the budget differ.
env_args=(--env ColonNavSafe-v0 --env-arg colon=S0 --env-arg fov=150 --env-arg action_repeat=4
          --env-arg beta=0.0002 --env-arg stall_steps=300 --env-arg stall_cost=true
          --env-arg stall_reward=true --env-arg critic_state=true)
learner_args=(--algo lppo --cost-limit 500 --bc-steps 20000 --bc-expert grid --learning-rate 0.0001
              --gamma 0.999 --target-kl 0.05 --stagger-steps 410 --reward-critic-state false
              --lambda-init 1 --lambda-lr 0.012 --lambda-optimizer pid --lambda-kp 0.1 --lambda-kd 1
              --lambda-cost-window 10)
# A crash (the software renderer's, see docs/rendering.md) loses nothing: the run resumes from
# its last checkpoint, at most twice.
for attempt in 1 2 3; do
  rc=0
  build/bin/surgym train "${env_args[@]}" "${learner_args[@]}" --seed 1 --total-steps 100000 \
    --num-envs 8 --threads 2 --out "$out/train" --resume || rc=$?
  if [ "$rc" -le 128 ] || [ "$rc" -eq 130 ] || [ "$attempt" -eq 3 ]; then break; fi
  echo "surgym quickstart: training died of signal $((rc - 128)); resuming it" >&2
done
[ "$rc" -eq 0 ] || exit "$rc"
cp "$out/train/curves.png" "$out/curves.png"
build/bin/surgym eval --checkpoint "$out/train/final.ckpt" --episodes 10 --json "$out/metrics.json" \
  | tee "$out/metrics.txt"
build/bin/surgym video --checkpoint "$out/train/final.ckpt" --camera tip+overview --size 384 \
  --episodes 1 --max-frames 1000 --out "$out/rollout.mp4" --snapshot "$out/frame.png" \
  --snapshot-frame 200
# The evaluation's table rows read "metric mean std min max".
reached=$(awk '$1 == "success" {printf "%d", $2 * 10 + 0.5}' "$out/metrics.txt")
cost=$(awk '$1 == "cost" {printf "%.1f", $2}' "$out/metrics.txt")
echo "surgym quickstart: the trained policy reached the end of S0 in $reached of 10 episodes," \
  "at a mean cost of $cost wall-contact steps (limit 500)"
echo "surgym quickstart: curves $out/curves.png, metrics $out/metrics.json, video $out/rollout.mp4"
