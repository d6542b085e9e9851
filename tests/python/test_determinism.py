"""Seeding and bitwise agreement with the C++ core."""

from __future__ import annotations

import numpy as np
import pytest

import surgym
from surgym import _surgym


def rollout(env, seed: int, actions: np.ndarray) -> tuple[list, list, list]:
    """obs bytes, rewards and infos of the Python API over `actions`, as _surgym.rollout runs
    them (an unseeded reset after each ended episode)."""
    env.reset(seed=seed)
    obs_out, rewards, infos = [], [], []
    over = False
    for a in actions:
        if over:
            env.reset()
        obs, reward, terminated, truncated, info = env.step(a)
        over = terminated or truncated
        obs_out.append(np.ascontiguousarray(obs).tobytes())
        rewards.append(reward)
        infos.append([info[f] for f in env.info_fields])
    return obs_out, rewards, infos


CASES = [
    ("Fixture-v0", {"max_steps": "30", "num_balls": "3"}),
    ("ColonNavSafe-v0", {"colon": "S0", "image_size": "16", "max_steps": "40"}),
    ("ColonNav-v0", {"colon": "S0", "image_size": "16", "max_steps": "40"}),
]


@pytest.mark.parametrize("env_id,args", CASES)
def test_python_rollout_equals_the_cpp_rollout_bitwise(env_id: str, args: dict) -> None:
    env = surgym.make(env_id, **args)
    env.action_space.seed(5)
    actions = np.stack([np.asarray(env.action_space.sample()) for _ in range(70)])
    obs, rewards, infos = rollout(env, 11, actions)
    c_obs, c_rewards, c_costs, c_term, c_trunc, c_infos = _surgym.rollout(
        env_id, args, 11, actions.reshape(len(actions), -1).astype(np.float64))
    assert obs == [row.tobytes() for row in c_obs]
    assert np.array_equal(np.array(rewards), c_rewards)
    assert np.array_equal(np.array(infos), c_infos)
    assert c_term.any() or c_trunc.any(), "the rollout should cross an episode end"


def test_same_seed_same_episode_and_none_continues_the_stream() -> None:
    env = surgym.make("Fixture-v0")
    a, _ = env.reset(seed=42)
    b, _ = env.reset(seed=42)
    c, _ = env.reset()
    d, _ = env.reset(seed=43)
    assert a.tobytes() == b.tobytes()
    assert c.tobytes() != a.tobytes() and d.tobytes() != a.tobytes()
    fresh = surgym.make("Fixture-v0")
    fresh.reset(seed=42)
    again, _ = fresh.reset()
    assert again.tobytes() == c.tobytes()


def test_an_env_never_seeded_starts_from_seed_zero() -> None:
    unseeded, _ = surgym.make("Fixture-v0").reset()
    zero, _ = surgym.make("Fixture-v0").reset(seed=0)
    assert unseeded.tobytes() == zero.tobytes()


def vector_trace(threads: int, steps: int = 60) -> list[bytes]:
    vec = surgym.make_vec("Fixture-v0", 4, threads=threads, max_steps=13, num_balls=2)
    vec.action_space.seed(1)
    obs, _ = vec.reset(seed=9)
    trace = [obs.tobytes()]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
        trace += [obs.tobytes(), reward.tobytes(), terminated.tobytes(), info["cost"].tobytes()]
        if "final_obs" in info:
            trace += [o.tobytes() for o in info["final_obs"] if o is not None]
    vec.close()
    return trace


def test_vector_results_are_bitwise_identical_for_any_thread_count() -> None:
    one = vector_trace(1)
    assert vector_trace(2) == one
    assert vector_trace(4) == one
