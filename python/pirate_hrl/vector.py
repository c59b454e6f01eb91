"""The native vector environment: ``n`` PIRATE environments of one kind stepped together on
Rust threads with the GIL released, as a ``gymnasium.vector.VectorEnv``.

Autoreset is Gymnasium 1.x's default mode, ``AutoresetMode.NEXT_STEP`` (in
``metadata["autoreset_mode"]``): when sub-env ``i``'s episode ends in a step, that step
returns the episode's last observation with ``terminated[i]`` or ``truncated[i]`` set; in
the next step sub-env ``i`` is reset instead of stepped (its action is ignored) and returns
the new episode's first observation, reward 0, both flags false and the reset's info.

Seeds: ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (Gymnasium's convention; a list
gives one seed per sub-env); every later episode of sub-env ``i``, autoreset or not, takes
the next seed of its stream, so a seeded run is reproducible.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from ._actions import encoder
from ._batch import Batch, decode, vector_info
from ._options import Scenario, Skills, check_seed, spec_json
from .spaces import action_space, observation_space

KINDS = ("flat", "skill", "master", "simul")


class PirateVectorEnv(VectorEnv):
    """``num_envs`` environments of one kind (``flat``, ``skill``, ``master`` or ``simul``) on
    ``threads`` Rust threads (default: as many as envs, at most the CPU count)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        kind: str = "flat",
        *,
        threads: int | None = None,
        scenario: Scenario | None = None,
        state_set: str = "visual",
        noise: float = 0.0,
        max_steps: int | None = None,
        depth: tuple[int, int] | None = None,
        skill: str | None = None,
        skills: Skills | None = None,
        models_dir: str | os.PathLike[str] | None = None,
    ) -> None:
        """The options are those of :class:`~pirate_hrl.PirateEnv`, :class:`~pirate_hrl.SkillEnv`
        (``skill``, default ``clamp-drive``), :class:`~pirate_hrl.MasterEnv` (``skills``,
        ``models_dir``) and :class:`~pirate_hrl.SimulEnv`."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if threads is None:
            threads = max(1, min(num_envs, os.cpu_count() or 1))
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ValueError(f"threads must be a positive integer, got {threads!r}")
        if kind == "flat" and scenario is None:
            scenario = "dynamic-5-junction"
        spec = spec_json(
            kind,
            scenario=scenario,
            state_set=state_set,
            noise=noise,
            max_steps=max_steps,
            depth=depth,
            skill=(skill or "clamp-drive") if kind == "skill" else skill,
            skills=("scripted" if skills is None else skills) if kind == "master" else skills,
            models_dir=models_dir,
        )
        self._native = _native.NativeVectorEnv(spec, num_envs, threads)
        d = self._native.describe()
        self.num_envs = num_envs
        self.threads = threads
        self._obs_len: int = d.obs_len
        self._encode = encoder(d.action_kind, num_envs)
        self.depth_size: tuple[int, int] = d.depth_size
        self.single_observation_space = observation_space(d.state_set, d.depth_size, d.frame)
        self.single_action_space = action_space(d.action_kind)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def _seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int) and not isinstance(seed, bool):
            return [check_seed(seed + i) for i in range(self.num_envs)]
        if isinstance(seed, Sequence) and len(seed) == self.num_envs:
            return [check_seed(s) for s in seed]
        raise ValueError(f"seed must be None, an integer or {self.num_envs} seeds, got {seed!r}")

    def _result(self, raw: tuple[Any, ...]) -> Batch:
        return decode(raw, self.num_envs, self._obs_len)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every sub-env; ``options`` takes no keys."""
        seeds = self._seeds(seed)
        if options:
            raise ValueError(f"reset() takes no options, got {sorted(options)}")
        super().reset(seed=seeds[0])
        b = self._result(self._native.reset(seeds))
        return b.obs, vector_info(b)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every sub-env (with ``NEXT_STEP`` autoreset); ``actions`` is ``(n, 12)``,
        ``(n,)`` skill indices for masters, or ``{"skill": (n,), "action": (n, 12)}`` for HRL
        SIMUL."""
        b = self._result(self._native.step(self._encode(actions)))
        return (
            b.obs,
            b.reward.astype(np.float64),
            b.terminated,
            b.truncated,
            vector_info(b),
        )
