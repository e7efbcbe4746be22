"""The plain simulation API that every controller and plant follows.

Time belongs to the simulator. At each control instant t_k = k·T_c the simulator hands the
controller a :class:`Measurement` (what the sensors read, in the controller's coordinate space)
and the reference; the controller returns a command that is held (zero-order hold) until the
next control instant. Convention for delay: the measurement at t_k is taken *before* the command
computed from it is applied; with ``delay_steps = 1`` (a one-sample computation delay) the command
computed at t_k is applied from t_{k+1} on.

A controller is a small object with explicit state:

    class MyController:
        output = "joint_torque"          # or "motor_torque", "position_setpoint", ...
        def reset(self) -> None: ...     # back to the state it had when built
        def update(self, t: float, y: Measurement, ref: Reference) -> np.ndarray: ...

Gains are keyword-only constructor arguments, validated there (non-positive gains raise
ValueError naming the gain and its value). ``update`` never returns NaN for finite inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass
class Measurement:
    """What the controller sees at one control instant (SI units, rad).

    q, qd : (n,) measured positions and velocity estimates in the controller's coordinates
        (joint, reduced or motor space, as the plant is configured).
    extra : named further sensors, e.g. ``tau_sensor`` (joint-torque sensor, N·m),
        ``force`` (fingertip force, N, base axes), ``theta`` / ``theta_d`` (motor side of an
        elastic joint).
    """

    q: np.ndarray
    qd: np.ndarray
    extra: dict = field(default_factory=dict)


@dataclass
class Reference:
    """Desired trajectory sample at time t: position, velocity, acceleration (any space the
    controller documents, e.g. joint, motor or task space), plus named extras (desired force)."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    extra: dict = field(default_factory=dict)


class Controller(Protocol):
    output: str

    def reset(self) -> None: ...

    def update(self, t: float, y: Measurement, ref: Reference) -> np.ndarray: ...


def check_gain(name: str, value, positive: bool = True, shape: tuple | None = None) -> np.ndarray:
    """Validate a gain: finite, > 0 (or ≥ 0 with positive=False), of the given shape.

    Raises ValueError("gain K_p=-1.0: must be > 0").
    """
    arr = np.asarray(value, dtype=float)
    if shape is not None and arr.shape != shape and arr.ndim != 0:
        raise ValueError(f"gain {name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"gain {name}={value!r}: must be finite")
    if positive and not np.all(arr > 0):
        raise ValueError(f"gain {name}={value!r}: must be > 0")
    if not positive and not np.all(arr >= 0):
        raise ValueError(f"gain {name}={value!r}: must be >= 0")
    if shape is not None and arr.ndim == 0:
        arr = np.full(shape, float(arr))
    return arr
