#!/usr/bin/env bash
# Session 30 probes: seed 4 of E5_C3_fov150_beta001_sgd (plain multiplier; 642.5 with batch 256)
# with a 4x larger batch (1024 samples per update, minibatch 64, so the same gradient steps per
# sample), from longer rollouts (A) or from more envs (B). lambda_lr is scaled by 4 (0.012) so
# that lambda moves at the same pace per env step. Training, then 20 greedy episodes.
set -euo pipefail
S=${S:-build/bin/surgym}  # run from the repository root
mkdir -p runs
common="--env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --env-arg beta=0.001 --env-arg stall_steps=300 --env-arg stall_cost=true --env-arg stall_reward=true --algo lppo --total-steps 300000 --bc-steps 100000 --bc-expert grid --target-kl 0.05 --cost-limit 500 --lambda-init 1 --lambda-optimizer sgd --threads 1 --seed 4 --lambda-lr 0.012"
run() {  # name, extra flags
  $S train $common $2 --out runs/$1 > runs/$1.log 2>&1 &&
    $S eval --checkpoint runs/$1/final.ckpt --episodes 20 --seed 1000000 --json runs/$1/eval_C3.json >> runs/$1.log 2>&1
}
run s4_steps256 "--num-envs 4 --num-steps 256" &
run s4_envs16 "--num-envs 16 --num-steps 64" &
wait
