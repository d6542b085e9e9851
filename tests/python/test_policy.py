"""Policy.load: a checkpoint from Python acts as `surgym eval` does."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import surgym
from conftest import run_cli


def eval_step_log(checkpoint: Path, tmp_path: Path, episodes: int) -> list[dict[str, str]]:
    log = tmp_path / "steps.csv"
    run_cli("eval", "--checkpoint", str(checkpoint), "--episodes", str(episodes),
            "--step-log", str(log))
    with open(log) as f:
        return list(csv.DictReader(f))


def python_rollout(policy: surgym.Policy, episodes: int) -> list[tuple[int, np.ndarray, float]]:
    """(seed, action, reward) per step: eval's loop (episode k seeded k, the policy reset
    after each env reset), through the Python API."""
    env = surgym.make(policy.env_id, **policy.env_args)
    rows = []
    for k in range(episodes):
        obs, _ = env.reset(seed=k)
        policy.reset()
        over = False
        while not over:
            action = policy.act(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            rows.append((k, np.atleast_1d(action), reward))
            over = terminated or truncated
    return rows


@pytest.mark.parametrize("which", ["fixture_checkpoint", "lstm_checkpoint", "dict_checkpoint"])
def test_actions_equal_eval_actions(which: str, request: pytest.FixtureRequest,
                                    tmp_path: Path) -> None:
    checkpoint = request.getfixturevalue(which)
    policy = surgym.Policy.load(checkpoint)
    assert policy.recurrent == (which == "lstm_checkpoint")
    logged = eval_step_log(checkpoint, tmp_path, episodes=2)
    ours = python_rollout(policy, episodes=2)
    assert len(ours) == len(logged)
    width = len(ours[0][1])
    for (seed, action, reward), row in zip(ours, logged):
        assert int(row["seed"]) == seed
        cpp = np.array([float(row[f"action_{j}"]) for j in range(width)])
        # The log writes 9 significant digits: a float32 network output exactly, so the
        # actions compare exactly as float32 (Box bounds are exact too).
        assert np.array_equal(cpp.astype(np.float32), action.astype(np.float32))
        assert float(row["reward"]) == pytest.approx(reward, rel=1e-8, abs=1e-12)


def test_batched_act_equals_single_act(fixture_checkpoint: Path) -> None:
    policy = surgym.Policy.load(fixture_checkpoint)
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, size=(5, 6)).astype(np.float32)
    batch = policy.act(obs)
    assert batch.shape == (5, 2) and batch.dtype == np.float64
    for i in range(5):
        # The matrix product's kernel depends on the batch size: rows agree to rounding.
        assert np.allclose(policy.act(obs[i]), batch[i], rtol=1e-5, atol=1e-6)
    sampled = surgym.Policy.load(fixture_checkpoint, seed=3).act(obs, deterministic=False)
    again = surgym.Policy.load(fixture_checkpoint, seed=3).act(obs, deterministic=False)
    assert np.array_equal(sampled, again) and not np.array_equal(sampled, batch)
    assert policy.action_space.contains(batch[0].astype(np.float32))


def test_policy_acts_on_a_dict_batch_of_a_vector_env(dict_checkpoint: Path) -> None:
    policy = surgym.Policy.load(dict_checkpoint)
    vec = surgym.make_vec(policy.env_id, 3, **policy.env_args)
    obs, _ = vec.reset(seed=0)
    actions = policy.act(obs)
    assert actions.shape == (3,) and actions.dtype == np.int64
    single = surgym.make(policy.env_id, **policy.env_args)
    one, _ = single.reset(seed=1)
    assert policy.act(one).shape == () and vec.action_space.contains(actions)
    vec.step(actions)


def test_policy_acts_on_a_vector_env_batch(lstm_checkpoint: Path) -> None:
    policy = surgym.Policy.load(lstm_checkpoint)
    vec = surgym.make_vec(policy.env_id, 2, **policy.env_args)
    obs, _ = vec.reset(seed=0)
    actions = policy.act(obs)
    assert actions.shape == (2, 3) and actions.dtype == np.int64
    vec.step(actions)


def test_metadata(fixture_checkpoint: Path) -> None:
    policy = surgym.Policy.load(fixture_checkpoint)
    assert policy.env_id == "Fixture-v0" and policy.env_args == {"max_steps": "40"}
    assert policy.global_step == 512
    assert policy.observation_space.shape == (6,)


def test_bad_checkpoints(tmp_path: Path, fixture_checkpoint: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        surgym.Policy.load(tmp_path / "missing.ckpt")
    damaged = tmp_path / "damaged.ckpt"
    data = fixture_checkpoint.read_bytes()
    damaged.write_bytes(data[: len(data) // 2])
    with pytest.raises(surgym.CheckpointError):
        surgym.Policy.load(damaged)
    garbage = tmp_path / "garbage.ckpt"
    garbage.write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError):
        surgym.Policy.load(garbage)
    policy = surgym.Policy.load(fixture_checkpoint)
    with pytest.raises(ValueError, match=r"shape \(7,\), expected \(6,\)"):
        policy.act(np.zeros(7, dtype=np.float32))
