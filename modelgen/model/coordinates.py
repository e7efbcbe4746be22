"""Coordinate sets of a model: the full joints q, the independent (reduced) joints x with
q = T x + c (couplings q_j = k q_m + c), and the motor (drive) positions θ = A x.

Every kernel in a coordinate set is the full model seen through the linear map
q = T x + c, q̇ = T ẋ: M_x = Tᵀ M T, C_x = Tᵀ C(q, T ẋ) T (still Christoffel-consistent because
T is constant), G_x = Tᵀ G, τ_x = Tᵀ τ. For drive space T_θ = T_x A⁻¹, so that
τ_joint = Aᵀ τ_motor and M_drive = A⁻ᵀ M_x A⁻¹.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modelgen.model.tree import Tree
from modelgen.model.types import Friction


@dataclass(frozen=True)
class CoordinateSet:
    """A set of coordinates x of the model, with q = T x + c.

    Parameters
    ----------
    kind : str
        "joint", "reduced" or "drive".
    suffix : str
        Kernel-name suffix: "", "_reduced", "_drive".
    names : tuple of str
        Coordinate names (joints, independent joints, or motors and undriven joints).
    T : numpy.ndarray
        (nq, n) map q = T x + c.
    c : numpy.ndarray
        (nq,) offset [rad or m].
    extra_friction : tuple of Friction
        Friction acting directly on these coordinates (motor friction in drive space).
    """

    kind: str  # "joint", "reduced" or "drive"
    suffix: str  # kernel-name suffix: "", "_reduced", "_drive"
    names: tuple[str, ...]
    T: np.ndarray  # (nq, n): q = T x + c
    c: np.ndarray  # (nq,)
    extra_friction: tuple[Friction, ...] = ()  # friction acting directly on these coordinates

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.names)


def reduction_map(tree: Tree) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Map the independent joints to all joints through the couplings.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    T : numpy.ndarray
        (nq, n_ind): q = T x + c, entry ``ratio`` for a coupled joint, 1 for an independent one.
    c : numpy.ndarray
        (nq,) coupling offsets [rad or m].
    independent : tuple of str
        Names of the independent joints x, in q order.
    """
    independent = [j.name for j in tree.independent_joints]
    T = np.zeros((tree.nq, len(independent)))
    c = np.zeros(tree.nq)
    col = {name: i for i, name in enumerate(independent)}
    couplings = {cp.joint: cp for cp in tree.couplings}
    for row, name in enumerate(tree.joint_names):
        if name in couplings:
            cp = couplings[name]
            T[row, col[cp.master]] = cp.ratio
            c[row] = cp.offset
        else:
            T[row, col[name]] = 1.0
    return T, c, tuple(independent)


def actuation_matrix(tree: Tree) -> tuple[np.ndarray, tuple[str, ...]]:
    """Build the motor map θ = A x over all independent coordinates.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    A : numpy.ndarray
        (n_ind, n_ind), ``actuation.matrix`` on the driven joints, identity elsewhere.
    names : tuple of str
        Per row, the motor name, or the independent joint for an undriven one.
    """
    _, _, independent = reduction_map(tree)
    act = tree.actuation
    A = np.eye(len(independent))
    names = list(independent)
    idx = [independent.index(j) for j in act.joints]
    for r, i in enumerate(idx):
        names[i] = act.motors[r]
        for c_, k in enumerate(idx):
            A[i, k] = act.matrix[r][c_]
    return A, tuple(names)


def coordinate_sets(tree: Tree) -> list[CoordinateSet]:
    """List the coordinate sets of a model.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    list of CoordinateSet
        The joint set always; the reduced set (T, c of :func:`reduction_map`) when couplings
        exist; the drive set (T A⁻¹, motor friction) when an actuation map exists.
    """
    sets = [CoordinateSet("joint", "", tree.joint_names, np.eye(tree.nq), np.zeros(tree.nq))]
    T, c, independent = reduction_map(tree)
    if tree.couplings:
        sets.append(CoordinateSet("reduced", "_reduced", independent, T, c))
    if tree.actuation is not None:
        A, names = actuation_matrix(tree)
        act = tree.actuation
        extra = [Friction()] * len(names)
        for r, motor in enumerate(act.motors):
            if act.motor_friction:
                extra[names.index(motor)] = act.motor_friction[r]
        sets.append(CoordinateSet("drive", "_drive", names, T @ np.linalg.inv(A), c, tuple(extra)))
    return sets
