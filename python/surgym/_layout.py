"""Observations in the C++ core's byte layout (envs/core/space.h): a Box's elements in its
dtype, discrete elements as int64, a Dict's entries in order at their byte offsets.

``views`` reads a buffer of such observations without copying; ``pack`` writes numpy
observations into one (for a policy).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.lib.stride_tricks import as_strided


def _leaf(desc: dict[str, Any]) -> tuple[np.dtype, tuple[int, ...]]:
    kind = desc["kind"]
    if kind == "box":
        return np.dtype(desc["dtype"]), tuple(desc["shape"])
    if kind == "discrete":
        return np.dtype(np.int64), ()
    return np.dtype(np.int64), (len(desc["nvec"]),)


def _entries(desc: dict[str, Any]) -> list[tuple[str | None, dict[str, Any], int]]:
    if desc["kind"] == "dict":
        return list(desc["entries"])
    return [(None, desc, 0)]


class Layout:
    """Where each part of an observation of one space lies in its bytes."""

    def __init__(self, desc: dict[str, Any], nbytes: int):
        """``desc``: the space as ``_surgym`` describes it; ``nbytes``: its observation's bytes
        (the spec's ``observation_bytes``)."""
        self.desc = desc
        self.is_dict = desc["kind"] == "dict"
        self.parts = []  # (name, dtype, shape, byte offset, byte count)
        for name, entry, offset in _entries(desc):
            dtype, shape = _leaf(entry)
            count = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
            self.parts.append((name, dtype, shape, int(offset), count))
        self.nbytes = int(nbytes)

    def views(self, raw: np.ndarray) -> Any:
        """Views of the observations in ``raw`` (rows x bytes, any row stride), with a leading
        batch axis: an array, or a dict of arrays for a Dict space. Nothing is copied."""
        rows, row_stride = raw.shape[0], raw.strides[0]
        out = {}
        for name, dtype, shape, offset, count in self.parts:
            part = raw[:, offset:offset + count].view(dtype)  # contiguous within a row
            inner = np.empty(shape, dtype=dtype).strides  # C order within an element
            out[name] = as_strided(part, shape=(rows, *shape), strides=(row_stride, *inner),
                                   writeable=False)
        return out if self.is_dict else out[None]

    def pack(self, obs: Any, batched: bool) -> np.ndarray:
        """``obs`` (one observation, or a batch of them) as rows x nbytes bytes."""
        values = obs if self.is_dict else {None: obs}
        if self.is_dict and (not isinstance(obs, dict) or set(obs) != {p[0] for p in self.parts}):
            got = sorted(obs) if isinstance(obs, dict) else type(obs).__name__
            raise ValueError(f"observation must be a dict with keys {[p[0] for p in self.parts]}"
                             f", got {got}")
        rows = None
        arrays = []
        for name, dtype, shape, _, _ in self.parts:
            a = np.asarray(values[name])
            lead = a.shape[:a.ndim - len(shape)] if a.ndim >= len(shape) else None
            if a.shape[len(lead or ()):] != shape or len(lead or ()) != (1 if batched else 0):
                what = "observation" if name is None else f"observation entry {name!r}"
                expect = f"(batch, *{shape})" if batched else str(shape)
                raise ValueError(f"{what} has shape {a.shape}, expected {expect}")
            n = lead[0] if batched else 1
            if rows is not None and n != rows:
                raise ValueError(f"observation entry {name!r} has {n} rows, others {rows}")
            rows = n
            arrays.append(np.ascontiguousarray(a, dtype=dtype).reshape(n, -1).view(np.uint8))
        if not self.is_dict and self.parts[0][4] == self.nbytes:
            return arrays[0]  # one Box: its bytes as they stand
        packed = np.zeros((rows, self.nbytes), dtype=np.uint8)
        for (_, _, _, offset, count), a in zip(self.parts, arrays):
            packed[:, offset:offset + count] = a
        return packed

