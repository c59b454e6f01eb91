"""Shared helpers of the pirate_hrl test suite: the repository, the Rust commands the tests
compare against (``pirate`` and ``reference-trajectory``: the binaries named by
``PIRATE_BIN`` and ``PIRATE_REFERENCE_BIN``, which ``tests/tests/python.rs`` sets, or else
``cargo run``), and a scratch models directory."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]


def _command(var: str, package: str, binary: str) -> list[str]:
    exe = os.environ.get(var)
    if exe:
        return [exe]
    return ["cargo", "run", "--release", "--quiet", "-p", package, "--bin", binary, "--"]


def pirate(*args: str, env: dict[str, str] | None = None, timeout: float = 600) -> str:
    """Runs the ``pirate`` tool; its stdout (fails the test with its stderr on an error)."""
    out = subprocess.run(
        [*_command("PIRATE_BIN", "pirate-server", "pirate"), *args],
        cwd=REPO,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert out.returncode == 0, f"pirate {' '.join(args)} failed:\n{out.stderr}"
    return out.stdout


def evaluate(scenario: str, agent: str, models_dir: Path) -> dict[str, Any]:
    """``pirate eval --scenario SCENARIO --agent AGENT --json`` with the agents of
    ``models_dir``: its report, after checking that no episode ended in a policy error."""
    report = json.loads(
        pirate(
            "eval",
            "--scenario",
            scenario,
            "--agent",
            agent,
            "--json",
            env={"PIRATE_MODELS_DIR": str(models_dir)},
        )
    )
    assert report["agent"] == agent
    for episode in report["episodes"]:
        assert episode["reason"] != "policy_error" and episode["steps"] > 0, episode
    return report


def reference(request: dict[str, Any]) -> list[list[dict[str, Any]]]:
    """The Rust environment's trajectories for ``request`` (``reference-trajectory``)."""
    out = subprocess.run(
        _command("PIRATE_REFERENCE_BIN", "pirate-tests", "reference-trajectory"),
        cwd=REPO,
        input=json.dumps(request),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, f"reference-trajectory failed:\n{out.stderr}"
    return json.loads(out.stdout)


@pytest.fixture
def models_dir(tmp_path: Path) -> Path:
    """An empty models directory."""
    d = tmp_path / "models"
    d.mkdir()
    return d
