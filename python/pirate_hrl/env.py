"""The PIRATE environments as ``gymnasium.Env``: the robot (:class:`PirateEnv`), one skill
(:class:`SkillEnv`), a master over the three skills (:class:`MasterEnv`) and HRL SIMUL's
robot under the skill each step names (:class:`SimulEnv`), each the Rust environment of the
training crate behind the native module, stepped with the GIL released.

Seeds: ``reset(seed=s)`` starts the episode the Rust environment's ``reset(s)`` starts (for a
dynamic scenario, network ``s``: the one ``pirate eval --seed s`` sees). ``reset()`` without a
seed takes the next seed of the stream the last seed started (the trainer's episode seeds,
1000 and above); a ``seed`` given to the constructor is the first reset's.
"""

from __future__ import annotations

import json
import os
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from . import _native
from ._actions import encoder
from ._batch import Batch, decode, single_info
from ._options import Scenario, Skills, check_seed, spec_json
from .spaces import action_space, observation_space

RENDER_MODES = ["rgb_array"]


class _NativeEnv(gym.Env[np.ndarray, Any]):
    """What the three environments share: the native env, spaces, reset, step and render."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 20}

    def _start(self, spec: str, seed: int | None, render_mode: str | None) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._native = _native.NativeEnv(spec)
        d = self._native.describe()
        self._description = d
        self._obs_len: int = d.obs_len
        self._first_seed = check_seed(seed)
        self.observation_space = observation_space(d.state_set, d.depth_size, d.frame)
        self.action_space = action_space(d.action_kind)
        self._encode = encoder(d.action_kind, None)

    @property
    def state_set(self) -> str:
        """``"kinematic"`` or ``"visual"``."""
        return self._description.state_set

    @property
    def depth_size(self) -> tuple[int, int]:
        """The depth camera's ``(width, height)``."""
        return self._description.depth_size

    @property
    def scenario(self) -> str:
        """The scenario's name or path."""
        return self._description.scenario

    @property
    def config(self) -> dict[str, Any]:
        """The Rust environment's configuration (``pirate_sim::env::EnvConfig``, through JSON,
        so a non-finite value, such as the wheels' unlimited range, reads ``None``)."""
        return json.loads(self._description.config_json)

    def _batch(self, raw: tuple[Any, ...]) -> Batch:
        return decode(raw, 1, self._obs_len)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; ``options`` takes no keys."""
        seed = check_seed(seed)
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        if options:
            raise ValueError(f"reset() takes no options, got {sorted(options)}")
        super().reset(seed=seed)
        b = self._batch(self._native.reset(seed))
        return b.obs[0], single_info(b)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step; ``ValueError`` for a bad action, ``ResetNeeded`` outside an episode."""
        b = self._batch(self._native.step(self._encode(action)))
        return (
            b.obs[0],
            float(b.reward[0]),
            bool(b.terminated[0]),
            bool(b.truncated[0]),
            single_info(b),
        )

    def depth_image(self) -> np.ndarray:
        """The depth image now, ``(height, width)`` float32 in [0, 1] (the observation's own
        in the visual state set, rendered noise-free in the kinematic one)."""
        width, height = self.depth_size
        return np.frombuffer(self._native.depth_image(), dtype=np.float32).reshape(height, width)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the depth image as ``(height, width, 3)`` uint8 grey, 255 × depth
        (black at the camera, white at range)."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        width, height = self.depth_size
        return np.frombuffer(self._native.render_rgb(), dtype=np.uint8).reshape(height, width, 3)


class PirateEnv(_NativeEnv):
    """The robot in a pipe network: 12 set-points in [-1, 1] (``w1..w6, J1..J6``) in the
    paper's Table I control modes; reward: progress along the pipe (m); the episode ends at
    the end point (terminated), on divergence (terminated) or at the step limit (truncated).
    """

    def __init__(
        self,
        scenario: Scenario = "dynamic-5-junction",
        state_set: str = "visual",
        *,
        seed: int | None = None,
        noise: float = 0.0,
        max_steps: int | None = None,
        depth: tuple[int, int] | None = None,
        render_mode: str | None = None,
    ) -> None:
        """``scenario``: a bundled scenario's name or a ``.toml`` path; ``noise``: level k of
        ``NoiseConfig::scaled(k)``; ``max_steps``: the step limit (default: the scenario's);
        ``depth``: the visual state set's ``(width, height)`` (default 32×32)."""
        spec = spec_json(
            "flat", scenario=scenario, state_set=state_set, noise=noise, max_steps=max_steps, depth=depth
        )
        self._start(spec, seed, render_mode)


class SkillEnv(_NativeEnv):
    """One skill (``clamp-drive``, ``enter-turn``, ``exit-turn``): 12 set-points under the
    skill's Table II mask (unused components ignored) and control modes, in the skill's
    episode as its Rust training env has it (``policies/configs/hrl-visual-SKILL.toml``: one
    stretch of the skill inside a task the scripted agent runs, from where the rules hand it
    control to its goal or until it has lost it, with the config's shaping rewards) unless
    overridden; resets without a seed take a task's stretches in turn, as the trainer does."""

    def __init__(
        self,
        skill: str = "clamp-drive",
        state_set: str = "visual",
        *,
        scenario: Scenario | None = None,
        seed: int | None = None,
        noise: float = 0.0,
        max_steps: int | None = None,
        depth: tuple[int, int] | None = None,
        render_mode: str | None = None,
    ) -> None:
        """As :class:`PirateEnv`; ``scenario`` and ``max_steps`` default to the skill's
        training config (``skill-stretches-long-lead`` and ``skill-stretches-climbing`` on
        every other task; a stretch is cut after 400 steps)."""
        spec = spec_json(
            "skill",
            scenario=scenario,
            state_set=state_set,
            noise=noise,
            max_steps=max_steps,
            depth=depth,
            skill=skill,
        )
        self.skill = skill
        self._start(spec, seed, render_mode)


class MasterEnv(_NativeEnv):
    """A master over three skills: an action is a skill's index (``Discrete(3)``:
    clamp-drive, enter-turn, exit-turn); the chosen skill runs 30 control steps, or fewer if
    it says it is done or the episode ends, and the reward is the sum over them. Scenario and
    step limit default to the HRL VISUAL master's training config (``dynamic-5-junction``,
    6000 control steps, robot frame). ``info["skill"]`` names the skill that ran."""

    def __init__(
        self,
        skills: Skills = "scripted",
        state_set: str = "visual",
        *,
        scenario: Scenario | None = None,
        seed: int | None = None,
        noise: float = 0.0,
        max_steps: int | None = None,
        depth: tuple[int, int] | None = None,
        models_dir: str | os.PathLike[str] | None = None,
        render_mode: str | None = None,
    ) -> None:
        """``skills``: ``"scripted"``; a master or skill card (name in ``models_dir`` or path);
        a mapping of each skill name to ``"scripted"``, a skill card's name or a path to a card
        or ``.onnx`` model; or three such sources in action order. ``models_dir`` defaults to
        ``$PIRATE_MODELS_DIR`` or the repository's ``policies/models``."""
        spec = spec_json(
            "master",
            scenario=scenario,
            state_set=state_set,
            noise=noise,
            max_steps=max_steps,
            depth=depth,
            skills=skills,
            models_dir=models_dir,
        )
        self._start(spec, seed, render_mode)


class SimulEnv(_NativeEnv):
    """HRL SIMUL's environment, for a trainer that learns the master and the three skills
    together: an action is ``{"skill": index, "action": 12 set-points}``, and the named
    skill's Table II mask and modes are applied to the set-points (the trainer's master picks
    the skill, e.g. every 30 steps). Scenario, step limit and rewards default to the Rust HRL
    SIMUL config (``dynamic-5-junction``, 3000 steps). ``info["skill"]`` names the skill."""

    def __init__(
        self,
        state_set: str = "visual",
        *,
        scenario: Scenario | None = None,
        seed: int | None = None,
        noise: float = 0.0,
        max_steps: int | None = None,
        depth: tuple[int, int] | None = None,
        render_mode: str | None = None,
    ) -> None:
        """As :class:`PirateEnv`, with the HRL SIMUL config's scenario and step limit."""
        spec = spec_json(
            "simul", scenario=scenario, state_set=state_set, noise=noise, max_steps=max_steps, depth=depth
        )
        self._start(spec, seed, render_mode)
