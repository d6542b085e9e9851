#!/usr/bin/env python3
"""The Python API's speed: steps/s of surgym.make_vec(ENV, 8) stepped from Python against the
same C++ VectorEnv stepped by a C++ loop (the module's VectorEnv.time_steps), in one process,
rounds interleaved so machine noise affects both alike. ratio = Python steps/s / C++ steps/s,
the median over the rounds of each round's pair (a shared machine's load moves both sides of a
pair alike, and the median drops the rounds it did not). Run by `surgym bench python`, which
sets PYTHONPATH; prints one JSON object as its last line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

import surgym
from surgym import _surgym

CASES = [("ColonNavSafe-v0", {}), ("Fixture-v0", {"num_balls": 8})]
NUM_ENVS = 8
ACTION_BATCHES = 64  # distinct action batches, cycled through by both loops


def bench_case(env_id: str, args: dict, threads: int, rounds: int, seconds: float) -> dict:
    vec = surgym.make_vec(env_id, NUM_ENVS, threads=threads, **args)
    core = _surgym.VectorEnv(env_id, surgym._args.env_args(args), NUM_ENVS, threads)
    vec.action_space.seed(0)
    actions = [np.asarray(vec.action_space.sample()) for _ in range(ACTION_BATCHES)]
    as_doubles = np.stack(actions).astype(np.float64)
    vec.reset(seed=0)
    core.reset([0])

    def python_steps(steps: int) -> float:
        step = vec.step
        start = time.perf_counter()
        for t in range(steps):
            step(actions[t % ACTION_BATCHES])
        return time.perf_counter() - start

    # Steps per round: about `seconds` of stepping, from a short probe of each.
    probe = max(python_steps(20), core.time_steps(as_doubles, 20)) / 20
    steps = max(20, int(seconds / probe))
    py_rates, cpp_rates = [], []
    for r in range(rounds):
        # Alternate which goes first, so neither always follows the other.
        order = (0, 1) if r % 2 == 0 else (1, 0)
        for which in order:
            if which == 0:
                py_rates.append(steps * NUM_ENVS / python_steps(steps))
            else:
                cpp_rates.append(steps * NUM_ENVS / core.time_steps(as_doubles, steps))
    vec.close()
    core.close()
    ratios = [p / c for p, c in zip(py_rates, cpp_rates)]
    return {"env": env_id, "env_args": {k: str(v) for k, v in args.items()},
            "num_envs": NUM_ENVS, "threads": threads, "rounds": rounds,
            "steps_per_round": steps, "python_steps_per_s": statistics.median(py_rates),
            "cpp_steps_per_s": statistics.median(cpp_rates),
            "ratio": statistics.median(ratios), "ratio_min": min(ratios),
            "ratio_max": max(ratios), "python_rounds": py_rates, "cpp_rounds": cpp_rates}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2, help="C++ worker threads per env pool")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--seconds", type=float, default=0.4, help="stepping per round and side")
    parser.add_argument("--quick", action="store_true", help="a smoke run, not a measurement")
    a = parser.parse_args()
    if a.quick:
        a.rounds, a.seconds = 2, 0.05
    cases = [bench_case(env_id, args, a.threads, a.rounds, a.seconds) for env_id, args in CASES]
    print(json.dumps({"name": "python", "ratio": min(c["ratio"] for c in cases),
                      "cases": cases}))


if __name__ == "__main__":
    main()
