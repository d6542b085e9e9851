#!/usr/bin/env python3
"""REINFORCE in pure numpy on Fixture-v0 through surgym.make_vec: the Python API is enough to
train. A linear Gaussian policy over the observation pushes the point mass to its goal.

    PYTHONPATH=build/python /usr/bin/python3 examples/reinforce_fixture.py
"""

from __future__ import annotations

import argparse

import numpy as np

import surgym


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=60)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=60, help="rollout length per iteration")
    parser.add_argument("--lr", type=float, default=0.02)
    parser.add_argument("--gamma", type=float, default=0.98)
    parser.add_argument("--std", type=float, default=0.4, help="the policy's action noise")
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()

    env = surgym.make_vec("Fixture-v0", a.num_envs, max_steps=a.steps)
    rng = np.random.default_rng(a.seed)
    n, obs_size = a.num_envs, env.single_observation_space.shape[0]
    act_size = env.single_action_space.shape[0]
    weights = np.zeros((act_size, obs_size + 1))  # the mean action: W [obs, 1]

    obs, _ = env.reset(seed=a.seed)
    history = []
    for it in range(a.iterations):
        features, noise, rewards, ends = [], [], [], []
        finished: list[float] = []
        running = np.zeros(n)
        for _ in range(a.steps):
            x = np.concatenate([obs, np.ones((n, 1))], axis=1)
            eps = rng.normal(size=(n, act_size))
            action = np.clip(x @ weights.T + a.std * eps, -1, 1)
            features.append(x)  # obs is a view the next step overwrites: x is a copy
            noise.append(eps)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(reward.copy())
            done = terminated | truncated
            ends.append(done)
            running += reward
            finished += running[done].tolist()
            running[done] = 0
        # Returns-to-go within each episode, normalised: the policy-gradient weights.
        returns = np.zeros((a.steps, n))
        future = np.zeros(n)
        for t in reversed(range(a.steps)):
            future = rewards[t] + a.gamma * future * ~ends[t]
            returns[t] = future
        adv = (returns - returns.mean()) / (returns.std() + 1e-8)
        # d log N(a; W x, std) / dW = (eps / std) x^T
        grad = sum((adv[t][:, None] * noise[t]).T @ features[t] for t in range(a.steps))
        weights += a.lr * grad / (a.steps * n * a.std)
        history.append(np.mean(finished) if finished else np.nan)
        if it % 10 == 0 or it == a.iterations - 1:
            print(f"iteration {it}: mean episode return {history[-1]:.2f} "
                  f"({len(finished)} episodes)")
    first, last = np.nanmean(history[:5]), np.nanmean(history[-5:])
    print(f"mean episode return {first:.2f} -> {last:.2f}: "
          f"{'improved' if last > first else 'did not improve'}")


if __name__ == "__main__":
    main()
