"""Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) by the recursive Newton–Euler algorithm.

Forward pass (link frames, classical accelerations, base acceleration −g for gravity):
  ω_i = Rᵀω_p + a q̇,  ω̇_i = Rᵀω̇_p + a q̈ + ω_i × a q̇                     (revolute)
  a_i = Rᵀ(a_p + ω̇_p × p + ω_p × (ω_p × p)) [+ 2 ω_i × a q̇ + a q̈]        ([prismatic])
Backward pass: f_i = m a_i + ω̇_i × h + ω_i × (ω_i × h),
  n_i = I_o ω̇_i + ω_i × I_o ω_i + h × a_i, summed into the parent; τ_j = a_jᵀ n (or a_jᵀ f).
It must equal the Lagrangian M q̈ + C q̇ + G (checked in tests and against Pinocchio's rnea).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.inertia import armatures, link_inertias
from modelgen.algorithms.spatial import cross, dot_axis, scaled_axis, sx3
from modelgen.model.tree import Tree


def inverse_dynamics(tree: Tree, local: list, qd: ca.SX, qdd: ca.SX, gravity=True) -> ca.SX:
    """Compute τ = M q̈ + C q̇ + G by the recursive Newton–Euler algorithm (Featherstone 2008, §5.3).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).
    qd, qdd : casadi.SX
        (nq, 1) rates and accelerations.
    gravity : bool, optional
        Include G (base acceleration −g).

    Returns
    -------
    casadi.SX
        (nq, 1) joint forces [N·m or N], without friction, with armature · q̈.
    """
    nb = len(tree.bodies)
    g = sx3(tree.gravity) if gravity else ca.SX.zeros(3, 1)
    w, dw, acc = [ca.SX.zeros(3, 1)] * nb, [ca.SX.zeros(3, 1)] * nb, [None] * nb
    acc[0] = -g
    for b in tree.bodies[1:]:
        rot, p = local[b.index]
        par = b.parent
        lin = acc[par] + cross(dw[par], p) + cross(w[par], cross(w[par], p))
        w_i, dw_i, a_i = ca.mtimes(rot.T, w[par]), ca.mtimes(rot.T, dw[par]), ca.mtimes(rot.T, lin)
        if b.coordinate is not None:
            k = b.coordinate
            rate, accel = scaled_axis(b.joint.axis, qd[k]), scaled_axis(b.joint.axis, qdd[k])
            if b.joint.type == "revolute":
                w_i = w_i + rate
                dw_i = dw_i + accel + cross(w_i, rate)
            else:
                a_i = a_i + 2 * cross(w_i, rate) + accel
        w[b.index], dw[b.index], acc[b.index] = w_i, dw_i, a_i
    inertias = link_inertias(tree)
    f = [ca.SX.zeros(3, 1) for _ in range(nb)]
    n = [ca.SX.zeros(3, 1) for _ in range(nb)]
    for b in tree.bodies[1:]:
        if inertias[b.index] is None:
            continue
        m, h, io = inertias[b.index]
        wi, dwi, ai = w[b.index], dw[b.index], acc[b.index]
        f[b.index] = m * ai + cross(dwi, h) + cross(wi, cross(wi, h))
        n[b.index] = ca.mtimes(io, dwi) + cross(wi, ca.mtimes(io, wi)) + cross(h, ai)
    tau = [None] * tree.nq
    for b in reversed(tree.bodies[1:]):
        if b.coordinate is not None:
            tau[b.coordinate] = dot_axis(b.joint.axis, n[b.index] if b.joint.type == "revolute" else f[b.index])
        rot, p = local[b.index]
        rf = ca.mtimes(rot, f[b.index])
        f[b.parent] = f[b.parent] + rf
        n[b.parent] = n[b.parent] + ca.mtimes(rot, n[b.index]) + cross(p, rf)
    for k, arm in enumerate(armatures(tree)):
        if not (isinstance(arm, float) and arm == 0.0):
            tau[k] = tau[k] + arm * qdd[k]
    return ca.vertcat(*tau)
