"""``python3 -m surgym.check_env ENV_ID [key=value ...]``: the C++ env checker (as
``surgym check-env``) from Python. Exits 1 when a check fails."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from surgym import _surgym


def check_env(env_id: str, env_args: dict[str, str] | None = None, *, seed: int = 7,
              steps: int = 200, max_episode_budget: int = 20000) -> list[tuple[str, bool, str]]:
    """Runs every check on env ``env_id``: ``(name, passed, detail)`` per check (determinism,
    spaces, finite values, bad actions rejected, final observations, VectorEnv equivalence)."""
    return _surgym.check_env(env_id, dict(env_args or {}), seed, steps, max_episode_budget)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; returns the exit code."""
    parser = argparse.ArgumentParser(prog="python3 -m surgym.check_env", description=__doc__)
    parser.add_argument("env_id", help="env id (surgym.env_ids())")
    parser.add_argument("env_args", nargs="*", metavar="key=value", help="env arguments")
    parser.add_argument("--seed", type=int, default=7, help="seed of the compared episodes")
    parser.add_argument("--steps", type=int, default=200, help="steps compared per check")
    parser.add_argument("--max-episode-budget", type=int, default=20000,
                        help="steps allowed for one episode to end")
    a = parser.parse_args(argv)
    args: dict[str, str] = {}
    for item in a.env_args:
        key, eq, value = item.partition("=")
        if not eq or not key:
            parser.error(f"expected key=value, got {item!r}")
        if key in args:
            parser.error(f"{key!r} given twice")
        args[key] = value
    try:
        results = check_env(a.env_id, args, seed=a.seed, steps=a.steps,
                            max_episode_budget=a.max_episode_budget)
    except ValueError as e:
        print(f"surgym.check_env: error: {e}", file=sys.stderr)
        return 2
    failed = 0
    for name, passed, detail in results:
        print(f"{'ok' if passed else 'FAIL':<4} {name:<44} {'' if passed else detail}")
        failed += not passed
    if failed:
        print(f"{a.env_id} failed {failed} of {len(results)} checks", file=sys.stderr)
        return 1
    print(f"{a.env_id} passed all {len(results)} checks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
