"""surgym from Python: Gymnasium-compatible surgical RL envs and vector envs over the C++
core, and trained policies.

    import surgym
    env = surgym.make("ColonNavSafe-v0", colon="C3")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    cost = info["cost"]

See docs/python.md.
"""

from __future__ import annotations

from surgym import _surgym
from surgym._surgym import CheckpointError
from surgym.env import SurgymEnv, SurgymGoalEnv, make
from surgym.policy import Policy
from surgym.spaces import HAVE_GYMNASIUM
from surgym.vector import AutoresetMode, SurgymVectorEnv, make_vec
from surgym import spaces, wrappers  # noqa: E402  (after the modules they use)

__version__ = "0.1.0"
__all__ = ["AutoresetMode", "CheckpointError", "HAVE_GYMNASIUM", "Policy", "SurgymEnv",
           "SurgymGoalEnv", "SurgymVectorEnv", "describe", "env_ids", "make", "make_vec",
           "spaces", "wrappers"]


def env_ids() -> list[str]:
    """The registered env ids."""
    return list(_surgym.env_ids())


def describe(env_id: str) -> dict[str, object]:
    """Env ``env_id``'s summary and arguments: ``{"summary": str, "arguments": [{"name",
    "default", "allowed", "doc"}, ...]}`` (as ``surgym describe-env``)."""
    return {"summary": _surgym.env_summary(env_id),
            "arguments": [dict(zip(("name", "default", "allowed", "doc"), row))
                          for row in _surgym.env_arguments(env_id)]}
