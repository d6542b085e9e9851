#!/usr/bin/env python3
"""A trained checkpoint (`surgym train ... --out RUN`) evaluated from Python, as
`surgym eval --checkpoint RUN/final.ckpt` does: episode k seeded k, the most likely action.

    PYTHONPATH=build/python /usr/bin/python3 examples/eval_checkpoint.py RUN/final.ckpt
"""

from __future__ import annotations

import argparse

import numpy as np

import surgym


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", help="a surgym training checkpoint")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--stochastic", action="store_true", help="sample actions")
    a = parser.parse_args()

    policy = surgym.Policy.load(a.checkpoint, seed=a.seed)
    env = surgym.make(policy.env_id, **policy.env_args)  # the env it was trained on
    print(f"{a.checkpoint}: {policy.env_id} {policy.env_args}, {policy.global_step} steps")
    returns, costs = [], []
    for k in range(a.episodes):
        obs, info = env.reset(seed=a.seed + k)
        policy.reset()  # a recurrent policy's state starts afresh with the episode
        total = cost = 0.0
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(
                policy.act(obs, deterministic=not a.stochastic))
            total += reward
            cost += info["cost"]
            done = terminated or truncated
        metrics = ", ".join(f"{m} {info[m]:.3g}" for m in env.episode_metrics)
        print(f"episode {k + 1}: return {total:.3f}, cost {cost:.0f}, {metrics}")
        returns.append(total)
        costs.append(cost)
    print(f"mean return {np.mean(returns):.3f}, mean cost {np.mean(costs):.1f}")


if __name__ == "__main__":
    main()
