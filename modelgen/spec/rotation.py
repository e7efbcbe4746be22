"""Roll-pitch-yaw (URDF convention): R = Rz(yaw) · Ry(pitch) · Rx(roll), angles in rad.

Works on floats and on CasADi symbols alike (only +, *, sin, cos are used)."""

from __future__ import annotations

import math

import numpy as np


def rpy_entries(roll, pitch, yaw, sin=math.sin, cos=math.cos) -> list[list]:
    """The 3×3 entries of Rz(yaw)·Ry(pitch)·Rx(roll) as nested lists."""
    sr, cr, sp, cp, sy, cy = sin(roll), cos(roll), sin(pitch), cos(pitch), sin(yaw), cos(yaw)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return np.array(rpy_entries(roll, pitch, yaw))
