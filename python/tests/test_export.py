"""PyTorch policies into the tool: ``export_onnx`` writes a model and card per
``policies/ONNX.md`` that the tool's loader accepts (or refuses at export, with its
message), and the exported models drive — as skills of a Python master env, and as agents of
``pirate eval`` found through ``PIRATE_MODELS_DIR``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from conftest import evaluate

import pirate_hrl

KINEMATIC_ROBOT_LEN = pirate_hrl.spaces.KINEMATIC_ROBOT_LEN

TRAINING = {
    "command": "python -m pytest python/tests/test_export.py",
    "seed": 1,
    "steps": 0,
    "config": "none",
}


class Gaussian(torch.nn.Module):
    """obs → (mean, log_std), a state-independent log std."""

    def __init__(self, obs_len: int, width: int = 12) -> None:
        super().__init__()
        torch.manual_seed(0)
        self.layer = torch.nn.Linear(obs_len, width)
        self.log_std = torch.nn.Parameter(torch.full((12,), -0.5))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.tanh(self.layer(obs)), self.log_std.expand(obs.shape[0], 12)


class Logits(torch.nn.Module):
    """obs → logits favouring Clamp Drive."""

    def __init__(self, obs_len: int) -> None:
        super().__init__()
        self.layer = torch.nn.Linear(obs_len, 3)
        torch.nn.init.zeros_(self.layer.weight)
        with torch.no_grad():
            self.layer.bias.copy_(torch.tensor([1.0, 0.0, 0.0]))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.layer(obs)


def _card(**fields: Any) -> dict[str, Any]:
    return {"training": TRAINING, **fields}


def test_flat_export_is_an_agent_of_pirate_eval(models_dir: Path) -> None:
    path = pirate_hrl.export_onnx(
        Gaussian(90),
        "tiny-flat",
        models_dir=models_dir,
        card=_card(role="flat", state_set="kinematic", notes="a test"),
    )
    assert path == models_dir / "tiny-flat.onnx"
    card = json.loads((models_dir / "tiny-flat.json").read_text())
    assert card == {
        "name": "tiny-flat",
        "role": "flat",
        "state_set": "kinematic",
        "obs_len": 90,
        "training": TRAINING,
        "notes": "a test",
    }
    (episode,) = evaluate("straight-2m", "tiny-flat", models_dir)["episodes"]
    assert episode["reason"] in ("success", "step_limit", "diverged"), episode


def test_exported_skills_and_master_drive(models_dir: Path) -> None:
    skill = pirate_hrl.export_onnx(
        Gaussian(KINEMATIC_ROBOT_LEN + 16 * 16),
        models_dir / "tiny-enter-turn.onnx",
        card=_card(
            role="skill", skill="enter-turn", state_set="visual", frame="robot", depth={"width": 16, "height": 16}
        ),
    )
    master = pirate_hrl.export_onnx(
        Logits(KINEMATIC_ROBOT_LEN),
        models_dir / "tiny-master",
        card=_card(
            role="master",
            state_set="kinematic",
            frame="robot",
            skills={"clamp-drive": "scripted", "enter-turn": "tiny-enter-turn", "exit-turn": "scripted"},
        ),
    )
    assert json.loads(master.with_suffix(".json").read_text())["skills"]["enter-turn"] == "tiny-enter-turn"
    # The skill drives in a Python master env (by path, and through the master's card) ...
    for skills in (
        {"clamp-drive": "scripted", "enter-turn": str(skill), "exit-turn": "scripted"},
        str(master),
    ):
        env = pirate_hrl.make_master(skills, "visual", depth=(16, 16), max_steps=60)
        env.reset(seed=0)
        _, reward, _, _, info = env.step(1)
        assert info["skill"] == "enter-turn" and np.isfinite(reward)
    # ... and the master is an agent of pirate eval.
    evaluate("bend-1d", "tiny-master", models_dir)


def test_skill_models_must_fit_their_slot_and_the_env(models_dir: Path) -> None:
    pirate_hrl.export_onnx(
        Gaussian(KINEMATIC_ROBOT_LEN + 32 * 32),
        models_dir / "visual-clamp",
        card=_card(role="skill", skill="clamp-drive", state_set="visual", frame="robot"),
    )
    with pytest.raises(ValueError, match="is a clamp-drive skill, not enter-turn"):
        pirate_hrl.make_master(["scripted", "visual-clamp", "scripted"], "visual", models_dir=models_dir)
    with pytest.raises(ValueError, match="reads the visual state set, and this env is kinematic"):
        pirate_hrl.make_master(["visual-clamp", "scripted", "scripted"], "kinematic", models_dir=models_dir)
    with pytest.raises(ValueError, match="reads a 32x32 depth image, and this env's is 8x8"):
        pirate_hrl.make_master(
            ["visual-clamp", "scripted", "scripted"], "visual", depth=(8, 8), models_dir=models_dir
        )


@pytest.mark.parametrize(
    ("card", "message"),
    [
        (
            {"role": "flat", "state_set": "kinematic", "training": TRAINING, "colour": "red"},
            r"unknown card fields \['colour'\]",
        ),
        ({"role": "flat", "state_set": "kinematic"}, "`training` must be an object"),
        (
            {"role": "flat", "state_set": "kinematic", "training": {**TRAINING, "gpu": 1}},
            "exactly command, seed, steps, config",
        ),
        ({"role": "flat", "state_set": "kinematic", "training": {**TRAINING, "command": " "}}, "non-empty"),
        ({"role": "skill", "state_set": "kinematic", "training": TRAINING}, "a skill card's `skill`"),
        (
            {"role": "flat", "skill": "enter-turn", "state_set": "kinematic", "training": TRAINING},
            "only for role skill",
        ),
        ({"role": "flat", "state_set": "kinematic", "obs_len": 100, "training": TRAINING}, "gives 90"),
        (
            {
                "role": "flat",
                "state_set": "kinematic",
                "depth": {"width": 8, "height": 8},
                "training": TRAINING,
            },
            "only for the visual",
        ),
        (
            {"role": "flat", "state_set": "visual", "depth": {"width": 0, "height": 8}, "training": TRAINING},
            "depth.width",
        ),
        ({"role": "boss", "state_set": "kinematic", "training": TRAINING}, "`role` must be one of"),
        (
            {"name": "other", "role": "flat", "state_set": "kinematic", "training": TRAINING},
            "must equal the file name",
        ),
        (
            {"role": "flat", "state_set": "kinematic", "skills": {}, "training": TRAINING},
            "only for role master",
        ),
        ({"role": "flat", "state_set": "kinematic", "frame": "body", "training": TRAINING}, "`frame` must be"),
        (
            {"role": "flat", "state_set": "kinematic", "frame": "robot", "obs_len": 90, "training": TRAINING},
            "in the robot frame gives 89",
        ),
    ],
)
def test_bad_cards_are_refused_before_export(models_dir: Path, card: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        pirate_hrl.export_onnx(Gaussian(90), models_dir / "bad", card=card)
    assert list(models_dir.iterdir()) == []


def test_a_model_the_loader_refuses_is_not_left_behind(models_dir: Path) -> None:
    with pytest.raises(
        ValueError, match=r"output `mean` has shape \[1, 10\], the contract wants \[batch, 12\]"
    ):
        pirate_hrl.export_onnx(
            Gaussian(90, width=10), models_dir / "narrow", card=_card(role="flat", state_set="kinematic")
        )
    assert list(models_dir.iterdir()) == []


def test_a_robot_frame_skill_exports_and_a_policy_of_another_width_is_refused(models_dir: Path) -> None:
    env = pirate_hrl.make_skill("clamp-drive", "kinematic")
    frame = env.unwrapped.config["frame"]
    assert frame == "robot", "the skill envs train in the robot frame"
    card = _card(role="skill", skill="clamp-drive", state_set="kinematic", frame=frame)
    pirate_hrl.export_onnx(Gaussian(pirate_hrl.spaces.KINEMATIC_ROBOT_LEN), "tiny-robot", models_dir=models_dir, card=card)
    assert json.loads((models_dir / "tiny-robot.json").read_text())["obs_len"] == env.observation_space.shape[0]

    class WorldFramePolicy(Gaussian):
        observation_space = pirate_hrl.spaces.observation_space("kinematic", (32, 32), "world")

    with pytest.raises(ValueError, match="the policy takes 90 observation values, the card .kinematic, robot frame. gives 89"):
        pirate_hrl.export_onnx(WorldFramePolicy(90), "tiny-wrong", models_dir=models_dir, card=card)
    assert not (models_dir / "tiny-wrong.onnx").exists()
