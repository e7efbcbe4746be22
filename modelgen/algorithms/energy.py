"""Kinetic and potential energy of the chain.

  T(q, q̇) = ½ q̇ᵀ M(q) q̇   [J]  (M includes the joint armature, so T includes the rotor energy)
  P(q) = −Σ_i m_i gᵀ p_ci(q) [J]  over the links that move with at least one joint

p_ci is the centre of mass of link i in the base frame. Links rigidly fixed to the base are left
out (a constant), which gives P the same zero as Pinocchio's computePotentialEnergy (it sums the
bodies of joints 1..njoints, not the universe's). Pinocchio's computeKineticEnergy has no
armature term: T = T_pinocchio + ½ Σ armature_j q̇_j². With these, along any motion
dT/dt + dP/dt = q̇ᵀ (τ − friction) (the power balance of M q̈ + C q̇ + G + friction = τ, using
Ṁ − 2C skew and G = ∂P/∂q).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.inertia import link_inertias
from modelgen.algorithms.spatial import sx3
from modelgen.model.tree import Tree


def kinetic_energy(M: ca.SX, qd: ca.SX) -> ca.SX:
    """Compute the kinetic energy T = ½ q̇ᵀ M q̇.

    Parameters
    ----------
    M : casadi.SX
        (n, n) inertia matrix.
    qd : casadi.SX
        (n, 1) rates.

    Returns
    -------
    casadi.SX
        (1, 1) T [J].
    """
    return 0.5 * ca.mtimes([qd.T, M, qd])


def potential_energy(tree: Tree, world: list) -> ca.SX:
    """Compute the potential energy P = −Σ m gᵀ (p_i + R_i c_i) over the links below a moving joint.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    world : list
        Placements (R, p) of every link in the base frame.

    Returns
    -------
    casadi.SX
        (1, 1) P [J], Pinocchio's zero.
    """
    g = sx3(tree.gravity)
    sup = tree.supports()
    total = ca.SX(0)
    for b, inertia in zip(tree.bodies, link_inertias(tree)):
        if inertia is None or sup[b.index] == 0:
            continue
        m, h, _ = inertia
        rot, p = world[b.index]
        total = total - ca.mtimes(g.T, m * p + ca.mtimes(rot, h))
    return total
