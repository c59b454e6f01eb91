"""The Python environments and the Rust environment give identical trajectories for the same
seed and actions, bit for bit: observations, rewards, flags and infos. The Rust side is
``reference-trajectory`` (``tests/src/bin/reference_trajectory.rs``), which steps
``pirate_sim::env::Env`` directly with the config the Python env reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import reference

import pirate_hrl
from pirate_hrl.env import _NativeEnv

CONFIGS = Path(__file__).resolve().parents[2] / "policies" / "configs"

FLOAT_INFO = ("progress_m", "distance_m", "network_length_m", "sim_time_s")


def _bits(values: Any) -> list[int]:
    return np.atleast_1d(np.asarray(values, dtype=np.float32)).view(np.uint32).tolist()


def _python_episode(env: _NativeEnv, seed: int | None, actions: np.ndarray) -> tuple[list[dict[str, Any]], int]:
    """One episode: the first of task ``seed``, or the stream's next (``None``)."""
    obs, info = env.reset(seed=seed) if seed is not None else env.reset()
    points = [{"obs": obs, "reward": 0.0, "terminated": False, "truncated": False, "info": info}]
    used = 0
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        used += 1
        points.append(
            {"obs": obs, "reward": reward, "terminated": terminated, "truncated": truncated, "info": info}
        )
        if terminated or truncated:
            with pytest.raises(pirate_hrl.ResetNeeded, match="episode ended"):
                env.step(a)
            break
    return points, used


def _compare(
    env: _NativeEnv,
    seeds: list[int],
    steps: int,
    noise: float,
    skill: str | None = None,
    hosted: tuple[Path, list[int]] | None = None,
) -> int:
    """Compares episodes of ``seeds`` with the Rust side's; with ``hosted`` (a skill's training
    config and each episode's part of its task), the Python episode of a part above 0 is the
    stream's next after the one before, and the Rust one that part of task ``seed``."""
    rng = np.random.default_rng(7)
    # Beyond [-1, 1] on purpose: both sides clamp.
    actions = [rng.uniform(-1.3, 1.3, size=(steps, 12)).astype(np.float32) for _ in seeds]
    parts = hosted[1] if hosted is not None else [0] * len(seeds)
    python = [
        _python_episode(env, s if part == 0 else None, a)
        for s, part, a in zip(seeds, parts, actions, strict=True)
    ]
    config = env.config
    request = {
        "scenario": env.scenario,
        "state_set": env.state_set,
        "noise": noise,
        "max_steps": config["max_steps"],
        "depth": list(env.depth_size),
        "reward": config["reward"],
        "skill": skill,
        "episodes": [
            {"seed": s, "part": part, "actions": a.tolist()}
            for s, part, a in zip(seeds, parts, actions, strict=True)
        ],
    }
    if hosted is not None:
        request["hosted"] = str(hosted[0])
    rust = reference(request)
    compared = 0
    for (points, used), ref in zip(python, rust, strict=True):
        assert len(points) == len(ref) == used + 1
        for k, (p, r) in enumerate(zip(points, ref, strict=True)):
            where = f"step {k}"
            assert _bits(p["obs"]) == r["obs_bits"], where
            assert _bits(p["reward"]) == [r["reward_bits"]], where
            assert (p["terminated"], p["truncated"]) == (r["terminated"], r["truncated"]), where
            for key in FLOAT_INFO:
                assert _bits(p["info"][key]) == _bits(r["info"][key]), f"{where}: {key}"
            assert p["info"]["steps"] == r["info"]["steps"], where
            assert _bits(p["info"]["wheel_forces_n"]) == _bits(r["info"]["wheel_forces_n"]), where
            assert p["info"]["clamped"].tolist() == r["info"]["clamped"], where
            assert p["info"]["end"] == r["info"]["end"], where
            assert p["info"]["end_detail"] == r["info"]["end_detail"], where
            compared += 1
    return compared


def test_flat_kinematic_with_noise_matches_rust() -> None:
    env = pirate_hrl.make("dynamic-5-junction", "kinematic", noise=1.0)
    assert _compare(env, seeds=[3, 1234], steps=80, noise=1.0) == 2 * 81


def test_flat_visual_matches_rust() -> None:
    env = pirate_hrl.make("eval-5-junction", "visual", noise=0.5, depth=(16, 12))
    assert env.observation_space.shape == (90 + 16 * 12,)
    assert _compare(env, seeds=[0], steps=60, noise=0.5) == 61


def test_skill_env_matches_rust_through_a_tasks_stretches() -> None:
    env = pirate_hrl.make_skill("enter-turn", "kinematic")
    config = CONFIGS / "hrl-visual-enter-turn.toml"
    # Two stretches of one task the scripted agent runs: part 0 (reset with the seed) and
    # part 1 (the reset after it), each ended by its judge or after 60 random actions.
    n = _compare(env, seeds=[1001, 1001], steps=60, noise=0.0, skill="enter-turn", hosted=(config, [0, 1]))
    assert n >= 2
