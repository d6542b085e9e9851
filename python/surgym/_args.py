"""Env arguments from Python values to the strings the C++ configs parse."""

from __future__ import annotations

import os
from typing import Any, Mapping


def format_value(key: str, value: Any) -> str:
    """``value`` as the command line would write it (``True`` -> ``"true"``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str, os.PathLike)):
        return str(os.fspath(value)) if isinstance(value, os.PathLike) else str(value)
    raise ValueError(f"env argument {key!r}: expected a bool, number, string or path, "
                     f"got {type(value).__name__}")


def env_args(args: Mapping[str, Any]) -> dict[str, str]:
    """Every argument formatted; the C++ registry checks the names and values."""
    return {str(k): format_value(str(k), v) for k, v in args.items()}
