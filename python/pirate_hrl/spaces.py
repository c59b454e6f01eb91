"""The Gymnasium spaces of the PIRATE environments (``docs/observation.md``).

The observation is the flat float32 vector the Rust environment returns and the ONNX
contract's input ``obs`` takes (``policies/ONNX.md``): the kinematic values (90 in the world
frame, 89 in the robot's), then, for
the visual state set, the depth image row-major. Its bounds are per block: the previous
action in [-1, 1], the depth image in [0, 1], everything else unbounded. (A flat Box and not
a ``Dict``, so that a policy trained on it is exported as is.) Use
:func:`split_observation` to get the kinematic part and the depth image as an image.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from . import _native

#: Length of the kinematic state set in the world frame (the default frame).
KINEMATIC_LEN = sum(length for name, length, _, _ in _native.observation_blocks("kinematic", 0))

#: Length of the kinematic state set in the robot's own frame.
KINEMATIC_ROBOT_LEN = sum(
    length for name, length, _, _ in _native.observation_blocks("kinematic", 0, "robot")
)

#: The actuators in action order.
ACTUATORS: tuple[str, ...] = tuple(_native.actuator_names())

#: The skills in the master's action order.
SKILLS: tuple[str, ...] = tuple(_native.skill_names())


def observation_space(state_set: str, depth_size: tuple[int, int], frame: str = "world") -> spaces.Box:
    """The observation space of ``state_set`` in ``frame`` (``"world"`` or ``"robot"``) with a
    ``(width, height)`` depth image."""
    width, height = depth_size
    low: list[np.ndarray] = []
    high: list[np.ndarray] = []
    for _, length, lo, hi in _native.observation_blocks(state_set, width * height, frame):
        low.append(np.full(length, lo, dtype=np.float32))
        high.append(np.full(length, hi, dtype=np.float32))
    return spaces.Box(np.concatenate(low), np.concatenate(high), dtype=np.float32)


def action_space(kind: str) -> spaces.Space:
    """The action space of an action kind: ``continuous``, 12 set-points in [-1, 1]
    (``w1..w6, J1..J6``); ``skill``, a master's ``Discrete(3)``; ``skill_and_action``
    (HRL SIMUL), a ``Dict`` of both, ``{"skill": Discrete(3), "action": Box(12)}``."""
    setpoints = spaces.Box(-1.0, 1.0, shape=(len(ACTUATORS),), dtype=np.float32)
    if kind == "continuous":
        return setpoints
    if kind == "skill":
        return spaces.Discrete(len(SKILLS))
    return spaces.Dict({"skill": spaces.Discrete(len(SKILLS)), "action": setpoints})


def split_observation(obs: np.ndarray, depth_size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray | None]:
    """The kinematic values and the ``(height, width)`` depth image (``None`` if kinematic)
    of one observation, or of a batch along its first axis."""
    width, height = depth_size
    if obs.shape[-1] in (KINEMATIC_LEN, KINEMATIC_ROBOT_LEN):
        return obs, None
    kinematic_len = obs.shape[-1] - width * height
    return obs[..., :kinematic_len], obs[..., kinematic_len:].reshape(*obs.shape[:-1], height, width)
