"""The native vector env: Gymnasium's NEXT_STEP autoreset, seeds as Gymnasium gives them,
the same transitions as the single env for the same seeds and actions, the same results on
one thread and on two, the master kind, and registration with ``gymnasium.make_vec``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import pirate_hrl


def _actions(n: int, steps: int, seed: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(steps, n, 12)).astype(np.float32)


def test_next_step_autoreset() -> None:
    venv = pirate_hrl.make_vec(
        2, "flat", scenario="straight-2m", state_set="kinematic", max_steps=4, threads=2
    )
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    single = pirate_hrl.make("straight-2m", "kinematic", max_steps=4)
    obs, info = venv.reset(seed=10)
    np.testing.assert_array_equal(obs[1], single.reset(seed=11)[0])
    assert info["steps"].tolist() == [0, 0] and info["_steps"].all()
    actions = _actions(2, 6)
    for t in range(4):
        obs, reward, terminated, truncated, info = venv.step(actions[t])
        assert obs.shape == (2, 90) and reward.dtype == np.float64
        s_obs, s_reward, _, s_truncated, _ = single.step(actions[t][1])
        np.testing.assert_array_equal(obs[1], s_obs)
        assert reward[1] == pytest.approx(s_reward)
    # Step 4 ended both episodes at the step limit: the last observation came with the flag.
    assert truncated.tolist() == [True, True] and not terminated.any() and s_truncated
    assert info["end"].tolist() == ["step_limit", "step_limit"]
    # Step 5 resets them instead (the actions are ignored): the next seed of each stream.
    obs, reward, terminated, truncated, info = venv.step(actions[4])
    np.testing.assert_array_equal(obs[1], single.reset()[0])
    assert reward.tolist() == [0.0, 0.0] and not terminated.any() and not truncated.any()
    assert info["steps"].tolist() == [0, 0] and info["end"].tolist() == [None, None]
    obs, reward, terminated, truncated, info = venv.step(actions[5])
    np.testing.assert_array_equal(obs[1], single.step(actions[5][1])[0])
    assert info["steps"].tolist() == [1, 1]


def test_one_thread_and_two_give_the_same_transitions() -> None:
    runs = []
    for threads in (1, 2):
        venv = pirate_hrl.make_vec(3, "skill", skill="clamp-drive", state_set="visual", threads=threads)
        assert venv.threads == threads
        obs, _ = venv.reset(seed=[5, 6, 7])
        out = [obs]
        for a in _actions(3, 10):
            obs, reward, _, _, info = venv.step(a)
            out += [obs, reward, info["progress_m"]]
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_master_vector_env_takes_skill_indices() -> None:
    venv = pirate_hrl.make_vec(2, "master", state_set="kinematic", max_steps=100)
    assert venv.single_action_space == gym.spaces.Discrete(3)
    venv.reset(seed=0)
    obs, reward, _, _, info = venv.step(np.array([0, 1]))
    assert info["skill"].tolist() == ["clamp-drive", "enter-turn"]
    # Clamp Drive runs its 30 steps; the scripted Enter Turn, with no bend ahead, says at
    # once that it is done, which ends its option early.
    assert info["steps"][0] == 30 and 1 <= info["steps"][1] < 30
    with pytest.raises(ValueError, match=r"env 1: the skill is an index 0 \(clamp-drive\)"):
        venv.step(np.array([0, 3]))


def test_simul_vector_env_takes_skills_and_set_points() -> None:
    venv = pirate_hrl.make_vec(2, "simul", state_set="kinematic", threads=2)
    venv.reset(seed=4)
    obs, _, _, _, info = venv.step({"skill": np.array([1, 2]), "action": np.ones((2, 12))})
    assert info["skill"].tolist() == ["enter-turn", "exit-turn"]
    # Enter Turn holds w4..w6, Exit Turn w1..w3 (Table II).
    # The previous action is the kinematic set's last block, in either frame.
    assert obs[0, -9:-6].tolist() == [0, 0, 0] and obs[1, -12:-9].tolist() == [0, 0, 0]


def test_bad_vector_input_is_refused() -> None:
    venv = pirate_hrl.make_vec(2, "flat", scenario="straight-2m", state_set="kinematic")
    with pytest.raises(pirate_hrl.ResetNeeded, match="before reset"):
        venv.step(np.zeros((2, 12)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 11\)"):
        venv.step(np.zeros((2, 11)))
    bad = np.zeros((2, 12))
    bad[1, 8] = np.inf
    with pytest.raises(ValueError, match=r"env 1: action\[8\] \(J3\) is inf"):
        venv.step(bad)
    with pytest.raises(ValueError, match="or 2 seeds"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="num_envs"):
        pirate_hrl.make_vec(0)
    venv.step(np.zeros((2, 12)))


def test_make_vec_through_gymnasium_builds_the_native_vector_env() -> None:
    venv = gym.make_vec(
        pirate_hrl.FLAT_ID,
        num_envs=2,
        vectorization_mode="vector_entry_point",
        scenario="straight-2m",
        state_set="kinematic",
    )
    assert isinstance(venv, pirate_hrl.PirateVectorEnv)
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (2, 90) and venv.observation_space.shape == (2, 90)
    assert venv.action_space.shape == (2, 12)
    venv.step(venv.action_space.sample())
