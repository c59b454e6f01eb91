"""Stable-Baselines3 end to end: PPO trains a few thousand steps on the Clamp Drive skill
env, ``export_onnx`` exports its actor, the ONNX graph computes SB3's own deterministic
action, and ``pirate eval --scenario skill-clamp-drive`` drives with the exported agent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx.reference
from conftest import evaluate
from stable_baselines3 import PPO

import pirate_hrl

STEPS = 2048


def test_sb3_ppo_trains_exports_and_drives_in_pirate_eval(models_dir: Path) -> None:
    env = pirate_hrl.make_skill("clamp-drive", "kinematic", seed=1000)
    model = PPO("MlpPolicy", env, n_steps=512, batch_size=128, n_epochs=2, seed=1, device="cpu", verbose=0)
    model.learn(total_timesteps=STEPS)
    assert model.num_timesteps == STEPS
    path = pirate_hrl.export_onnx(
        model,
        "sb3-clamp-drive",
        models_dir=models_dir,
        card={
            "role": "skill",
            "skill": "clamp-drive",
            "state_set": "kinematic",
            "frame": env.unwrapped.config["frame"],
            "training": {
                "command": "python -m pytest python/tests/test_sb3.py",
                "seed": 1,
                "steps": STEPS,
                "config": "SB3 PPO defaults, n_steps 512",
            },
        },
    )
    obs, _ = env.reset(seed=3)
    mean, log_std = onnx.reference.ReferenceEvaluator(str(path)).run(None, {"obs": obs[None]})
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(np.clip(mean[0], -1, 1), action, atol=1e-5)
    np.testing.assert_allclose(log_std[0], model.policy.log_std.detach().numpy(), atol=1e-6)
    report = evaluate("skill-clamp-drive", "sb3-clamp-drive", models_dir)
    (episode,) = report["episodes"]
    assert episode["reason"] in ("success", "step_limit"), episode
