"""Environment options: checks the Python-side types and writes the JSON spec the native
module builds an environment from (the Rust side checks the values and refuses unknown
fields)."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import Any, Union

from . import _native

#: A scenario: a bundled scenario's name, or a path to a ``.toml`` scenario file.
Scenario = Union[str, "os.PathLike[str]"]

#: Where a master env's skills come from: ``"scripted"``, a master or skill card (name or
#: path), a mapping from each skill name to a source, or a sequence of three sources in the
#: master's action order; a source is ``"scripted"``, a skill card's name in the models
#: directory, or a path to a card (``.json``) or its model (``.onnx``).
Skills = Union[str, "os.PathLike[str]", Mapping[str, Any], Sequence[Any]]

STATE_SETS = ("kinematic", "visual")


def _source(value: Any, what: str) -> str:
    if isinstance(value, (str, os.PathLike)):
        return os.fspath(value)
    raise ValueError(f"{what} must be a string or a path, got {value!r}")


def _skills(skills: Skills) -> str | dict[str, str]:
    names = _native.skill_names()
    if isinstance(skills, (str, os.PathLike)):
        return os.fspath(skills)
    if isinstance(skills, Mapping):
        return {str(k): _source(v, f"skills[{k!r}]") for k, v in skills.items()}
    if isinstance(skills, Sequence) and len(skills) == len(names):
        return {n: _source(v, f"skills[{i}]") for i, (n, v) in enumerate(zip(names, skills, strict=True))}
    raise ValueError(
        f"skills must be 'scripted', a card, a mapping of {', '.join(names)} to sources, "
        f"or a sequence of three sources; got {skills!r}"
    )


def spec_json(
    kind: str,
    *,
    scenario: Scenario | None,
    state_set: str,
    noise: float,
    max_steps: int | None,
    depth: tuple[int, int] | None,
    skill: str | None = None,
    skills: Skills | None = None,
    models_dir: str | os.PathLike[str] | None = None,
) -> str:
    """The JSON spec of an environment; ``ValueError`` names a bad option."""
    if state_set not in STATE_SETS:
        raise ValueError(f"state_set must be 'kinematic' or 'visual', got {state_set!r}")
    spec: dict[str, Any] = {"kind": kind, "state_set": state_set}
    if scenario is not None:
        spec["scenario"] = _source(scenario, "scenario")
    if isinstance(noise, bool) or not isinstance(noise, (int, float)):
        raise ValueError(f"noise must be a number (a level k of NoiseConfig::scaled), got {noise!r}")
    spec["noise"] = float(noise)
    if max_steps is not None:
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps <= 0:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        spec["max_steps"] = max_steps
    if depth is not None:
        if (
            not isinstance(depth, Sequence)
            or len(depth) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in depth)
        ):
            raise ValueError(f"depth must be (width, height), got {depth!r}")
        spec["depth"] = {"width": depth[0], "height": depth[1]}
    if skill is not None:
        spec["skill"] = skill
    if skills is not None:
        spec["skills"] = _skills(skills)
    if models_dir is not None:
        spec["models_dir"] = _source(models_dir, "models_dir")
    return json.dumps(spec)


def check_seed(seed: Any) -> int | None:
    """``seed`` if it is ``None`` or a non-negative integer below 2**64."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be None or an integer in [0, 2**64), got {seed!r}")
    return int(seed)
