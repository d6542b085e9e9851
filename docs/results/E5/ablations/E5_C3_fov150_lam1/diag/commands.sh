#!/usr/bin/env bash
# Seed 5 of E5_C3_fov150_lam1 without the stall charge (a) and without stall ends at all (b):
# training only, to see whether the charged stalls' lumps drive its collapse.
S=build/bin/surgym  # run from the repository root
mkdir -p runs
common="--env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --algo lppo --seed 5 --total-steps 300000 --num-envs 4 --num-steps 64 --bc-steps 100000 --bc-expert grid --cost-limit 500 --target-kl 0.05 --lambda-init 1 --threads 1"
$S train $common --env-arg stall_steps=300 --out runs/s5_nocharge > runs/s5_nocharge.log 2>&1 &
$S train $common --out runs/s5_nostall > runs/s5_nostall.log 2>&1 &
wait
# Seeds 5 and 4 with the E5_C3_fov150_lam1 settings (stall_cost included) and ent_coef 0.03.
ent="--env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --env-arg stall_steps=300 --env-arg stall_cost=true --algo lppo --total-steps 300000 --num-envs 4 --num-steps 64 --bc-steps 100000 --bc-expert grid --cost-limit 500 --target-kl 0.05 --lambda-init 1 --threads 1 --ent-coef 0.03"
$S train $ent --seed 5 --out runs/s5_ent003 &
$S train $ent --seed 4 --out runs/s4_ent003 &
wait
# Seed 4 with a long credit horizon, PPO (E5_C3_fov150_ppo's settings) and L-PPO (these):
# gamma = cost_gamma = 0.999, gae_lambda = cost_gae_lambda = 0.99, no value clipping.
h="--gamma 0.999 --gae-lambda 0.99 --clip-vloss false --seed 4 --total-steps 300000 --num-envs 4 --num-steps 64 --bc-steps 100000 --bc-expert grid --threads 1"
$S train --env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --algo ppo $h --out runs/s4_horizon_ppo &
$S train --env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --env-arg stall_steps=300 --env-arg stall_cost=true --algo lppo --cost-limit 500 --target-kl 0.05 --lambda-init 1 --cost-gamma 0.999 --cost-gae-lambda 0.99 $h --out runs/s4_horizon_lppo &
wait
