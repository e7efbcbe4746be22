"""Time derivative of the geometric Jacobian and the classical acceleration bias.

J(q) is the 6×nq LOCAL_WORLD_ALIGNED Jacobian of a frame (rows [linear velocity of the frame
origin; angular velocity], base axes; see kinematics.frame_jacobian). Along a motion q(t):
  J̇(q, q̇) = Σ_k ∂J/∂q_k q̇_k                         (6×nq, exact: J depends on q only)
  J̇ q̇ = ∂(J q̇)/∂q · q̇                              (6, the classical bias)
so that [p̈_F; ω̇_F] = J q̈ + J̇ q̇: the linear part is the classical acceleration d²p_F/dt² of the
frame origin (not the spatial one), the same quantity as Pinocchio's
getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED) after forwardKinematics(q, q̇, 0), and J̇ is
Pinocchio's getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED).
"""

from __future__ import annotations

import casadi as ca


def jacobian_time_derivative(J: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """Compute J̇(q, q̇) = Σ_k ∂J/∂q_k q̇_k.

    Parameters
    ----------
    J : casadi.SX
        (6, n) Jacobian in ``q``.
    q, qd : casadi.SX
        (n, 1) positions and rates.

    Returns
    -------
    casadi.SX
        (6, n) J̇ [m/s or 1/s per unit rate].
    """
    cols = [ca.jtimes(J[:, k], q, qd) for k in range(J.shape[1])]
    return ca.horzcat(*cols) if cols else ca.SX.zeros(J.shape[0], 0)


def classical_acceleration_bias(J: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """Compute the acceleration bias J̇ q̇ = ∂(J q̇)/∂q · q̇.

    Parameters
    ----------
    J : casadi.SX
        (6, n) Jacobian in ``q``.
    q, qd : casadi.SX
        (n, 1) positions and rates.

    Returns
    -------
    casadi.SX
        (6, 1) [classical linear acceleration of the origin m/s²; angular rad/s²] at q̈ = 0.
    """
    return ca.jtimes(ca.mtimes(J, qd), q, qd)
