"""pirate_hrl: the PIRATE in-pipe inspection robot (simulated in Rust on rapier3d) as
Gymnasium environments.

- :func:`make` / :class:`PirateEnv`: the robot, 12 set-points in the Table I modes;
- :func:`make_skill` / :class:`SkillEnv`: one skill under its Table II mask and modes;
- :func:`make_master` / :class:`MasterEnv`: a master choosing a skill every 30 steps;
- :func:`make_simul` / :class:`SimulEnv`: HRL SIMUL, a skill and its set-points each step;
- :func:`make_vec` / :class:`PirateVectorEnv`: many of one kind on Rust threads;
- :func:`export_onnx`: a PyTorch (or Stable-Baselines3) policy to ``NAME.onnx`` +
  ``NAME.json`` per ``policies/ONNX.md``, an agent of ``pirate eval`` by its name.

Bad input raises ``ValueError`` naming the problem; stepping outside an episode raises
:class:`ResetNeeded` (a ``RuntimeError``).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from . import _native
from ._native import ResetNeeded
from ._options import Scenario, Skills
from .env import MasterEnv, PirateEnv, SimulEnv, SkillEnv
from .export import export_onnx
from .registration import FLAT_ID, MASTER_ID, SIMUL_ID, SKILL_ID, register_envs
from .spaces import ACTUATORS, KINEMATIC_LEN, SKILLS, split_observation
from .vector import PirateVectorEnv

try:
    __version__ = version("pirate-hrl")
except PackageNotFoundError:
    __version__ = "0+unknown"

__all__ = [
    "ACTUATORS",
    "FLAT_ID",
    "KINEMATIC_LEN",
    "MASTER_ID",
    "SKILLS",
    "SIMUL_ID",
    "SKILL_ID",
    "MasterEnv",
    "PirateEnv",
    "PirateVectorEnv",
    "ResetNeeded",
    "SimulEnv",
    "SkillEnv",
    "export_onnx",
    "make",
    "make_master",
    "make_simul",
    "make_skill",
    "make_vec",
    "models_dir",
    "scenarios",
    "split_observation",
]

register_envs()


def make(
    scenario: Scenario = "dynamic-5-junction",
    state_set: str = "visual",
    *,
    seed: int | None = None,
    noise: float = 0.0,
    **options: Any,
) -> PirateEnv:
    """The robot in ``scenario`` (a bundled name or a ``.toml`` path); see :class:`PirateEnv`."""
    return PirateEnv(scenario, state_set, seed=seed, noise=noise, **options)


def make_skill(
    skill: str = "clamp-drive", state_set: str = "visual", *, seed: int | None = None, **options: Any
) -> SkillEnv:
    """One skill in its training episode; see :class:`SkillEnv`."""
    return SkillEnv(skill, state_set, seed=seed, **options)


def make_master(
    skills: Skills = "scripted", state_set: str = "visual", *, seed: int | None = None, **options: Any
) -> MasterEnv:
    """A master over ``skills``; see :class:`MasterEnv`."""
    return MasterEnv(skills, state_set, seed=seed, **options)


def make_simul(state_set: str = "visual", *, seed: int | None = None, **options: Any) -> SimulEnv:
    """HRL SIMUL's environment; see :class:`SimulEnv`."""
    return SimulEnv(state_set, seed=seed, **options)


def make_vec(
    num_envs: int, kind: str = "flat", *, threads: int | None = None, **options: Any
) -> PirateVectorEnv:
    """``num_envs`` envs of ``kind`` on ``threads`` Rust threads; see :class:`PirateVectorEnv`."""
    return PirateVectorEnv(num_envs, kind, threads=threads, **options)


def scenarios() -> list[str]:
    """The bundled scenarios' names."""
    return list(_native.scenario_names())


def models_dir() -> str:
    """Where agents' model cards are read from: ``$PIRATE_MODELS_DIR`` or the repository's
    ``policies/models``."""
    return _native.models_dir()
