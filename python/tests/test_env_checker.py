"""Gymnasium's environment checker passes for the flat, skill and master environments in
both state sets, built through the Gymnasium registry (so the render modes are checked on
fresh instances too), and raises no checker warning."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pirate_hrl

CASES: list[tuple[str, dict[str, Any]]] = [
    (pirate_hrl.FLAT_ID, {"scenario": "dynamic-5-junction"}),
    (pirate_hrl.SKILL_ID, {"skill": "clamp-drive"}),
    (pirate_hrl.SKILL_ID, {"skill": "enter-turn"}),
    (pirate_hrl.MASTER_ID, {"skills": "scripted"}),
    (pirate_hrl.SIMUL_ID, {}),
]


@pytest.mark.parametrize("state_set", ["kinematic", "visual"])
@pytest.mark.parametrize(
    ("env_id", "options"), CASES, ids=[f"{i}-{'-'.join(map(str, o.values()))}" for i, o in CASES]
)
def test_check_env_passes(env_id: str, options: dict[str, Any], state_set: str) -> None:
    env = gym.make(env_id, state_set=state_set, render_mode="rgb_array", **options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    messages = [str(w.message) for w in caught if "gymnasium" in w.filename]
    # Positions and speeds are unbounded by design (docs/observation.md); the checker says so.
    unbounded = ("minimum value is -infinity", "maximum value is infinity")
    assert [m for m in messages if not any(u in m for u in unbounded)] == [], messages
    env.close()


@pytest.mark.parametrize("state_set", ["kinematic", "visual"])
def test_spaces_follow_the_observation_document(state_set: str) -> None:
    env = pirate_hrl.make("straight-2m", state_set=state_set)
    n = 90 + (32 * 32 if state_set == "visual" else 0)
    assert env.observation_space.shape == (n,)
    assert env.observation_space.dtype == np.float32
    low, high = env.observation_space.low, env.observation_space.high
    assert np.all(np.isinf(low[:78])) and np.all(low[78:90] == -1) and np.all(high[78:90] == 1)
    if state_set == "visual":
        assert np.all(low[90:] == 0) and np.all(high[90:] == 1)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, shape=(12,), dtype=np.float32)
    assert pirate_hrl.ACTUATORS == ("w1", "w2", "w3", "w4", "w5", "w6", "J1", "J2", "J3", "J4", "J5", "J6")
    master = pirate_hrl.make_master(state_set=state_set)
    assert master.action_space == gym.spaces.Discrete(3)
    simul = pirate_hrl.make_simul(state_set=state_set)
    assert simul.action_space == gym.spaces.Dict(
        {"skill": gym.spaces.Discrete(3), "action": env.action_space}
    )
    assert pirate_hrl.SKILLS == ("clamp-drive", "enter-turn", "exit-turn")


def test_info_render_and_split() -> None:
    env = pirate_hrl.make("straight-2m", "visual", render_mode="rgb_array", seed=0)
    obs, info = env.reset()
    assert {"progress_m", "distance_m", "end", "end_detail", "steps", "clamped"} <= set(info)
    assert info["end"] is None and info["distance_m"] == 0.0
    frame = env.render()
    assert frame.shape == (32, 32, 3) and frame.dtype == np.uint8
    kinematic, depth = pirate_hrl.split_observation(obs, env.depth_size)
    assert kinematic.shape == (90,) and depth.shape == (32, 32)
    np.testing.assert_array_equal(depth, env.depth_image())
    np.testing.assert_array_equal(frame[..., 0], np.round(depth * 255).astype(np.uint8))
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(np.ones(12, dtype=np.float32))
    assert info["steps"] == 5 and info["distance_m"] > 0 and reward != 0
    kin = pirate_hrl.make("straight-2m", "kinematic", render_mode="rgb_array", seed=0)
    kin.reset()
    # The kinematic env renders its camera on demand: the same view, without noise.
    np.testing.assert_allclose(
        kin.depth_image(), pirate_hrl.split_observation(env.reset(seed=0)[0], (32, 32))[1]
    )


def test_the_registered_ids_make_the_classes() -> None:
    assert isinstance(gym.make(pirate_hrl.FLAT_ID, scenario="straight-2m").unwrapped, pirate_hrl.PirateEnv)
    assert isinstance(gym.make(pirate_hrl.SKILL_ID, skill="exit-turn").unwrapped, pirate_hrl.SkillEnv)
    assert isinstance(gym.make(pirate_hrl.MASTER_ID).unwrapped, pirate_hrl.MasterEnv)
    assert isinstance(gym.make(pirate_hrl.SIMUL_ID).unwrapped, pirate_hrl.SimulEnv)
    assert "eval-5-junction" in pirate_hrl.scenarios()


def test_simul_applies_the_named_skills_mask() -> None:
    env = pirate_hrl.make_simul("kinematic", scenario="straight-2m")
    env.reset(seed=0)
    obs, _, _, _, info = env.step({"skill": 2, "action": np.ones(12, dtype=np.float32)})
    assert info["skill"] == "exit-turn"
    # Exit Turn does not use w1..w3: the applied action (the observation's last 12) holds them at 0.
    np.testing.assert_array_equal(obs[-12:-9], np.zeros(3, dtype=np.float32))
    np.testing.assert_array_equal(obs[-9:], np.ones(9, dtype=np.float32))
    with pytest.raises(ValueError, match="a dict with 'skill' and 'action'"):
        env.step(np.ones(12))
    with pytest.raises(ValueError, match=r"action\[2\] \(w3\) is NaN"):
        env.step({"skill": 0, "action": np.array([0, 0, np.nan] + [0] * 9)})
