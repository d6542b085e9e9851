"""surgym's C++ VectorEnv as a Gymnasium 1.x vector env (same-step autoreset)."""

from __future__ import annotations

import os
from enum import Enum
from typing import Any, Mapping, Sequence

import numpy as np

from surgym import _surgym, spaces
from surgym._args import env_args as _format_args
from surgym._layout import Layout
from surgym.env import EnvSpec, action_kinds, check_action, reset_seed

if spaces.HAVE_GYMNASIUM:
    import gymnasium.vector

    _VectorBase = gymnasium.vector.VectorEnv
else:
    _VectorBase = object

try:
    from gymnasium.vector import AutoresetMode
except ImportError:  # no Gymnasium, or one older than 1.1

    class AutoresetMode(Enum):  # type: ignore[no-redef]
        """When a vector env resets an ended sub-env (Gymnasium's names and values)."""

        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"


class SurgymVectorEnv(_VectorBase):  # type: ignore[misc, valid-type]
    """``num_envs`` copies of an env stepped in C++ on ``threads`` threads. Use
    ``surgym.make_vec``.

    Autoreset is Gymnasium's SAME_STEP: the step that ends env i's episode returns the next
    episode's first observation in row i, and the ended episode's last observation and info in
    ``info["final_obs"]`` / ``info["final_info"]`` (with their ``_final_obs`` / ``_final_info``
    masks). Results are bitwise identical for any thread count.

    With ``copy=False`` (the default) the observations, rewards, flags and info arrays are
    read-only views of the C++ batch buffers: no copy per step, and the next ``step`` or
    ``reset`` overwrites them. Copy what you keep across steps, or make it with ``copy=True``.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, env_id: str, num_envs: int, threads: int | None = None,
                 copy: bool = False, env_args: Mapping[str, Any] | None = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        if threads is None:
            threads = min(int(num_envs), os.cpu_count() or 1)
        args = _format_args(env_args or {})
        self._core = _surgym.VectorEnv(env_id, args, int(num_envs), int(threads))
        desc = self._core.spec
        self._desc = desc
        self.num_envs = int(num_envs)
        self.num_threads = int(threads)
        self.copy = bool(copy)
        self.render_mode = None
        self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": [],
                         "render_fps": desc["fps"]}
        self.spec = EnvSpec(id=desc["id"], entry_point="surgym:make",
                            max_episode_steps=desc["max_episode_steps"], kwargs=dict(args))
        self.single_observation_space = spaces.from_description(desc["observation_space"])
        self.single_action_space = spaces.from_description(desc["action_space"])
        self.observation_space = spaces.batch_space(self.single_observation_space, num_envs)
        self.action_space = spaces.batch_space(self.single_action_space, num_envs)
        self.info_fields: list[str] = list(desc["info_fields"])
        self.closed = False

        # Views made once: each step returns them (or copies of them) as they stand.
        layout = Layout(desc["observation_space"], desc["observation_bytes"])
        self._layout = layout
        self._obs = layout.views(self._core.observations)
        self._final_obs = layout.views(self._core.final_observations)
        self._rewards = _read_only(self._core.rewards[0])
        self._costs = _read_only(self._core.costs[0])
        self._terminated = _read_only(self._core.terminated)
        self._truncated = _read_only(self._core.truncated)
        self._has_final = _read_only(self._core.has_final)
        infos = _read_only(self._core.infos)
        final_infos = _read_only(self._core.final_infos)
        everyone = _read_only(np.ones(num_envs, dtype=bool))
        self._info_template: dict[str, Any] = {}
        self._final_columns: list[tuple[str, np.ndarray]] = []
        for j, name in enumerate(self.info_fields):
            self._info_template[name] = infos[:, j]
            self._info_template["_" + name] = everyone
            self._final_columns.append((name, final_infos[:, j]))
        self._info_template["cost"] = self._costs
        self._info_template["_cost"] = everyone
        self._action_shape = (self.num_envs, *self.single_action_space.shape)
        self._action_kinds = action_kinds(self.single_action_space)

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Resets every env: ``seed`` an int (env i gets seed + i, as in Gymnasium), one per
        env, or None (each env's stream continues). Returns ``(obs, info)``."""
        if options:
            raise ValueError(f"make_vec envs take no reset options, got {sorted(options)}")
        if seed is None:
            seeds: list[int] = []
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [reset_seed(seed)]  # type: ignore[list-item]
        else:
            seeds = [reset_seed(s) for s in seed]  # type: ignore[misc]
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        self._core.reset(seeds)
        return self._out(self._obs), self._info(False)

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """Steps every env with its row of ``actions`` (C++ workers, the GIL released). A bad
        action raises ValueError naming the env, and no env moves."""
        a = check_action(actions, self._action_shape, self._action_kinds, self.action_space)
        ended = self._core.step(a)
        out = self._out
        return (out(self._obs), out(self._rewards), out(self._terminated),
                out(self._truncated), self._info(ended))

    def close(self, **kwargs: Any) -> None:
        """Ends the vector env: further calls raise. Its C++ threads, envs and buffers are freed
        with the last reference to it or to an array it returned (such arrays stay valid)."""
        if not getattr(self, "closed", True):  # also when __init__ failed half-way
            self._core.close()
            self.closed = True

    @property
    def unwrapped(self) -> "SurgymVectorEnv":
        """The vector env itself."""
        return self

    def _out(self, value: Any) -> Any:
        if not self.copy:
            return value
        if isinstance(value, dict):
            return {k: v.copy() for k, v in value.items()}
        return value.copy()

    def _info(self, ended: bool) -> dict[str, Any]:
        info = dict(self._info_template)
        if self.copy:
            info = {k: v.copy() for k, v in info.items()}
        if not ended:
            return info
        # The ended episodes' last observations and infos (copies: they outlive the step).
        mask = self._has_final.copy()
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(mask):
            if self._layout.is_dict:
                final_obs[i] = {k: v[i].copy() for k, v in self._final_obs.items()}
            else:
                final_obs[i] = self._final_obs[i].copy()
        final_info: dict[str, Any] = {}
        for name, column in self._final_columns:
            final_info[name] = np.where(mask, column, 0.0)
            final_info["_" + name] = mask
        final_info["cost"] = np.where(mask, self._costs, 0.0)
        final_info["_cost"] = mask
        info.update(final_obs=final_obs, _final_obs=mask, final_info=final_info,
                    _final_info=mask)
        return info

    def __repr__(self) -> str:
        return f"<SurgymVectorEnv {self.spec.id} x {self.num_envs}>"


def _read_only(a: np.ndarray) -> np.ndarray:
    a = a.view()
    a.flags.writeable = False
    return a


def make_vec(env_id: str, num_envs: int, threads: int | None = None, *, copy: bool = False,
             env_args: Mapping[str, Any] | None = None, **kwargs: Any) -> SurgymVectorEnv:
    """``num_envs`` copies of env ``env_id`` (arguments as for ``surgym.make``) stepped as one
    batch on ``threads`` C++ threads (default: one per env, at most one per CPU)."""
    args = dict(env_args or {})
    for key, value in kwargs.items():
        if key in args:
            raise ValueError(f"env argument {key!r} given twice (keyword and env_args)")
        args[key] = value
    return SurgymVectorEnv(env_id, num_envs, threads, copy, args)
