"""Joint limits per coordinate set (the package constants ``Q_MIN``, ``Q_MAX``, ``QD_MAX``, ``TAU_MAX``,
written by modelgen.codegen.python_api, and their ``_REDUCED``/``_DRIVE`` forms) and the manifest's ``limits`` entry.

- joint set (q, JOINT_NAMES): each moving joint's own :class:`~modelgen.model.types.Limits`
  (URDF ``<limit>`` or the hand-written ``limits:`` key), ±inf where none is given.
- reduced set (the independent joints x, q = T x + c): the box of x that keeps every joint
  within its limits: an independent joint's own range intersected with the range each joint
  coupled to it allows ((lower − c)/k … (upper − c)/k, swapped for k < 0), and its velocity
  bound min(own, v_j/|k|). TAU_MAX_REDUCED is the independent joint's own effort limit (the
  coupled joints' actuators, if any, are not added: a coupling is usually one actuator).
- drive set (θ = A x): a motor's limits are what ``actuation.limits`` gives (none by default);
  an independent joint driven 1:1 keeps its reduced limits.

Units: rad or m (positions), rad/s or m/s (velocities), N·m or N (efforts).
"""

from __future__ import annotations

import math

import numpy as np

from modelgen.model.coordinates import CoordinateSet, reduction_map
from modelgen.model.tree import Tree
from modelgen.model.types import Limits

KEYS = ("q_min", "q_max", "qd_max", "tau_max")


def _rows(limits: list[Limits]) -> dict[str, np.ndarray]:
    return {
        "q_min": np.array([x.lower for x in limits], dtype=float),
        "q_max": np.array([x.upper for x in limits], dtype=float),
        "qd_max": np.array([x.velocity for x in limits], dtype=float),
        "tau_max": np.array([x.effort for x in limits], dtype=float),
    }


def joint_limits(tree: Tree) -> dict[str, np.ndarray]:
    """Collect the limits of the moving joints, in q order.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    dict of str to numpy.ndarray
        "q_min", "q_max" [rad or m], "qd_max" [rad/s or m/s], "tau_max" [N·m or N], one entry per
        coordinate.
    """
    by_name = {j.name: j.limits for j in tree.moving_joints}
    return _rows([by_name[n] for n in tree.joint_names])


def independent_limits(tree: Tree) -> dict[str, np.ndarray]:
    """Derive the limits of the independent joints x (q = T x + c) from every joint's limits.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    dict of str to numpy.ndarray
        "q_min", "q_max" [rad or m], "qd_max" [rad/s or m/s], "tau_max" [N·m or N], one entry per
        coordinate.
    """
    full = joint_limits(tree)
    T, c, independent = reduction_map(tree)
    own = {n: i for i, n in enumerate(tree.joint_names)}
    out = {k: np.array([full[k][own[n]] for n in independent]) for k in KEYS}
    for col in range(len(independent)):
        for row in np.flatnonzero(T[:, col]):
            k = T[row, col]
            if row == own[independent[col]]:
                continue
            lo, hi = sorted(((full["q_min"][row] - c[row]) / k, (full["q_max"][row] - c[row]) / k))
            out["q_min"][col] = max(out["q_min"][col], lo)
            out["q_max"][col] = min(out["q_max"][col], hi)
            out["qd_max"][col] = min(out["qd_max"][col], full["qd_max"][row] / abs(k))
    return out


def set_limits(tree: Tree, cs: CoordinateSet) -> dict[str, np.ndarray]:
    """Derive the limits of the coordinates of a set (see the module docstring).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    cs : CoordinateSet
        One of the model's coordinate sets.

    Returns
    -------
    dict of str to numpy.ndarray
        "q_min", "q_max" [rad or m], "qd_max" [rad/s or m/s], "tau_max" [N·m or N], one entry per
        coordinate.
    """
    if cs.kind == "joint":
        return joint_limits(tree)
    ind = independent_limits(tree)
    if cs.kind == "reduced":
        return ind
    act = tree.actuation
    motors = dict(zip(act.motors, act.motor_limits or [Limits()] * len(act.motors)))
    _, _, independent = reduction_map(tree)
    rows = []
    for name in cs.names:
        if name in motors:
            rows.append(motors[name])
        else:
            k = independent.index(name)
            rows.append(Limits(*(float(ind[key][k]) for key in KEYS)))
    return _rows(rows)


def manifest_entry(tree: Tree, coordinates: list[CoordinateSet]) -> dict:
    """Build the manifest's ``limits`` entry.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    coordinates : list of CoordinateSet
        The model's coordinate sets.

    Returns
    -------
    dict
        {set kind: {"names": [...], "q_min": [...], ...}}, None for an infinite bound (JSON has no inf).
    """
    out = {}
    for cs in coordinates:
        lim = set_limits(tree, cs)
        out[cs.kind] = {
            "names": list(cs.names),
            **{k: [None if math.isinf(v) else float(v) for v in lim[k]] for k in KEYS},
        }
    return out
