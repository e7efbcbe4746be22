"""Joint-space inertia matrix M(q) by the composite rigid-body algorithm.

M is the Hessian of the kinetic energy T = ½ q̇ᵀ M q̇ (the Lagrangian's kinetic part): the
composite inertia (m, h, I_o) of each subtree, moved to its joint frame, gives the momentum of a
unit joint rate; projecting that momentum on the ancestors' axes gives the column:
  revolute j:  n = I_o a_j, f = a_j × h;  prismatic j: f = m a_j, n = h × a_j;
  M_kj = a_kᵀ n (revolute k) or a_kᵀ f (prismatic k), with (n, f) carried to frame k.
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.inertia import armatures, link_inertias
from modelgen.algorithms.kinematics import joint_placement_parts
from modelgen.algorithms.spatial import cross, dot_axis, moved_inertia, sx3
from modelgen.model.tree import Tree


def composite_inertias(tree: Tree, local: list, q: ca.SX | None = None) -> tuple[list, dict]:
    """Compute the composite inertia of every subtree (Featherstone 2008, §6.2, CRBA).

    Given ``q``, a revolute joint about a coordinate axis whose origin rotation is a signed
    permutation (URDF/DH frames turned by multiples of 90°) is moved in two stages: the rotation
    about its own axis in double-angle form (:func:`rotated_about_axis`), then the constant
    origin placement, whose ±1/0 coefficients fold. Otherwise through the combined placement.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).
    q : casadi.SX or None, optional
        (nq, 1) joint positions ``local`` was built from (None: no two-stage moves).

    Returns
    -------
    comp : list
        Per body, (m, h (3, 1), I_o (3, 3)) of the subtree rooted at it, in its frame (None: massless subtree).
    staged : dict
        ``staged[b] = (origin placement, subtree b rotated about its axis)`` for the two-stage bodies.
    """
    comp = list(link_inertias(tree))
    staged: dict[int, tuple] = {}
    for b in reversed(tree.bodies[1:]):
        if comp[b.index] is None:
            continue
        two_stage = q is not None and b.joint.type == "revolute" and _axis_index(b.joint.axis) is not None
        if two_stage:
            origin = joint_placement_parts(tree, b.index, q)[0]
            two_stage = _signed_permutation(origin[0])
        if two_stage:
            staged[b.index] = origin, rotated_about_axis(b.joint.axis, q[b.coordinate], comp[b.index])
            comp[b.parent] = moved_inertia(origin, staged[b.index][1], onto=comp[b.parent])
        else:
            comp[b.parent] = moved_inertia(local[b.index], comp[b.index], onto=comp[b.parent])
    return comp, staged


def _axis_index(axis) -> int | None:
    nz = [i for i, a in enumerate(axis) if a != 0.0]
    return nz[0] if len(nz) == 1 and abs(axis[nz[0]]) == 1.0 else None


def _signed_permutation(rot: ca.SX) -> bool:
    if not rot.is_constant():
        return False
    vals = [float(rot[i, j]) for i in range(3) for j in range(3)]
    return all(v in (0.0, 1.0, -1.0) for v in vals)


def rotated_about_axis(axis, angle: ca.SX, body: tuple) -> tuple:
    """Rotate a body inertia about a coordinate axis e_k (±) by ``angle``: (m, R h, R I Rᵀ).

    With
    with (i, j, k) cyclic, d = I_ii − I_jj, c2 = cos 2θ = 2c² − 1, s2 = sin 2θ = 2sc:
      I'_ii = I_jj + d c² − I_ij s2,  I'_jj = (I_ii + I_jj) − I'_ii  (the trace is invariant),
      I'_ij = d sc + I_ij c2,  I'_ik = c I_ik − s I_jk,  I'_jk = s I_ik + c I_jk,  I'_kk = I_kk
    (15 operations for the inertia where the product R I Rᵀ takes 30 after folding).

    Parameters
    ----------
    axis : tuple of 3 float
        ±e_k.
    angle : casadi.SX
        Rotation angle [rad].
    body : tuple
        (m, h (3, 1), I_o (3, 3)).

    Returns
    -------
    tuple
        (m, h (3, 1), I_o (3, 3)) rotated.
    """
    k = _axis_index(axis)
    i, j = (k + 1) % 3, (k + 2) % 3
    m, h, io = body
    c = ca.cos(angle)
    s = ca.sin(angle) if axis[k] > 0 else -ca.sin(angle)
    cc, sc = c * c, s * c
    c2, s2 = 2 * cc - 1, sc + sc
    d = io[i, i] - io[j, j]
    new = ca.SX.zeros(3, 3)
    new[i, i] = (io[j, j] + d * cc) - io[i, j] * s2
    new[j, j] = (io[i, i] + io[j, j]) - new[i, i]
    new[k, k] = io[k, k]
    new[i, j] = new[j, i] = d * sc + io[i, j] * c2
    new[i, k] = new[k, i] = c * io[i, k] - s * io[j, k]
    new[j, k] = new[k, j] = s * io[i, k] + c * io[j, k]
    hn = ca.SX.zeros(3, 1)
    hn[i], hn[j], hn[k] = c * h[i] - s * h[j], s * h[i] + c * h[j], h[k]
    return m, hn, new


def mass_matrix(tree: Tree, local: list, q: ca.SX | None = None) -> ca.SX:
    """Compute the inertia matrix M(q) by the composite rigid-body algorithm (Featherstone 2008, §6.2).

    Given ``q`` (the symbols ``local`` was built from) composite inertias move in two stages
    where that is cheaper (same matrix).

    For a staged joint j the column starts one frame up for free: its own rotation R_z leaves
    a_j fixed, so R_z (I_o a_j, a_j × h) = (I'_o a_j, a_j × h') with (h', I'_o) the rotated
    composite that the composite pass already formed; only the constant origin remains.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).
    q : casadi.SX or None, optional
        (nq, 1) joint positions ``local`` was built from.

    Returns
    -------
    casadi.SX
        (nq, nq) symmetric M [kg·m², kg·m, kg], armature on the diagonal.
    """
    n = tree.nq
    comp, staged = composite_inertias(tree, local, q)
    M = ca.SX.zeros(n, n)
    for b in tree.bodies[1:]:
        if b.coordinate is None or comp[b.index] is None:
            continue
        origin, body = staged.get(b.index, (local[b.index], comp[b.index]))
        m, h, io = body
        a = sx3(b.joint.axis)
        if b.joint.type == "revolute":
            n_, f = ca.mtimes(io, a), cross(a, h)
        else:
            f, n_ = m * a, cross(h, a)
        j = b.coordinate
        node = b.index
        while node > 0:
            body = tree.bodies[node]
            if body.coordinate is not None:
                k = body.coordinate
                val = dot_axis(body.joint.axis, n_ if body.joint.type == "revolute" else f)
                M[k, j] = val
                M[j, k] = val
            rot, p = origin if node == b.index else local[node]
            f = ca.mtimes(rot, f)
            n_ = ca.mtimes(rot, n_) + cross(p, f)
            node = body.parent
    for k, arm in enumerate(armatures(tree)):
        if not (isinstance(arm, float) and arm == 0.0):
            M[k, k] = M[k, k] + arm
    return M
