"""Minimal spaces for machines without Gymnasium (Debian ships none).

They have the attributes and methods of ``gymnasium.spaces`` that users of surgym's envs read:
``shape``, ``dtype``, ``low``, ``high``, ``n``, ``nvec``, ``spaces``, ``sample``, ``contains``
and ``seed``. Sampling draws from the space's own ``numpy.random.Generator``, seeded with
``seed()`` (unseeded: from the operating system's entropy, as in Gymnasium).
"""

from __future__ import annotations

from typing import Any, Iterator, Mapping, Sequence

import numpy as np


class Space:
    """A set of values with a shape and a dtype, and a random generator to sample it."""

    def __init__(self, shape: tuple[int, ...] | None, dtype: Any, seed: int | None = None):
        self._shape = None if shape is None else tuple(int(s) for s in shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self._np_random: np.random.Generator | None = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self) -> tuple[int, ...] | None:
        """The shape of one element."""
        return self._shape

    @property
    def np_random(self) -> np.random.Generator:
        """The generator ``sample`` draws from (seeded from entropy on first use)."""
        if self._np_random is None:
            self.seed()
        assert self._np_random is not None
        return self._np_random

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Reseeds the sampling generator; returns the seeds used."""
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self) -> Any:
        """A random element."""
        raise NotImplementedError

    def contains(self, x: Any) -> bool:
        """Whether ``x`` is an element."""
        raise NotImplementedError

    def __contains__(self, x: Any) -> bool:
        return self.contains(x)


class Box(Space):
    """Arrays of ``shape`` with each element in [low, high]."""

    def __init__(self, low: Any, high: Any, shape: Sequence[int] | None = None,
                 dtype: Any = np.float32, seed: int | None = None):
        dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low) if np.ndim(low) else np.shape(high)
        shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=np.float64), shape).astype(dtype)
        self.high = np.broadcast_to(np.asarray(high, dtype=np.float64), shape).astype(dtype)
        super().__init__(shape, dtype, seed)

    def is_bounded(self, manner: str = "both") -> bool:
        """Whether every element is bounded "below", "above" or on "both" sides."""
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError(f"manner must be 'both', 'below' or 'above', got {manner!r}")

    def sample(self) -> np.ndarray:
        """Uniform where bounded, normal where unbounded, shifted exponential where half so."""
        rng = self.np_random
        low = self.low.astype(np.float64)
        high = self.high.astype(np.float64)
        if self.dtype.kind in "iu":
            return rng.integers(low, high, endpoint=True, size=self.shape).astype(self.dtype)
        out = np.empty(self.shape, dtype=np.float64)
        lo, hi = np.isfinite(low), np.isfinite(high)
        both, none = lo & hi, ~lo & ~hi
        out[both] = rng.uniform(low[both], high[both])
        out[none] = rng.normal(size=int(none.sum()))
        out[lo & ~hi] = low[lo & ~hi] + rng.exponential(size=int((lo & ~hi).sum()))
        out[~lo & hi] = high[~lo & hi] - rng.exponential(size=int((~lo & hi).sum()))
        return out.astype(self.dtype)

    def contains(self, x: Any) -> bool:
        x = np.asarray(x)
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                    and np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self) -> str:
        def bound(b: np.ndarray) -> str:
            return str(b.flat[0]) if b.size and np.all(b == b.flat[0]) else str(b)
        return f"Box({bound(self.low)}, {bound(self.high)}, {self.shape}, {self.dtype})"

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Box) and self.shape == other.shape
                and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))


class Discrete(Space):
    """Integers {start, ..., start + n - 1}."""

    def __init__(self, n: int, seed: int | None = None, start: int = 0):
        self.n = np.int64(n)
        self.start = np.int64(start)
        super().__init__((), np.int64, seed)

    def sample(self) -> np.int64:
        return np.int64(self.start + self.np_random.integers(self.n))

    def contains(self, x: Any) -> bool:
        if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
            value = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "iu":
            value = int(x)
        else:
            return False
        return bool(self.start <= value < self.start + self.n)

    def __repr__(self) -> str:
        if self.start == 0:
            return f"Discrete({self.n})"
        return f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Discrete) and self.n == other.n and self.start == other.start


class MultiDiscrete(Space):
    """Integer arrays with element j in {0, ..., nvec[j] - 1}."""

    def __init__(self, nvec: Any, dtype: Any = np.int64, seed: int | None = None):
        self.nvec = np.asarray(nvec, dtype=dtype)
        super().__init__(self.nvec.shape, dtype, seed)

    def sample(self) -> np.ndarray:
        return (self.np_random.random(self.nvec.shape) * self.nvec).astype(self.dtype)

    def contains(self, x: Any) -> bool:
        x = np.asarray(x)
        return bool(x.shape == self.shape and x.dtype.kind in "iu"
                    and np.all(x >= 0) and np.all(x < self.nvec))

    def __repr__(self) -> str:
        return f"MultiDiscrete({self.nvec})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MultiDiscrete) and np.array_equal(self.nvec, other.nvec)


class Dict(Space, Mapping[str, Space]):
    """Named sub-spaces; an element is a dict with one element of each."""

    def __init__(self, spaces: Mapping[str, Space] | Sequence[tuple[str, Space]],
                 seed: int | None = None):
        self.spaces = dict(spaces)
        super().__init__(None, None, None)
        if seed is not None:
            self.seed(seed)

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Reseeds every sub-space: sub-space k gets seed + k (None: each from entropy)."""
        seeds: list[int | None] = [seed]
        for k, space in enumerate(self.spaces.values()):
            seeds += space.seed(None if seed is None else seed + k)
        return seeds

    def sample(self) -> dict[str, Any]:
        return {name: space.sample() for name, space in self.spaces.items()}

    def contains(self, x: Any) -> bool:
        return (isinstance(x, Mapping) and set(x) == set(self.spaces)
                and all(space.contains(x[name]) for name, space in self.spaces.items()))

    def __getitem__(self, key: str) -> Space:
        return self.spaces[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.spaces)

    def __len__(self) -> int:
        return len(self.spaces)

    def __repr__(self) -> str:
        return "Dict(" + ", ".join(f"{k!r}: {v}" for k, v in self.spaces.items()) + ")"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Dict) and self.spaces == other.spaces


def batch_space(space: Space, n: int) -> Space:
    """The space of ``n`` stacked elements of ``space`` (Gymnasium's batching rule)."""
    if isinstance(space, Box):
        return Box(np.stack([space.low] * n), np.stack([space.high] * n), dtype=space.dtype)
    if isinstance(space, Discrete):
        return MultiDiscrete(np.full(n, space.n))
    if isinstance(space, MultiDiscrete):
        return MultiDiscrete(np.stack([space.nvec] * n))
    if isinstance(space, Dict):
        return Dict({name: batch_space(s, n) for name, s in space.spaces.items()})
    raise TypeError(f"cannot batch {space!r}")
