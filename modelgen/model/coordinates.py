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
from modelgen.spec.types import Friction


@dataclass(frozen=True)
class CoordinateSet:
    kind: str  # "joint", "reduced" or "drive"
    suffix: str  # kernel-name suffix: "", "_reduced", "_drive"
    names: tuple[str, ...]
    T: np.ndarray  # (nq, n): q = T x + c
    c: np.ndarray  # (nq,)
    extra_friction: tuple[Friction, ...] = ()  # friction acting directly on these coordinates

    @property
    def n(self) -> int:
        return len(self.names)


def reduction_map(tree: Tree) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """(T, c, independent names) of the couplings."""
    spec = tree.spec
    independent = [j.name for j in spec.independent_joints]
    T = np.zeros((tree.nq, len(independent)))
    c = np.zeros(tree.nq)
    col = {name: i for i, name in enumerate(independent)}
    couplings = {cp.joint: cp for cp in spec.couplings}
    for row, name in enumerate(tree.joint_names):
        if name in couplings:
            cp = couplings[name]
            T[row, col[cp.master]] = cp.ratio
            c[row] = cp.offset
        else:
            T[row, col[name]] = 1.0
    return T, c, tuple(independent)


def actuation_matrix(tree: Tree) -> tuple[np.ndarray, tuple[str, ...]]:
    """(A over all independent coordinates, motor/coordinate names): θ = A x."""
    _, _, independent = reduction_map(tree)
    act = tree.spec.actuation
    A = np.eye(len(independent))
    names = list(independent)
    idx = [independent.index(j) for j in act.joints]
    for r, i in enumerate(idx):
        names[i] = act.motors[r]
        for c_, k in enumerate(idx):
            A[i, k] = act.matrix[r][c_]
    return A, tuple(names)


def coordinate_sets(tree: Tree) -> list[CoordinateSet]:
    """The joint set always; reduced when couplings exist; drive when an actuation map exists."""
    sets = [CoordinateSet("joint", "", tree.joint_names, np.eye(tree.nq), np.zeros(tree.nq))]
    T, c, independent = reduction_map(tree)
    if tree.spec.couplings:
        sets.append(CoordinateSet("reduced", "_reduced", independent, T, c))
    if tree.spec.actuation is not None:
        A, names = actuation_matrix(tree)
        act = tree.spec.actuation
        extra = [Friction()] * len(names)
        for r, motor in enumerate(act.motors):
            if act.motor_friction:
                extra[names.index(motor)] = act.motor_friction[r]
        sets.append(CoordinateSet("drive", "_drive", names, T @ np.linalg.inv(A), c, tuple(extra)))
    return sets
