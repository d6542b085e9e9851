"""The spaces of surgym's envs: ``gymnasium.spaces`` when Gymnasium is importable, else the
built-in fallback (``surgym._fallback_spaces``) with the same attributes and methods.

``HAVE_GYMNASIUM`` says which; ``SURGYM_NO_GYMNASIUM=1`` in the environment forces the
fallback (the tests use it to run both).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

HAVE_GYMNASIUM = False
if os.environ.get("SURGYM_NO_GYMNASIUM") != "1":
    try:
        from gymnasium.spaces import Box, Dict, Discrete, MultiDiscrete, Space
        from gymnasium.vector.utils import batch_space

        HAVE_GYMNASIUM = True
    except ImportError:
        pass
if not HAVE_GYMNASIUM:
    from surgym._fallback_spaces import (Box, Dict, Discrete, MultiDiscrete,  # noqa: F401
                                         Space, batch_space)

__all__ = ["HAVE_GYMNASIUM", "Box", "Dict", "Discrete", "MultiDiscrete", "Space",
           "batch_space", "from_description"]


def from_description(desc: dict[str, Any]) -> Space:
    """The space the C++ core describes (``_surgym``'s ``describe_space``)."""
    kind = desc["kind"]
    if kind == "box":
        dtype = np.dtype(desc["dtype"])
        low = np.asarray(desc["low"]).reshape(desc["shape"])
        high = np.asarray(desc["high"]).reshape(desc["shape"])
        return Box(low.astype(dtype), high.astype(dtype), shape=tuple(desc["shape"]),
                   dtype=dtype)
    if kind == "discrete":
        return Discrete(int(desc["n"]))
    if kind == "multi_discrete":
        return MultiDiscrete(np.asarray(desc["nvec"], dtype=np.int64))
    if kind == "dict":
        return Dict({name: from_description(entry) for name, entry, _ in desc["entries"]})
    raise ValueError(f"unknown space kind {kind!r}")
