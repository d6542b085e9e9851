"""The built-in spaces used when Gymnasium is absent (tested whether or not it is)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from surgym import _fallback_spaces as fs


def test_box() -> None:
    box = fs.Box(-1.0, 1.0, (2, 3), np.float32, seed=4)
    assert box.shape == (2, 3) and box.dtype == np.float32
    assert box.low.shape == (2, 3) and box.high.dtype == np.float32
    x = box.sample()
    assert x.dtype == np.float32 and box.contains(x) and x in box
    assert not box.contains(np.full((2, 3), 2, dtype=np.float32))
    assert not box.contains(np.zeros(6, dtype=np.float32))
    assert not box.contains(np.zeros((2, 3), dtype=np.float64))  # float64 cannot cast down
    assert repr(box) == "Box(-1.0, 1.0, (2, 3), float32)"
    box.seed(9)
    a = box.sample()
    box.seed(9)
    assert np.array_equal(a, box.sample())
    unbounded = fs.Box(np.array([-np.inf, 0]), np.array([np.inf, np.inf]), dtype=np.float32)
    assert not unbounded.is_bounded() and unbounded.is_bounded("below") is False
    s = unbounded.sample()
    assert np.isfinite(s).all() and s[1] >= 0
    pixels = fs.Box(0, 255, (4, 4, 3), np.uint8, seed=0)
    p = pixels.sample()
    assert p.dtype == np.uint8 and pixels.contains(p)


def test_discrete_and_multi_discrete() -> None:
    d = fs.Discrete(5, seed=0)
    assert d.n == 5 and d.shape == () and d.dtype == np.int64
    assert all(d.contains(d.sample()) for _ in range(20))
    assert d.contains(4) and not d.contains(5) and not d.contains(1.0) and not d.contains(True)
    md = fs.MultiDiscrete([3, 2], seed=0)
    assert md.shape == (2,) and list(md.nvec) == [3, 2]
    assert md.contains(md.sample()) and not md.contains(np.array([3, 0]))
    assert repr(d) == "Discrete(5)"


def test_dict() -> None:
    space = fs.Dict({"a": fs.Box(0, 1, (2,)), "b": fs.Discrete(3)}, seed=1)
    assert list(space) == ["a", "b"] and space["b"].n == 3 and len(space) == 2
    x = space.sample()
    assert space.contains(x)
    assert not space.contains({"a": x["a"]})
    space.seed(2)
    y = space.sample()
    space.seed(2)
    assert np.array_equal(y["a"], space.sample()["a"])


def test_batch_space() -> None:
    assert fs.batch_space(fs.Box(-1, 1, (2,)), 3).shape == (3, 2)
    batched = fs.batch_space(fs.Discrete(5), 4)
    assert isinstance(batched, fs.MultiDiscrete) and list(batched.nvec) == [5] * 4
    assert fs.batch_space(fs.MultiDiscrete([3, 3]), 2).shape == (2, 2)
    d = fs.batch_space(fs.Dict({"x": fs.Box(0, 1, (3,))}), 2)
    assert d["x"].shape == (2, 3)


def test_fallback_is_used_without_gymnasium() -> None:
    # SURGYM_NO_GYMNASIUM=1 forces the fallback, as on a machine without Gymnasium.
    code = ("import surgym, numpy as np; assert not surgym.HAVE_GYMNASIUM; "
            "e = surgym.make('Fixture-v0'); o, _ = e.reset(seed=0); "
            "assert type(e.action_space).__module__ == 'surgym._fallback_spaces'; "
            "assert e.observation_space.contains(o); "
            "v = surgym.make_vec('Fixture-v0', 2); assert v.action_space.shape == (2, 2)")
    env = dict(os.environ, SURGYM_NO_GYMNASIUM="1")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
