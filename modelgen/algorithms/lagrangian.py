"""Terms of the Lagrangian equations derived from M(q) and the potential energy P(q).

Coriolis matrix from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric):
  C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k = ½(Ṁ + D − Dᵀ),  D = ∂(M q̇)/∂q.
Gravity G(q) = ∂P/∂q with P = −Σ_i m_i gᵀ p_ci (centre of mass of link i in the base frame).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.inertia import link_inertias
from modelgen.algorithms.spatial import sx3
from modelgen.model.symbols import Symbols
from modelgen.model.tree import Tree


def coriolis_matrix(M: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """nq×nq Christoffel-consistent C(q, q̇) [N·m·s/rad]."""
    mdot = ca.jtimes(M, q, qd)
    d = ca.jacobian(ca.mtimes(M, qd), q)
    return 0.5 * (mdot + d - d.T)


def potential_energy(tree: Tree, sym: Symbols, world: list) -> ca.SX:
    """P(q) = −Σ m gᵀ (p_i + R_i c_i) [J]."""
    g = sx3([sym.value(v) for v in tree.spec.gravity])
    total = ca.SX(0)
    for b, inertia in zip(tree.bodies, link_inertias(tree, sym)):
        if inertia is None or b.index == 0:
            continue
        m, h, _ = inertia
        rot, p = world[b.index]
        total = total - ca.mtimes(g.T, m * p + ca.mtimes(rot, h))
    return total


def gravity_vector(tree: Tree, sym: Symbols, world: list, q: ca.SX) -> ca.SX:
    """G(q) = ∂P/∂q [N·m or N]."""
    return ca.gradient(potential_energy(tree, sym, world), q)
