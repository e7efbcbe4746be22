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
from modelgen.algorithms.spatial import cross, dot_axis, moved_inertia, sx3
from modelgen.model.symbols import Symbols
from modelgen.model.tree import Tree


def composite_inertias(tree: Tree, sym: Symbols, local: list) -> list:
    """(m, h, I_o) of the subtree rooted at each body, in that body's frame."""
    comp = list(link_inertias(tree, sym))
    for b in reversed(tree.bodies[1:]):
        if comp[b.index] is None:
            continue
        comp[b.parent] = moved_inertia(local[b.index], comp[b.index], onto=comp[b.parent])
    return comp


def mass_matrix(tree: Tree, sym: Symbols, local: list) -> ca.SX:
    """nq×nq symmetric M(q) [kg·m², kg·m, kg]."""
    n = tree.nq
    comp = composite_inertias(tree, sym, local)
    M = ca.SX.zeros(n, n)
    for b in tree.bodies[1:]:
        if b.coordinate is None or comp[b.index] is None:
            continue
        m, h, io = comp[b.index]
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
            rot, p = local[node]
            f = ca.mtimes(rot, f)
            n_ = ca.mtimes(rot, n_) + cross(p, f)
            node = body.parent
    for k, arm in enumerate(armatures(tree, sym)):
        if not (isinstance(arm, float) and arm == 0.0):
            M[k, k] = M[k, k] + arm
    return M
