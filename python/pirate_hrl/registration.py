"""Gymnasium registration of the three environments (done on ``import pirate_hrl``):
``gymnasium.make("pirate_hrl/PirateEnv-v0", scenario=...)``, ``pirate_hrl/PirateSkill-v0``
(``skill=...``), ``pirate_hrl/PirateMaster-v0`` (``skills=...``) and
``pirate_hrl/PirateSimul-v0``; ``gymnasium.make_vec`` of any of them builds the native
vector env (:class:`~pirate_hrl.vector.PirateVectorEnv`).
Step limits are the environments' own (they truncate), so no ``TimeLimit`` is added."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from .vector import PirateVectorEnv

FLAT_ID = "pirate_hrl/PirateEnv-v0"
SKILL_ID = "pirate_hrl/PirateSkill-v0"
MASTER_ID = "pirate_hrl/PirateMaster-v0"
SIMUL_ID = "pirate_hrl/PirateSimul-v0"


def flat_vector(num_envs: int, **options: Any) -> PirateVectorEnv:
    """The native vector env of flat envs."""
    return PirateVectorEnv(num_envs, "flat", **options)


def skill_vector(num_envs: int, **options: Any) -> PirateVectorEnv:
    """The native vector env of skill envs."""
    return PirateVectorEnv(num_envs, "skill", **options)


def master_vector(num_envs: int, **options: Any) -> PirateVectorEnv:
    """The native vector env of master envs."""
    return PirateVectorEnv(num_envs, "master", **options)


def simul_vector(num_envs: int, **options: Any) -> PirateVectorEnv:
    """The native vector env of HRL SIMUL envs."""
    return PirateVectorEnv(num_envs, "simul", **options)


def register_envs() -> None:
    """Registers the four ids (again harmlessly)."""
    for env_id, entry, vector in (
        (FLAT_ID, "pirate_hrl.env:PirateEnv", flat_vector),
        (SKILL_ID, "pirate_hrl.env:SkillEnv", skill_vector),
        (MASTER_ID, "pirate_hrl.env:MasterEnv", master_vector),
        (SIMUL_ID, "pirate_hrl.env:SimulEnv", simul_vector),
    ):
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=entry, vector_entry_point=vector)
