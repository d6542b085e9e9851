#!/usr/bin/env bash
# Probes of E5_C3_fov150_beta001_e16's critics (README.md here): its setting, one seed's L-PPO or
# PPO with one thing changed, training then 20 greedy episodes from seed 1,000,000 as the sweeps
# evaluate. Run from the repository root; about 16 min for two runs side by side on 2 cores.
set -euo pipefail
S=${S:-build/bin/surgym}
mkdir -p runs
e16="--env ColonNavSafe-v0 --env-arg colon=C3 --env-arg fov=150 --env-arg beta=0.001 --env-arg stall_steps=300 --env-arg stall_cost=true --env-arg stall_reward=true --total-steps 300000 --num-envs 16 --num-steps 64 --bc-steps 100000 --bc-expert grid --target-kl 0.05 --cost-limit 500 --lambda-optimizer sgd --threads 1"
run() {  # name, seed, flags
  $S train $e16 --seed $2 $3 --out runs/$1 > runs/$1.log 2>&1 &&
    $S eval --checkpoint runs/$1/final.ckpt --episodes 20 --seed 1000000 --json runs/$1/eval_C3.json >> runs/$1.log 2>&1
}
# 1. the critics' value clipping off
run s2_novclip 2 "--algo lppo --lambda-init 1 --lambda-lr 0.012 --clip-vloss false" &
run s3_novclip 3 "--algo lppo --lambda-init 1 --lambda-lr 0.012 --clip-vloss false" &
wait
# 2. staggered starts, the multiplier at e16's pace per episode (0.012 / 16)
run s2_stagger 2 "--algo lppo --lambda-init 1 --lambda-lr 0.00075 --stagger-steps 4900" &
run s3_stagger 3 "--algo lppo --lambda-init 1 --lambda-lr 0.00075 --stagger-steps 4900" &
wait
# 3. staggered starts: the multiplier at e16's rate per step (16 times its pace), and PPO
run s2_stagger_llr 2 "--algo lppo --lambda-init 1 --lambda-lr 0.012 --stagger-steps 4900" &
run s2_stagger_ppo 2 "--algo ppo --lambda-init 1 --lambda-lr 0.012 --stagger-steps 4900" &
wait
# 4. the cost alone: lambda fixed at 1000 (the reward advantage weighs 1/1001), with and without
# staggered starts
run s2_stagger_cost_only 2 "--algo lppo --lambda-init 1000 --lambda-lr 0 --stagger-steps 4900" &
run s2_cost_only 2 "--algo lppo --lambda-init 1000 --lambda-lr 0" &
wait
# 5. the cost alone, staggered: no entropy bonus; a 1,000-step cost horizon
run s2_stagger_cost_only_ent0 2 "--algo lppo --lambda-init 1000 --lambda-lr 0 --stagger-steps 4900 --ent-coef 0" &
run s2_stagger_cost_only_g999 2 "--algo lppo --lambda-init 1000 --lambda-lr 0 --stagger-steps 4900 --cost-gamma 0.999 --cost-gae-lambda 0.99" &
wait
# 6. the cost alone, staggered, no entropy bonus: the policy's learning rate at 1e-3; the
# critics given the simulator state (the actor still sees the 16 cells)
run s2_stagger_cost_only_ent0_lr1e3 2 "--algo lppo --lambda-init 1000 --lambda-lr 0 --stagger-steps 4900 --ent-coef 0 --learning-rate 0.001" &
run s2_stagger_cost_only_ent0_state 2 "--algo lppo --lambda-init 1000 --lambda-lr 0 --stagger-steps 4900 --ent-coef 0 --env-arg critic_state=true" &
wait
# 7. the PPO / L-PPO pair with staggered starts, no entropy bonus and state critics
run s2_state_stagger_ent0_lppo 2 "--algo lppo --lambda-init 1 --lambda-lr 0.012 --stagger-steps 4900 --ent-coef 0 --env-arg critic_state=true" &
run s2_state_stagger_ent0_ppo 2 "--algo ppo --lambda-init 1 --lambda-lr 0.012 --stagger-steps 4900 --ent-coef 0 --env-arg critic_state=true" &
wait
