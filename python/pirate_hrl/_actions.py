"""Actions from Python values to the float32 bytes the native module takes, refusing a wrong
shape or a non-number with ``ValueError`` (NaN and the range are checked in Rust).
:func:`encoder` picks the conversion of an action kind."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np


def _array(action: Any, what: str) -> np.ndarray:
    try:
        a = np.asarray(action)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what} is not an array of numbers: {e}") from None
    if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"{what} must hold numbers, got dtype {a.dtype}")
    return a


def continuous(action: Any, shape: tuple[int, ...]) -> bytes:
    """The bytes of set-points of ``shape`` (``(12,)``, or ``(n, 12)`` for a vector env)."""
    a = _array(action, "the action")
    if a.shape != shape:
        raise ValueError(f"the action has shape {a.shape}, this environment takes {shape}")
    return np.ascontiguousarray(a, dtype=np.float32).tobytes()


def discrete(action: Any, n: int | None) -> bytes:
    """The bytes of a master's skill index (``n`` indices for a vector env of ``n``)."""
    a = _array(action, "the action")
    shape = () if n is None else (n,)
    if a.shape != shape and not (n is None and a.shape == (1,)):
        raise ValueError(
            f"the action has shape {a.shape}, this master environment takes "
            f"{'one skill index' if n is None else f'shape {shape}'}"
        )
    return np.ascontiguousarray(a.reshape(-1), dtype=np.float32).tobytes()


def skill_and_action(action: Any, n: int | None) -> bytes:
    """The bytes of HRL SIMUL actions: ``{"skill": index, "action": 12 set-points}`` (for a
    vector env of ``n``, ``n`` indices and an ``(n, 12)`` array), as the index followed by the
    set-points."""
    if not isinstance(action, Mapping) or set(action) != {"skill", "action"}:
        raise ValueError(f"an HRL SIMUL action is a dict with 'skill' and 'action', got {action!r}")
    skills = np.frombuffer(discrete(action["skill"], n), dtype=np.float32).reshape(-1, 1)
    values = np.frombuffer(continuous(action["action"], (12,) if n is None else (n, 12)), dtype=np.float32)
    return np.concatenate([skills, values.reshape(-1, 12)], axis=1).tobytes()


def encoder(kind: str, n: int | None) -> Callable[[Any], bytes]:
    """The conversion of actions of ``kind`` (``continuous``, ``skill``, ``skill_and_action``)
    for a single env (``n`` None) or a vector env of ``n``."""
    if kind == "skill":
        return lambda a: discrete(a, n)
    if kind == "skill_and_action":
        return lambda a: skill_and_action(a, n)
    shape = (12,) if n is None else (n, 12)
    return lambda a: continuous(a, shape)
