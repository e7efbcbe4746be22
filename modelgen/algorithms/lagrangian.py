"""Terms of the Lagrangian equations derived from M(q) and the potential energy P(q).

Coriolis matrix from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric):
  C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k = ½(Ṁ + D − Dᵀ),  D = ∂(M q̇)/∂q.
Gravity G(q) = ∂P/∂q with P = −Σ_i m_i gᵀ p_ci (centre of mass of link i in the base frame;
:func:`modelgen.algorithms.energy.potential_energy`).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.energy import potential_energy
from modelgen.model.tree import Tree


def coriolis_matrix(M: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """Compute the Christoffel Coriolis matrix C = ½(Ṁ + D − Dᵀ), D = ∂(M q̇)/∂q.

    Parameters
    ----------
    M : casadi.SX
        (n, n) inertia matrix in ``q``.
    q, qd : casadi.SX
        (n, 1) positions and rates.

    Returns
    -------
    casadi.SX
        (n, n) C(q, q̇) [N·m·s/rad], Ṁ − 2C skew-symmetric.
    """
    mdot = ca.jtimes(M, q, qd)
    d = ca.jacobian(ca.mtimes(M, qd), q)
    return 0.5 * (mdot + d - d.T)


def gravity_vector(tree: Tree, world: list, q: ca.SX) -> ca.SX:
    """Compute the gravity vector G(q) = ∂P/∂q.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    world : list
        Placements (R, p) of every link in the base frame (:func:`modelgen.algorithms.kinematics.world_placements`).
    q : casadi.SX
        (nq, 1) joint positions ``world`` is written in.

    Returns
    -------
    casadi.SX
        (nq, 1) G [N·m or N].
    """
    return ca.gradient(potential_energy(tree, world), q)
