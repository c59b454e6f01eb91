"""Decoding the native module's batch tuples (``python/src/convert.rs``) into numpy arrays
and Gymnasium info dicts."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class Batch:
    """``n`` transitions as arrays."""

    obs: np.ndarray
    """``(n, obs_len)`` float32."""
    reward: np.ndarray
    """``(n,)`` float32."""
    terminated: np.ndarray
    """``(n,)`` bool."""
    truncated: np.ndarray
    """``(n,)`` bool."""
    info: dict[str, np.ndarray]
    """Per key an ``(n,)`` or ``(n, width)`` array (``object`` for text)."""


def decode(raw: tuple[Any, ...], n: int, obs_len: int) -> Batch:
    """The batch of ``n`` transitions in ``raw``."""
    obs, reward, terminated, truncated, columns = raw
    info: dict[str, np.ndarray] = {}
    for key, dtype, width, column in columns:
        if dtype == "str":
            values = np.empty(n, dtype=object)
            values[:] = column
        else:
            values = np.frombuffer(column, dtype=dtype).copy()
            if width > 1:
                values = values.reshape(n, width)
        info[key] = values
    return Batch(
        obs=np.frombuffer(obs, dtype=np.float32).reshape(n, obs_len).copy(),
        reward=np.frombuffer(reward, dtype=np.float32).copy(),
        terminated=np.frombuffer(terminated, dtype=np.bool_).copy(),
        truncated=np.frombuffer(truncated, dtype=np.bool_).copy(),
        info=info,
    )


def single_info(batch: Batch) -> dict[str, Any]:
    """The info dict of a one-transition batch: Python scalars, small arrays, text or None."""
    out: dict[str, Any] = {}
    for key, values in batch.info.items():
        v = values[0]
        out[key] = v.item() if isinstance(v, np.generic) else v
    return out


def vector_info(batch: Batch) -> dict[str, np.ndarray]:
    """Gymnasium's vector info: every key's array with its ``_key`` mask (all set)."""
    out: dict[str, np.ndarray] = {}
    n = batch.reward.shape[0]
    for key, values in batch.info.items():
        out[key] = values
        out[f"_{key}"] = np.ones(n, dtype=np.bool_)
    return out
