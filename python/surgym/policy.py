"""Trained policies (``surgym train`` checkpoints) from Python."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from surgym import _surgym, spaces
from surgym._layout import Layout


class Policy:
    """A trained policy: the network ``surgym eval --checkpoint`` runs, so ``act`` returns the
    action eval takes for the same observation (bitwise). Use ``Policy.load``.

    A recurrent (LSTM) policy carries its state per batch row from one ``act`` to the next;
    call ``reset()`` when an episode starts (``reset(i)`` for row i of a batch).
    """

    def __init__(self, core: Any, path: str):
        self._core = core
        self.path = path
        desc = core.spec
        self.env_id: str = core.env_id
        self.env_args: dict[str, str] = dict(core.env_args)
        self.params: dict[str, str] = dict(core.params)
        self.global_step: int = core.global_step
        self.recurrent: bool = core.recurrent
        self.observation_space = spaces.from_description(desc["observation_space"])
        self.action_space = spaces.from_description(desc["action_space"])
        self._layout = Layout(desc["observation_space"], desc["observation_bytes"])
        self._single_action = tuple(self.action_space.shape)

    @classmethod
    def load(cls, path: str | os.PathLike, seed: int = 0) -> "Policy":
        """Reads a checkpoint (``RUN/final.ckpt``). ``seed`` seeds the sampling of
        ``act(..., deterministic=False)``. A missing file raises FileNotFoundError; a damaged
        one, or one whose network does not fit its env, ``surgym.CheckpointError``."""
        path = os.fspath(path)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no checkpoint at {path!r}")
        return cls(_surgym.Policy(path, int(seed)), path)

    def act(self, obs: Any, deterministic: bool = True) -> np.ndarray:
        """The action for one observation, or a batch of actions for a batch (a leading axis).
        ``deterministic``: the most likely action (as eval), else a sample. Discrete actions
        come as int64, Box actions as float64 (clipped into the bounds, as eval does)."""
        batched = self._is_batch(obs)
        packed = self._layout.pack(obs, batched)
        actions = self._core.act(packed, bool(deterministic))
        if not isinstance(self.action_space, spaces.Box):
            actions = actions.astype(np.int64)
        actions = actions.reshape((len(packed), *self._single_action))
        return actions if batched else actions[0]

    def reset(self, index: int | None = None) -> None:
        """Clears a recurrent policy's state: of batch row ``index``, or of every row."""
        self._core.reset(-1 if index is None else int(index))

    def _is_batch(self, obs: Any) -> bool:
        first = next(iter(obs.values())) if isinstance(obs, dict) else obs
        name, _, shape, _, _ = self._layout.parts[0]
        ndim = np.ndim(first)
        if ndim not in (len(shape), len(shape) + 1):
            what = "observation" if name is None else f"observation entry {name!r}"
            raise ValueError(f"{what} has shape {np.shape(first)}, expected {shape} or "
                             f"(batch, *{shape})")
        return ndim == len(shape) + 1

    def __repr__(self) -> str:
        return f"<surgym.Policy {self.path} for {self.env_id}>"
