"""Bad input gives Python exceptions with one-line messages, never a crash."""

from __future__ import annotations

import numpy as np
import pytest

import surgym


def test_unknown_env_id_names_it_and_the_registered_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown env id 'Nope-v0'; registered: .*Fixture-v0"):
        surgym.make("Nope-v0")
    with pytest.raises(ValueError, match="Nope-v0"):
        surgym.make_vec("Nope-v0", 2)


def test_unknown_argument_and_bad_value() -> None:
    with pytest.raises(ValueError, match=r"unknown argument 'bogus'; known arguments: obs,"):
        surgym.make("Fixture-v0", bogus=1)
    with pytest.raises(ValueError, match=r"bad value 'x' for 'num_balls': expected integer in"):
        surgym.make("Fixture-v0", num_balls="x")
    with pytest.raises(ValueError, match="env argument 'max_steps'"):
        surgym.make("Fixture-v0", max_steps=[1])
    with pytest.raises(ValueError, match="'num_balls' given twice"):
        surgym.make("Fixture-v0", num_balls=1, env_args={"num_balls": 2})


def fixture_pair() -> tuple:
    a, b = surgym.make("Fixture-v0"), surgym.make("Fixture-v0")
    a.reset(seed=1)
    b.reset(seed=1)
    return a, b


@pytest.mark.parametrize("action,match", [
    (np.zeros(3), r"shape \(3,\), expected \(2,\)"),
    (np.zeros((1, 2)), r"shape \(1, 2\), expected \(2,\)"),
    (np.array(["a", "b"]), "dtype <U1"),
    (np.array([2.0, 0.0]), r"action\[0\] = 2.0 is outside \[-1.0, 1.0\]"),
    (np.array([np.nan, 0.0]), r"action\[0\] = nan is NaN"),
])
def test_bad_box_action_raises_and_leaves_the_env_unchanged(action, match: str) -> None:
    env, reference = fixture_pair()
    env.step(np.zeros(2))
    reference.step(np.zeros(2))
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert env.step(np.full(2, 0.5))[0].tobytes() == reference.step(np.full(2, 0.5))[0].tobytes()


def test_bad_discrete_action() -> None:
    env = surgym.make("ColonNavSafe-v0", colon="S0", image_size=16)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[0\] = 5.0 is not in \{0, ..., 4\}"):
        env.step(5)
    with pytest.raises(ValueError, match="integer dtype"):
        env.step(1.0)
    with pytest.raises(ValueError, match=r"shape \(2,\), expected \(\)"):
        env.step(np.array([1, 2]))


def test_step_before_reset_and_after_the_end() -> None:
    env = surgym.make("Fixture-v0", max_steps=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    env.step(np.zeros(2))
    *_, truncated, _ = env.step(np.zeros(2))
    assert truncated
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset()
    env.step(np.zeros(2))


def test_bad_seed_and_options() -> None:
    env = surgym.make("Fixture-v0")
    with pytest.raises(ValueError, match="seed must be in"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="seed must be an int"):
        env.reset(seed=1.5)
    vec = surgym.make_vec("Fixture-v0", 2)
    with pytest.raises(ValueError, match="no reset options"):
        vec.reset(options={"x": 1})


def test_bad_vector_actions_move_no_env() -> None:
    vec = surgym.make_vec("Fixture-v0", 3)
    obs, _ = vec.reset(seed=0)
    before = obs.copy()
    with pytest.raises(ValueError, match=r"shape \(2, 2\), expected \(3, 2\)"):
        vec.step(np.zeros((2, 2)))
    bad = np.zeros((3, 2))
    bad[2, 1] = 7
    with pytest.raises(ValueError, match=r"env 2: action\[1\] = 7.0 is outside"):
        vec.step(bad)
    assert np.array_equal(vec._obs, before)
    with pytest.raises(ValueError, match="num_envs must be an int >= 1"):
        surgym.make_vec("Fixture-v0", 0)
    with pytest.raises(ValueError, match="num_threads must be in"):
        surgym.make_vec("Fixture-v0", 2, threads=5)


def test_render_errors() -> None:
    with pytest.raises(ValueError, match="render_mode must be"):
        surgym.make("Fixture-v0", render_mode="human")
    with pytest.raises(ValueError, match="has no camera 'front'; it has: top, side"):
        surgym.make("Fixture-v0", render_mode="rgb_array", camera="front")
    env = surgym.make("Fixture-v0", render_mode="rgb_array")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="has no camera 'front'"):
        env.render(camera="front")
    with pytest.raises(ValueError, match="width and height must be >= 1"):
        env.render(width=0)


def test_closed_env_raises() -> None:
    env = surgym.make("Fixture-v0")
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=0)
