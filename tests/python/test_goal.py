"""compute_reward: its Python side (shapes, info forms) over a stand-in for a goal env's core,
and the step's own reward on every registered goal env (none on this branch: the Panda family's
are on another)."""

from __future__ import annotations

import numpy as np
import pytest

import surgym
from surgym import spaces


class FakeGoalCore:
    """Rewards -|achieved - desired| - info[0], as a goal env's C++ compute_reward would."""

    def compute_reward(self, achieved: np.ndarray, desired: np.ndarray,
                       info: np.ndarray) -> np.ndarray:
        assert achieved.ndim == 2 and desired.shape == achieved.shape
        assert info.shape == (len(achieved), 2)
        return -np.linalg.norm(achieved - desired, axis=1) - info[:, 0]


def goal_env() -> surgym.SurgymGoalEnv:
    env = surgym.SurgymGoalEnv.__new__(surgym.SurgymGoalEnv)
    env._core = FakeGoalCore()
    env.info_fields = ["penalty", "other"]
    env.observation_space = spaces.Dict({
        "observation": spaces.Box(-1, 1, (4,)),
        "achieved_goal": spaces.Box(-1, 1, (3,)),
        "desired_goal": spaces.Box(-1, 1, (3,))})
    return env


def test_one_transition_gives_a_float() -> None:
    env = goal_env()
    r = env.compute_reward(np.zeros(3), np.array([3.0, 4.0, 0.0]), {"penalty": 1.0, "other": 0})
    assert r == -6.0 and isinstance(r, float)


def test_a_batch_with_each_info_form() -> None:
    env = goal_env()
    achieved = np.zeros((2, 5, 3))
    desired = np.ones((2, 5, 3))
    penalty = np.arange(10.0).reshape(2, 5)
    expected = -np.sqrt(3) - penalty
    as_dict = env.compute_reward(achieved, desired, {"penalty": penalty.ravel(), "other": 0})
    dicts = np.array([{"penalty": p, "other": 0.0} for p in penalty.ravel()]).reshape(2, 5)
    as_dicts = env.compute_reward(achieved, desired, dicts)
    rows = np.stack([penalty.ravel(), np.zeros(10)], axis=1)
    as_rows = env.compute_reward(achieved, desired, rows)
    for r in (as_dict, as_dicts, as_rows):
        assert r.shape == (2, 5) and np.allclose(r, expected)


def test_bad_goal_inputs() -> None:
    env = goal_env()
    with pytest.raises(ValueError, match="achieved_goal has shape"):
        env.compute_reward(np.zeros(3), np.zeros(2), {"penalty": 0, "other": 0})
    with pytest.raises(ValueError, match="info has no field 'other'"):
        env.compute_reward(np.zeros(3), np.zeros(3), {"penalty": 0})
    with pytest.raises(ValueError, match="3 info dicts for 2 goals"):
        env.compute_reward(np.zeros((2, 3)), np.zeros((2, 3)), [{"penalty": 0, "other": 0}] * 3)


def test_plain_envs_have_no_compute_reward() -> None:
    env = surgym.make("Fixture-v0")
    assert not isinstance(env, surgym.SurgymGoalEnv)
    assert not hasattr(env, "compute_reward")
    with pytest.raises(RuntimeError, match="is not a goal env"):
        env._core.compute_reward(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 3)))


def goal_env_ids() -> list[str]:
    from conftest import quick_args

    return [i for i in surgym.env_ids()
            if isinstance(surgym.make(i, **quick_args(i)), surgym.SurgymGoalEnv)]


@pytest.mark.parametrize("env_id", goal_env_ids())
def test_compute_reward_gives_the_step_reward(env_id: str) -> None:
    from conftest import quick_args

    env = surgym.make(env_id, **quick_args(env_id))
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    achieved, desired, infos, rewards = [], [], [], []
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
        # The observation's goals are float32: the reward from them agrees to that precision.
        assert env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == \
            pytest.approx(reward, abs=1e-4)
        if terminated or truncated:
            obs, _ = env.reset()
    batch = env.compute_reward(np.stack(achieved), np.stack(desired), infos)
    assert batch.shape == (20,) and np.allclose(batch, rewards, atol=1e-4)
