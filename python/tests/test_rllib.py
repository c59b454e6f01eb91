"""Ray RLlib scale-out: the example ``python/examples/rllib_ppo.py`` completes a short run
with two env runners on a local Ray instance started on loopback (``ray start --head``), and
the policy it exports drives in ``pirate eval``.

The instance is this test's own: token authentication with a fresh token, and
``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` so that Ray keeps ``127.0.0.1`` instead of resolving
it to the machine's outward address (every connection stays on loopback). It is stopped
with ``ray stop --force`` at the end, pass or fail."""

from __future__ import annotations

import json
import os
import secrets
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import REPO, evaluate

EXAMPLE = REPO / "python" / "examples" / "rllib_ppo.py"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ray_head(tmp_path: Path) -> Iterator[tuple[str, dict[str, str]]]:
    """A Ray head on loopback: its address and the environment that reaches it."""
    token = tmp_path / "ray-token"
    token.write_text(secrets.token_hex(32))
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token), "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    address = f"127.0.0.1:{_free_port()}"
    start = [
        "ray",
        "start",
        "--head",
        "--node-ip-address",
        "127.0.0.1",
        "--port",
        address.split(":")[1],
        "--num-cpus",
        "2",
        "--include-dashboard=false",
        "--disable-usage-stats",
    ]
    started = subprocess.run(start, env=env, capture_output=True, text=True, timeout=120)
    try:
        assert started.returncode == 0, started.stderr
        yield address, env
    finally:
        subprocess.run(["ray", "stop", "--force"], env=env, capture_output=True, timeout=120)


def test_rllib_example_runs_on_a_local_ray_head(
    ray_head: tuple[str, dict[str, str]], models_dir: Path
) -> None:
    address, env = ray_head
    run = subprocess.run(
        [
            sys.executable,
            str(EXAMPLE),
            "--address",
            address,
            "--env-runners",
            "2",
            "--iterations",
            "1",
            "--kind",
            "skill",
            "--state-set",
            "kinematic",
            "--export",
            "rllib-clamp-drive",
            "--models-dir",
            str(models_dir),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert summary["env_runners"] == 2 and summary["iterations"] == 1
    assert summary["env_steps"] >= 1000, summary
    report = evaluate("skill-clamp-drive", "rllib-clamp-drive", models_dir)
    assert report["episodes"][0]["reason"] in ("success", "step_limit"), report
