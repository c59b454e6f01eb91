"""Bad input from Python raises a clear exception naming the problem — never a crash — and
the environment goes on working afterwards."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pirate_hrl


@pytest.fixture
def env() -> pirate_hrl.PirateEnv:
    e = pirate_hrl.make("straight-2m", "kinematic")
    e.reset(seed=0)
    return e


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros(11), r"shape \(11,\), this environment takes \(12,\)"),
        (np.zeros((1, 12)), r"shape \(1, 12\)"),
        ([0.0] * 13, r"shape \(13,\)"),
        (np.full(12, np.nan), r"action\[0\] \(w1\) is NaN: actions must be finite"),
        (np.array([0.0] * 11 + [-np.inf]), r"action\[11\] \(J6\) is -inf"),
        (["a"] * 12, "must hold numbers"),
        (np.ones(12, dtype=bool), "must hold numbers"),
        (None, "must hold numbers"),
    ],
)
def test_bad_actions_raise_value_error(env: pirate_hrl.PirateEnv, action: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        env.step(action)
    obs, *_ = env.step(np.zeros(12))
    assert obs.shape == (90,)


def test_out_of_range_actions_are_clamped(env: pirate_hrl.PirateEnv) -> None:
    obs, *_ = env.step(np.full(12, 5.0))
    np.testing.assert_array_equal(obs[78:90], np.ones(12, dtype=np.float32))


@pytest.mark.parametrize("action", [3, -1, 1.5, np.nan, [0, 1], "x"])
def test_bad_master_actions_raise_value_error(action: object) -> None:
    master = pirate_hrl.make_master(state_set="kinematic")
    master.reset(seed=0)
    with pytest.raises(ValueError):
        master.step(action)
    _, _, _, _, info = master.step(np.int64(2))
    assert info["skill"] == "exit-turn"


def test_step_before_reset_and_after_the_end() -> None:
    env = pirate_hrl.make("straight-2m", "kinematic", max_steps=2)
    with pytest.raises(pirate_hrl.ResetNeeded, match=r"step\(\) before reset\(\)"):
        env.step(np.zeros(12))
    assert issubclass(pirate_hrl.ResetNeeded, RuntimeError)
    with pytest.raises(pirate_hrl.ResetNeeded):
        env.depth_image()
    env.reset(seed=1)
    env.step(np.zeros(12))
    assert env.step(np.zeros(12))[3]
    with pytest.raises(pirate_hrl.ResetNeeded, match=r"after the episode ended \(step_limit\)"):
        env.step(np.zeros(12))
    env.reset()
    env.step(np.zeros(12))


def test_bad_scenarios_are_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="missing.toml: cannot read the file"):
        pirate_hrl.make(tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("name = 'broken'\n[network\n")
    with pytest.raises(ValueError, match="broken.toml: line 2"):
        pirate_hrl.make(broken)
    with pytest.raises(ValueError, match="unknown scenario.*eval-5-junction"):
        pirate_hrl.make("no-such-scenario")
    with pytest.raises(ValueError, match="scenario must be a string or a path"):
        pirate_hrl.make(3)  # type: ignore[arg-type]


def test_a_scenario_file_by_path_runs() -> None:
    path = Path(__file__).resolve().parents[2] / "scenarios" / "bend-1d.toml"
    env = pirate_hrl.make(path, "kinematic")
    env.reset(seed=0)
    assert env.step(np.zeros(12))[4]["network_length_m"] > 1


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: pirate_hrl.make(state_set="depth"), "state_set must be 'kinematic' or 'visual'"),
        (lambda: pirate_hrl.make(noise=-1.0), "noise must be a non-negative level"),
        (lambda: pirate_hrl.make(noise="high"), "noise must be a number"),
        (lambda: pirate_hrl.make(max_steps=0), "max_steps must be a positive integer"),
        (lambda: pirate_hrl.make(state_set="kinematic", depth=(8, 8)), "`depth` is only for the visual"),
        (lambda: pirate_hrl.make(depth=(0, 8)), "camera"),
        (lambda: pirate_hrl.make(render_mode="human"), "render_mode must be None or 'rgb_array'"),
        (lambda: pirate_hrl.make(seed=-1), "seed must be None or an integer"),
        (lambda: pirate_hrl.make_skill("fly"), "unknown variant `fly`"),
        (lambda: pirate_hrl.make_master(skills={"clamp-drive": "scripted"}), "skills must name exactly"),
        (lambda: pirate_hrl.make_master(skills="no-such-card"), "no-such-card.json: cannot read"),
        (lambda: pirate_hrl.make_master(skills=["scripted"] * 2), "skills must be 'scripted'"),
    ],
)
def test_bad_options_raise_value_error(make: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()  # type: ignore[operator]


def test_reset_options_and_seeds_are_checked(env: pirate_hrl.PirateEnv) -> None:
    with pytest.raises(ValueError, match="reset\\(\\) takes no options"):
        env.reset(options={"level": 3})
    with pytest.raises(ValueError, match="seed must be"):
        env.reset(seed=2**64)
    env.reset(seed=2**64 - 1, options={})


def test_the_interpreter_survives_a_run_of_bad_calls() -> None:
    script = """
import numpy as np, pirate_hrl
env = pirate_hrl.make("straight-2m", "kinematic")
for bad in (lambda: env.step(np.zeros(12)), lambda: env.step(np.full(12, np.nan))):
    try:
        bad()
    except (ValueError, RuntimeError):
        pass
    env.reset(seed=0)
print("alive", env.step(np.zeros(12))[4]["steps"])
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "alive 1"
