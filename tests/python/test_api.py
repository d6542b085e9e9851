"""The Gymnasium API of every registered env: spaces, shapes, dtypes, info, spec, render."""

from __future__ import annotations

import numpy as np
import pytest

import surgym
from conftest import quick_args

ENV_IDS = surgym.env_ids()


def test_every_shipped_env_is_listed() -> None:
    assert {"Fixture-v0", "ColonNav-v0", "ColonNavSafe-v0"} <= set(ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_and_step_shapes_and_dtypes(env_id: str) -> None:
    env = surgym.make(env_id, **quick_args(env_id))
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    spaces = (env.observation_space.spaces if isinstance(obs, dict)
              else {None: env.observation_space})
    for name, space in spaces.items():
        part = obs if name is None else obs[name]
        assert part.shape == space.shape and part.dtype == space.dtype
    assert set(info) == set(env.info_fields)
    for _ in range(5):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.observation_space.contains(obs)
        assert isinstance(reward, float)
        assert isinstance(terminated, bool) and isinstance(truncated, bool)
        assert isinstance(info["cost"], float)
        assert set(info) == set(env.info_fields) | {"cost"}
        if terminated or truncated:
            env.reset()
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spec_and_metadata(env_id: str) -> None:
    env = surgym.make(env_id, **quick_args(env_id))
    assert env.spec.id == env_id
    assert env.spec.max_episode_steps > 0
    assert env.spec.kwargs == quick_args(env_id)
    assert env.metadata["render_modes"] == ["rgb_array"]
    assert env.metadata["render_fps"] > 0
    assert env.unwrapped is env


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_gives_an_rgb_frame_per_camera(env_id: str) -> None:
    env = surgym.make(env_id, render_mode="rgb_array", width=64, height=48, **quick_args(env_id))
    env.reset(seed=0)
    for camera in env.cameras:
        frame = env.render(camera=camera)
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
        assert frame.std() > 0, f"{env_id} camera {camera} drew a blank frame"
    assert env.render(width=32, height=32).shape == (32, 32, 3)


def test_render_without_render_mode_warns_and_returns_none() -> None:
    env = surgym.make("Fixture-v0")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_box_spaces_carry_bounds_and_dtype() -> None:
    env = surgym.make("Fixture-v0")
    assert isinstance(env.action_space, surgym.spaces.Box)
    assert env.action_space.shape == (2,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert env.observation_space.shape == (6,)
    assert np.isinf(env.observation_space.high[2])
    pixels = surgym.make("Fixture-v0", obs="pixels", image_size=16)
    assert pixels.observation_space.dtype == np.uint8
    assert pixels.observation_space.shape == (16, 16, 3)
    obs, _ = pixels.reset(seed=1)
    assert obs.dtype == np.uint8 and obs.shape == (16, 16, 3)


def test_discrete_and_multi_discrete_actions() -> None:
    safe = surgym.make("ColonNavSafe-v0", colon="S0", image_size=16)
    assert isinstance(safe.action_space, surgym.spaces.Discrete) and safe.action_space.n == 5
    safe.reset(seed=0)
    safe.step(2)
    safe.step(np.int64(4))
    nav = surgym.make("ColonNav-v0", colon="S0", image_size=16)
    assert isinstance(nav.action_space, surgym.spaces.MultiDiscrete)
    assert list(nav.action_space.nvec) == [3, 3, 3]
    nav.reset(seed=0)
    nav.step(np.array([1, 2, 0]))


def test_dict_observations() -> None:
    env = surgym.make("ColonNavSafe-v0", colon="S0", image_size=16, critic_state=True)
    assert isinstance(env.observation_space, surgym.spaces.Dict)
    assert list(env.observation_space.spaces)[-1] == "critic_state"
    obs, _ = env.reset(seed=0)
    assert set(obs) == set(env.observation_space.spaces)
    assert env.observation_space.contains(obs)
    for name, space in env.observation_space.spaces.items():
        assert obs[name].shape == space.shape and obs[name].dtype == space.dtype
    obs2, *_ = env.step(0)
    assert env.observation_space.contains(obs2)


def test_observations_are_the_callers_to_keep() -> None:
    env = surgym.make("Fixture-v0")
    first, _ = env.reset(seed=0)
    kept = first.copy()
    env.step(np.ones(2, dtype=np.float32))
    assert np.array_equal(first, kept)
    first[0] = 99  # writable, and writing it does not touch the env
    second, *_ = env.step(np.ones(2))
    assert second[0] != 99


def test_safety_step_wrapper_returns_the_cost_beside_the_reward() -> None:
    env = surgym.wrappers.SafetyStep(surgym.make("ColonNavSafe-v0", colon="S0", image_size=16))
    env.reset(seed=0)
    obs, reward, cost, terminated, truncated, info = env.step(0)
    assert cost == info["cost"] and isinstance(reward, float)
    assert env.action_space.n == 5 and env.unwrapped.spec.id == "ColonNavSafe-v0"


def test_env_args_are_typed_python_values() -> None:
    env = surgym.make("Fixture-v0", num_balls=2, goal_radius=0.25, lens=False)
    assert env.spec.kwargs == {"num_balls": "2", "goal_radius": "0.25", "lens": "false"}
    same = surgym.make("Fixture-v0", env_args={"num_balls": 2}, goal_radius=0.25, lens=False)
    assert same.spec.kwargs == env.spec.kwargs


def test_describe_lists_arguments() -> None:
    d = surgym.describe("Fixture-v0")
    assert "point mass" in d["summary"]
    assert {"name": "num_balls", "default": "0", "allowed": "integer in [0, 500]",
            "doc": "free balls (physics load)"} in d["arguments"]


@pytest.mark.skipif(not surgym.HAVE_GYMNASIUM, reason="Gymnasium is not installed")
def test_gymnasium_types_when_gymnasium_is_importable() -> None:
    import gymnasium

    env = surgym.make("Fixture-v0")
    assert isinstance(env, gymnasium.Env)
    assert isinstance(env.action_space, gymnasium.spaces.Box)
    vec = surgym.make_vec("Fixture-v0", 2)
    assert isinstance(vec, gymnasium.vector.VectorEnv)
