"""Roll-pitch-yaw (URDF convention): R = Rz(yaw) · Ry(pitch) · Rx(roll), angles in rad.

Works on floats and on CasADi symbols alike (only +, *, sin, cos are used). At the foundation
floor (it imports nothing from modelgen): the spec (URDF origins) and the algorithms (joint and
frame origins on SX) both use it."""

from __future__ import annotations

import math

import numpy as np


def rpy_entries(roll, pitch, yaw, sin=math.sin, cos=math.cos) -> list[list]:
    """Compute the entries of Rz(yaw)·Ry(pitch)·Rx(roll).

    Parameters
    ----------
    roll, pitch, yaw : float or symbolic
        Angles [rad].
    sin, cos : callable, optional
        The sine and cosine to use (``math`` by default; e.g. ``casadi.sin``).

    Returns
    -------
    list of list
        The 3×3 entries, row by row.
    """
    sr, cr, sp, cp, sy, cy = sin(roll), cos(roll), sin(pitch), cos(pitch), sin(yaw), cos(yaw)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Compute R = Rz(yaw)·Ry(pitch)·Rx(roll) as numbers.

    Parameters
    ----------
    roll, pitch, yaw : float
        Angles [rad].

    Returns
    -------
    numpy.ndarray
        (3, 3) rotation.
    """
    return np.array(rpy_entries(roll, pitch, yaw))
