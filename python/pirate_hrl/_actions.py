"""Actions from Python values to the float32 bytes the native module takes, refusing a wrong
shape or a non-number with ``ValueError`` (NaN and the range are checked in Rust)."""

from __future__ import annotations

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
