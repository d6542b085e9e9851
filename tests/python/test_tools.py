"""python3 -m surgym.check_env and the examples, as a user runs them."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import REPO


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """python3 ARGS, an example named by its path in the repository."""
    args = tuple(str(REPO / a) if a.startswith("examples/") else a for a in args)
    return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ))


def test_check_env_passes_and_reports_each_check() -> None:
    done = run("-m", "surgym.check_env", "Fixture-v0", "max_steps=30", "--steps", "40")
    assert done.returncode == 0, done.stderr
    assert "Fixture-v0 passed all 7 checks" in done.stdout
    assert done.stdout.count("\nok ") + done.stdout.startswith("ok ") == 7


def test_check_env_errors() -> None:
    done = run("-m", "surgym.check_env", "Nope-v0")
    assert done.returncode == 2 and "unknown env id 'Nope-v0'" in done.stderr
    done = run("-m", "surgym.check_env", "Fixture-v0", "bogus=1")
    assert done.returncode == 2 and "unknown argument 'bogus'" in done.stderr
    done = run("-m", "surgym.check_env", "Fixture-v0", "obs")
    assert done.returncode == 2 and "expected key=value, got 'obs'" in done.stderr


def test_random_agent_example() -> None:
    done = run("examples/random_agent.py", "--episodes", "2", "--max-steps", "50")
    assert done.returncode == 0, done.stderr
    assert "episode 2" in done.stdout and "steps/s" in done.stdout


def test_eval_checkpoint_example(fixture_checkpoint) -> None:
    done = run("examples/eval_checkpoint.py", str(fixture_checkpoint), "--episodes", "2")
    assert done.returncode == 0, done.stderr
    assert "mean return" in done.stdout


def test_reinforce_example_learns() -> None:
    done = run("examples/reinforce_fixture.py", "--iterations", "30", "--seed", "0")
    assert done.returncode == 0, done.stderr
    assert "improved" in done.stdout, done.stdout
