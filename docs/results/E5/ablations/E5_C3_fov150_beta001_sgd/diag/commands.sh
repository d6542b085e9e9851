#!/usr/bin/env bash
# Seeds 4 and 3 of E5_C3_fov150_beta001_sgd (the two whose plain multiplier rose highest, to 8.0
# and 4.5, with no fall in cost) with the policy's learning rate at 1e-3 instead of 3e-4:
# does the cost answer the multiplier when the policy can move faster? Training, then 20 greedy
# episodes from seed 1000000, as the sweep evaluates.
set -euo pipefail
S=build/bin/surgym  # run from the repository root
mkdir -p runs
common="--env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --env-arg beta=0.001 --env-arg stall_steps=300 --env-arg stall_cost=true --env-arg stall_reward=true --algo lppo --total-steps 300000 --num-envs 4 --num-steps 64 --bc-steps 100000 --bc-expert grid --target-kl 0.05 --cost-limit 500 --lambda-init 1 --lambda-lr 0.003 --lambda-optimizer sgd --threads 1 --learning-rate 0.001"
for s in 4 3; do
  ( $S train $common --seed $s --out runs/s${s}_lr1e3 > runs/s${s}_lr1e3.log 2>&1 &&
    $S eval --checkpoint runs/s${s}_lr1e3/final.ckpt --episodes 20 --seed 1000000 \
      --json runs/s${s}_lr1e3/eval_C3.json >> runs/s${s}_lr1e3.log 2>&1 ) &
done
wait
# Seed 4 of the sweep again, unchanged, by a build with losses/cost_explained_variance (449c567):
# the same run, with the cost critic's explained variance in its progress log.
$S train ${common% --learning-rate 0.001} --seed 4 --out runs/s4_cost_ev > runs/s4_cost_ev.log 2>&1
