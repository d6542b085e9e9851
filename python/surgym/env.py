"""A surgym env with Gymnasium's API over the C++ core."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, SupportsFloat

import numpy as np

from surgym import _surgym, spaces
from surgym._args import env_args as _format_args
from surgym._layout import Layout

if spaces.HAVE_GYMNASIUM:
    import gymnasium
    from gymnasium.envs.registration import EnvSpec

    _EnvBase = gymnasium.Env
else:
    _EnvBase = object

    @dataclass
    class EnvSpec:  # type: ignore[no-redef]
        """What made an env (Gymnasium's EnvSpec fields that apply here)."""

        id: str
        entry_point: str = "surgym:make"
        max_episode_steps: int | None = None
        kwargs: dict[str, Any] = field(default_factory=dict)


DEFAULT_RENDER_SIZE = 480  # Gymnasium's MuJoCo envs draw 480 x 480 by default


def check_action(action: Any, shape: tuple[int, ...], kinds: str, space: Any) -> np.ndarray:
    """``action`` as a numpy array, or ValueError when its shape or dtype cannot be the
    space's (the range is checked by the C++ core, which names the element)."""
    a = np.asarray(action)
    if a.dtype.kind not in kinds:
        raise ValueError(f"action has dtype {a.dtype}, expected "
                         f"{'an integer' if kinds == 'iu' else 'a real'} dtype for {space}")
    if a.shape != shape:
        raise ValueError(f"action has shape {a.shape}, expected {shape} for {space}")
    return a


def action_kinds(space: Any) -> str:
    """numpy dtype kinds an action of ``space`` may have."""
    return "iuf" if isinstance(space, spaces.Box) else "iu"


def reset_seed(seed: Any) -> int | None:
    """A seed the core takes (an integer in [0, 2^64)), or ValueError."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an int or None, got {seed!r}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed must be in [0, 2^64), got {seed}")
    return int(seed)


class SurgymEnv(_EnvBase):  # type: ignore[misc, valid-type]
    """One surgym env. Use ``surgym.make``.

    ``reset(seed)`` reseeds the env's own C++ random stream: the same seed gives the same
    episode, bitwise; ``seed=None`` continues the stream (an env never seeded starts from seed
    0, so runs are reproducible by default). The env draws nothing from ``np_random``.
    ``step`` returns Gymnasium's 5-tuple, with the step's safety cost in ``info["cost"]``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, env_id: str, env_args: Mapping[str, Any] | None = None,
                 render_mode: str | None = None, camera: str | None = None,
                 width: int = DEFAULT_RENDER_SIZE, height: int = DEFAULT_RENDER_SIZE,
                 _core: Any = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        args = _format_args(env_args or {})
        self._core = _core if _core is not None else _surgym.Env(env_id, args)
        desc = self._core.spec
        self._desc = desc
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": desc["fps"]}
        self.render_mode = render_mode
        self.observation_space = spaces.from_description(desc["observation_space"])
        self.action_space = spaces.from_description(desc["action_space"])
        self.spec = EnvSpec(id=desc["id"], entry_point="surgym:make",
                            max_episode_steps=desc["max_episode_steps"], kwargs=dict(args))
        self.info_fields: list[str] = list(desc["info_fields"])
        self.episode_metrics: list[str] = list(desc["episode_metrics"])
        self.cameras: list[str] = list(desc["cameras"])
        if camera is not None and camera not in self.cameras:
            raise ValueError(self._no_camera(camera))
        self.camera = camera if camera is not None else (self.cameras or [None])[0]
        self.width, self.height = int(width), int(height)
        self._layout = Layout(desc["observation_space"], desc["observation_bytes"])
        self._obs = self._layout.views(self._core.obs_buffer)
        self._info = self._core.info_buffer[0]
        self._action_shape = tuple(self.action_space.shape)
        self._action_kinds = action_kinds(self.action_space)

    def reset(self, *, seed: int | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Starts an episode; returns ``(obs, info)``. ``options`` are the env's reset options
        (strings, numbers or bools)."""
        core_seed = reset_seed(seed)
        if spaces.HAVE_GYMNASIUM:
            super().reset(seed=seed)  # keeps gymnasium.Env's np_random in step with the seed
        self._core.reset(core_seed, _format_args(options or {}))
        info = self._info_dict()
        return self._observation(), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Advances one step: ``(obs, reward, terminated, truncated, info)``, with the safety
        cost in ``info["cost"]``. A bad action raises ValueError and leaves the env unchanged;
        a step after the episode ended (before ``reset``) raises RuntimeError."""
        a = check_action(action, self._action_shape, self._action_kinds, self.action_space)
        reward, cost, terminated, truncated = self._core.step(a)
        info = self._info_dict()
        info["cost"] = cost
        return self._observation(), reward, terminated, truncated, info

    def render(self, camera: str | None = None, width: int | None = None,
               height: int | None = None) -> np.ndarray | None:
        """An RGB frame (height x width x 3, uint8) of ``camera`` (default: the env's, set by
        ``make``). Without ``render_mode="rgb_array"``, warns and returns None (Gymnasium)."""
        if self.render_mode is None:
            warnings.warn(f"{self._desc['id']}: render() without render_mode; make it with "
                          "render_mode='rgb_array'", stacklevel=2)
            return None
        camera = camera if camera is not None else self.camera
        if camera is None:
            raise ValueError(f"{self._desc['id']} has no cameras")
        if camera not in self.cameras:
            raise ValueError(self._no_camera(camera))
        return self._core.render(camera, self.width if width is None else int(width),
                                 self.height if height is None else int(height))

    def close(self) -> None:
        """Frees the C++ env (its renderer's GL resources too); further calls raise."""
        self._core.close()

    @property
    def unwrapped(self) -> "SurgymEnv":
        """The env itself (Gymnasium's wrappers stack on top of it)."""
        return self

    @property
    def elapsed_steps(self) -> int:
        """Steps taken in the current episode."""
        return self._core.elapsed_steps

    def _observation(self) -> Any:
        # A single env's observation is the caller's to keep: a copy of the buffer.
        if self._layout.is_dict:
            return {name: v[0].copy() for name, v in self._obs.items()}
        return self._obs[0].copy()

    def _info_dict(self) -> dict[str, Any]:
        return dict(zip(self.info_fields, self._info.tolist()))

    def _no_camera(self, camera: str) -> str:
        return (f"{self._desc['id']} has no camera {camera!r}; it has: "
                f"{', '.join(self.cameras) or 'none'}")

    def __repr__(self) -> str:
        return f"<SurgymEnv {self._desc['id']}>"


class SurgymGoalEnv(SurgymEnv):
    """A goal-conditioned surgym env (Gymnasium-Robotics' GoalEnv): Dict observations with
    ``observation``, ``achieved_goal`` and ``desired_goal``, and ``compute_reward`` for HER."""

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """The reward ``step`` would give for these goals: a float for one transition, an array
        for a batch (the goals' leading axes). ``info``: one info dict, a sequence of them, or a
        dict of arrays (as a vector env's info)."""
        achieved = np.asarray(achieved_goal, dtype=np.float64)
        desired = np.asarray(desired_goal, dtype=np.float64)
        if achieved.shape != desired.shape:
            raise ValueError(f"achieved_goal has shape {achieved.shape}, desired_goal "
                             f"{desired.shape}")
        goal = self.observation_space["achieved_goal"].shape
        batch = achieved.shape[:achieved.ndim - len(goal)]
        count = int(np.prod(batch, dtype=np.int64))
        rows = self._info_rows(info, count)
        rewards = self._core.compute_reward(achieved.reshape(count, -1),
                                            desired.reshape(count, -1), rows)
        return float(rewards[0]) if batch == () else rewards.reshape(batch)

    def _info_rows(self, info: Any, count: int) -> np.ndarray:
        fields = self.info_fields
        if isinstance(info, np.ndarray) and info.dtype.kind == "f":
            return info.reshape(count, len(fields))
        dicts = [info] if isinstance(info, Mapping) else list(np.ravel(info))
        rows = np.zeros((count, len(fields)))
        for j, name in enumerate(fields):
            if len(dicts) == 1:
                if name not in dicts[0]:
                    raise ValueError(f"compute_reward: info has no field {name!r}")
                rows[:, j] = np.broadcast_to(np.asarray(dicts[0][name], dtype=np.float64),
                                             (count,))
            else:
                if len(dicts) != count:
                    raise ValueError(f"compute_reward: {len(dicts)} info dicts for {count} goals")
                rows[:, j] = [d[name] for d in dicts]
        return rows


def make(env_id: str, *, render_mode: str | None = None, camera: str | None = None,
         width: int = DEFAULT_RENDER_SIZE, height: int = DEFAULT_RENDER_SIZE,
         env_args: Mapping[str, Any] | None = None, **kwargs: Any) -> SurgymEnv:
    """Makes env ``env_id`` configured by its arguments, given as keywords
    (``surgym.make("ColonNavSafe-v0", colon="C3", fov=150)``) or in ``env_args`` (for a name
    that is one of make's own). An unknown id or argument, or a bad value, raises ValueError
    naming it and what is allowed. ``render_mode="rgb_array"`` enables ``render()``, drawing
    ``camera`` (default: the env's first) at ``width`` x ``height``."""
    args = dict(env_args or {})
    for key, value in kwargs.items():
        if key in args:
            raise ValueError(f"env argument {key!r} given twice (keyword and env_args)")
        args[key] = value
    formatted = _format_args(args)
    core = _surgym.Env(env_id, formatted)
    cls = SurgymGoalEnv if core.is_goal_env else SurgymEnv
    return cls(env_id, formatted, render_mode, camera, width, height, _core=core)
