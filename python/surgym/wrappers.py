"""Wrappers over surgym's envs."""

from __future__ import annotations

from typing import Any


class SafetyStep:
    """Safety-Gymnasium's step signature over a surgym env: ``step`` returns
    ``(obs, reward, cost, terminated, truncated, info)``, the cost taken from ``info["cost"]``
    (which stays in info). Everything else is the wrapped env's."""

    def __init__(self, env: Any):
        self.env = env

    def step(self, action: Any) -> tuple[Any, Any, Any, Any, Any, dict[str, Any]]:
        """One step of the wrapped env, its cost beside the reward."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, info["cost"], terminated, truncated, info

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """The wrapped env's reset."""
        return self.env.reset(**kwargs)

    @property
    def unwrapped(self) -> Any:
        """The surgym env inside."""
        return getattr(self.env, "unwrapped", self.env)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.env, name)

    def __repr__(self) -> str:
        return f"<SafetyStep{self.env!r}>"
