"""Shared fixtures of the Python API's tests (run by CTest: tests/python/CMakeLists.txt sets
PYTHONPATH to build/python and SURGYM_BIN to the CLI)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

import surgym

REPO = Path(__file__).resolve().parents[2]


def surgym_bin() -> str:
    """The surgym CLI of this build."""
    path = os.environ.get("SURGYM_BIN", str(REPO / "build" / "bin" / "surgym"))
    if not os.path.exists(path):
        pytest.fail(f"no surgym CLI at {path} (set SURGYM_BIN)")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """Runs the CLI; fails the test with its output when it exits non-zero."""
    done = subprocess.run([surgym_bin(), *args], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"surgym {' '.join(args)} exited {done.returncode}:\n{done.stderr}")
    return done


# Arguments that make each env small and quick (the registry's quick-check ones, and small
# images), so every registered env runs in the suite.
def quick_args(env_id: str) -> dict[str, str]:
    args = dict(surgym._surgym.quick_check_args(env_id))
    names = {a["name"] for a in surgym.describe(env_id)["arguments"]}
    if "image_size" in names and env_id.startswith("Colon"):
        args.setdefault("image_size", "32")
    return args


@pytest.fixture(scope="session")
def fixture_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny MLP policy for Fixture-v0 (Box actions)."""
    out = tmp_path_factory.mktemp("train_fixture") / "run"
    run_cli("train", "--env", "Fixture-v0", "--env-arg", "max_steps=40", "--total-steps", "512",
            "--num-envs", "2", "--num-steps", "64", "--threads", "1", "--out", str(out),
            "--quiet")
    return out / "final.ckpt"


@pytest.fixture(scope="session")
def lstm_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny CNN + LSTM policy for ColonNav-v0's images (MultiDiscrete actions)."""
    out = tmp_path_factory.mktemp("train_lstm") / "run"
    run_cli("train", "--env", "ColonNav-v0", "--env-arg", "image_size=32", "--env-arg",
            "max_steps=30", "--lstm", "16", "--bptt", "8", "--total-steps", "128",
            "--num-envs", "2", "--num-steps", "32", "--minibatch-size", "32", "--threads", "1",
            "--out", str(out),
            "--quiet")
    return out / "final.ckpt"


@pytest.fixture(scope="session")
def dict_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny L-PPO policy for ColonNavSafe-v0 with its Dict observation (critic_state: the
    16 cells for the policy, the simulator state for the critics; Discrete actions)."""
    out = tmp_path_factory.mktemp("train_dict") / "run"
    run_cli("train", "--env", "ColonNavSafe-v0", "--env-arg", "colon=S0", "--env-arg",
            "critic_state=true", "--env-arg", "image_size=16", "--env-arg", "max_steps=30",
            "--algo", "lppo", "--total-steps", "128", "--num-envs", "2", "--num-steps", "32",
            "--minibatch-size", "32", "--threads", "1", "--out", str(out), "--quiet")
    return out / "final.ckpt"
