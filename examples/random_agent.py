#!/usr/bin/env python3
"""Random actions in a surgym env: the Gymnasium loop, the safety cost, a rendered frame.

    PYTHONPATH=build/python /usr/bin/python3 examples/random_agent.py --env ColonNavSafe-v0
"""

from __future__ import annotations

import argparse
import time

import surgym


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Fixture-v0", help="env id (surgym.env_ids())")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--max-steps", type=int, default=200, help="the env's time limit")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frame", help="write the first frame as a .npy RGB array here")
    a = parser.parse_args()

    env = surgym.make(a.env, max_steps=a.max_steps, render_mode="rgb_array", width=128,
                      height=128)
    env.action_space.seed(a.seed)
    print(f"{a.env}: observation {env.observation_space}, action {env.action_space}")
    steps, start = 0, time.perf_counter()
    for episode in range(a.episodes):
        obs, info = env.reset(seed=a.seed + episode)
        if episode == 0 and a.frame:
            import numpy as np

            np.save(a.frame, env.render())
        episode_return = episode_cost = 0.0
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            episode_return += reward
            episode_cost += info["cost"]
            steps += 1
            done = terminated or truncated
        print(f"episode {episode + 1}: return {episode_return:.3f}, cost {episode_cost:.0f}, "
              f"{'terminated' if terminated else 'truncated'}")
    print(f"{steps / (time.perf_counter() - start):.0f} steps/s")
    env.close()


if __name__ == "__main__":
    main()
