"""make_vec: Gymnasium 1.x vector semantics, same-step autoreset, zero-copy views, the GIL."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import surgym
from surgym import _surgym


def test_batched_spaces_and_metadata() -> None:
    vec = surgym.make_vec("Fixture-v0", 3, threads=2)
    assert vec.num_envs == 3
    assert vec.single_observation_space.shape == (6,)
    assert vec.observation_space.shape == (3, 6)
    assert vec.single_action_space.shape == (2,) and vec.action_space.shape == (3, 2)
    assert vec.metadata["autoreset_mode"] == surgym.AutoresetMode.SAME_STEP
    assert surgym.AutoresetMode.SAME_STEP.value == "SameStep"
    obs, info = vec.reset(seed=0)
    assert obs.shape == (3, 6) and obs.dtype == np.float32
    assert vec.observation_space.contains(obs)
    assert info["distance"].shape == (3,) and info["_distance"].all()
    safe = surgym.make_vec("ColonNavSafe-v0", 2, colon="S0", image_size=16)
    assert safe.action_space.shape == (2,)
    assert list(safe.action_space.nvec) == [5, 5]
    obs, _ = safe.reset(seed=0)
    _, reward, terminated, truncated, info = safe.step(np.array([0, 4]))
    assert reward.shape == (2,) and reward.dtype == np.float64
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    assert info["cost"].shape == (2,) and info["_cost"].all()


def test_same_step_autoreset_matches_independent_envs() -> None:
    n, args = 3, {"max_steps": 7, "num_balls": 1}
    vec = surgym.make_vec("Fixture-v0", n, threads=2, **args)
    singles = [surgym.make("Fixture-v0", **args) for _ in range(n)]
    obs, _ = vec.reset(seed=20)
    for i, env in enumerate(singles):
        first, _ = env.reset(seed=20 + i)
        assert first.tobytes() == obs[i].tobytes()
    rng = np.random.default_rng(0)
    ended_steps = 0
    for t in range(30):
        actions = rng.uniform(-1, 1, size=(n, 2))
        obs, reward, terminated, truncated, info = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, term, trunc, inf = env.step(actions[i])
            assert r == reward[i] and term == terminated[i] and trunc == truncated[i]
            assert inf["cost"] == info["cost"][i]
            if term or trunc:
                ended_steps += 1
                assert info["_final_obs"][i] and info["_final_info"][i]
                assert info["final_obs"][i].tobytes() == o.tobytes()
                for name in env.info_fields:
                    assert info["final_info"][name][i] == inf[name]
                    assert info["final_info"]["_" + name][i]
                assert info["final_info"]["cost"][i] == inf["cost"]
                o, inf = env.reset()  # what the vector env's autoreset did, unseeded
            else:
                assert "final_obs" not in info or info["final_obs"][i] is None
                assert "final_obs" not in info or not info["_final_obs"][i]
            assert o.tobytes() == obs[i].tobytes()
            for name in env.info_fields:
                assert inf[name] == info[name][i]
    assert ended_steps >= 3 * 4


def test_per_env_seeds() -> None:
    vec = surgym.make_vec("Fixture-v0", 2)
    obs, _ = vec.reset(seed=[5, 7])
    a = surgym.make("Fixture-v0").reset(seed=5)[0]
    b = surgym.make("Fixture-v0").reset(seed=7)[0]
    assert obs[0].tobytes() == a.tobytes() and obs[1].tobytes() == b.tobytes()
    obs, _ = vec.reset(seed=5)
    assert obs[0].tobytes() == a.tobytes()
    with pytest.raises(ValueError, match="3 seeds for 2 envs"):
        vec.reset(seed=[1, 2, 3])


def test_observations_are_views_of_the_cpp_batch_no_copy() -> None:
    vec = surgym.make_vec("Fixture-v0", 4, threads=2)
    obs0, _ = vec.reset(seed=0)
    obs1, reward1, *_ = vec.step(np.zeros((4, 2)))
    obs2, reward2, *_ = vec.step(np.zeros((4, 2)))
    assert obs1 is obs2 and obs0 is obs1 and reward1 is reward2
    assert np.shares_memory(obs1, vec._core.observations)
    assert not obs1.flags.writeable
    with pytest.raises(ValueError):
        obs1[0, 0] = 1.0


def test_copy_true_gives_fresh_arrays() -> None:
    vec = surgym.make_vec("Fixture-v0", 2, copy=True)
    obs0, _ = vec.reset(seed=0)
    kept = obs0.copy()
    obs1, reward, *_ = vec.step(np.ones((2, 2)))
    assert obs1 is not obs0 and np.array_equal(obs0, kept)
    assert not np.shares_memory(obs1, vec._core.observations)


def test_dict_observations_are_views_per_entry() -> None:
    vec = surgym.make_vec("ColonNavSafe-v0", 2, colon="S0", image_size=16, critic_state=True)
    obs, _ = vec.reset(seed=3)
    single = surgym.make("ColonNavSafe-v0", colon="S0", image_size=16, critic_state=True)
    one, _ = single.reset(seed=4)
    for name, space in vec.single_observation_space.spaces.items():
        assert obs[name].shape == (2, *space.shape)
        assert obs[name][1].tobytes() == one[name].tobytes()
        assert np.shares_memory(obs[name], vec._core.observations)


def test_the_gil_is_released_while_the_workers_step() -> None:
    # Heavy steps (many balls, many physics steps) while another thread wakes every
    # millisecond: it runs during a step only if the step released the GIL. Holding it, the
    # other thread would run about once per step (when Python code resumes between steps).
    vec = surgym.make_vec("Fixture-v0", 1, threads=1, num_balls=60, frame_skip=100)
    vec.reset(seed=0)
    ticks, stop = [0], threading.Event()

    def tick() -> None:
        while not stop.is_set():
            time.sleep(0.001)
            ticks[0] += 1

    thread = threading.Thread(target=tick)
    thread.start()
    try:
        time.sleep(0.01)
        before, steps = ticks[0], 0
        start = time.perf_counter()
        while time.perf_counter() - start < 0.3:
            vec.step(np.zeros((1, 2)))
            steps += 1
        elapsed = time.perf_counter() - start
        during = ticks[0] - before
    finally:
        stop.set()
        thread.join()
    assert elapsed / steps > 0.004, f"steps of {elapsed / steps * 1000:.1f} ms: too quick to tell"
    assert during >= 2.5 * steps, f"the other thread ran {during} times in {steps} steps"


def test_close_then_use_raises_and_kept_arrays_stay_valid() -> None:
    vec = surgym.make_vec("Fixture-v0", 2)
    obs, info = vec.reset(seed=0)
    expected = obs.copy()
    vec.close()
    del vec
    assert np.array_equal(obs, expected) and info["distance"].shape == (2,)
    vec = surgym.make_vec("Fixture-v0", 2)
    vec.reset(seed=0)
    vec.close()
    vec.close()
    with pytest.raises(RuntimeError, match="closed"):
        vec.step(np.zeros((2, 2)))


def test_cpp_baseline_timer_steps_the_same_env() -> None:
    core = _surgym.VectorEnv("Fixture-v0", {}, 2, 1)
    core.reset([0])
    assert core.time_steps(np.zeros((1, 2, 2)), 10) > 0
