"""Kinematic regressor of the adaptive Jacobian (Cheah et al. 2006; seed 003 eq. (4)):
  v = J(q, θ^k) q̇ = Y^k(q, q̇) θ^k,   Y^k = ∂v/∂θ^k,
v the linear velocity [m/s] of a frame origin in base axes, θ^k the spec's
``kinematic_parameters`` (lengths [m]). The identity holds only when v is linear in θ^k with no
constant term; both are checked symbolically: ∂²v/∂θ^k² must vanish identically and v(θ^k = 0)
must vanish (zero-tested structurally, then at random points when CasADi cannot simplify).
"""

from __future__ import annotations

import casadi as ca
import numpy as np


class NotLinearError(ValueError):
    """The frame velocity is not linear in the kinematic parameters.

    Parameters
    ----------
    index : int or None
        Index into p of the offending kinematic parameter (None: a constant term).
    reason : str
        Why, for the error message.
    """

    def __init__(self, index: int | None, reason: str):
        self.index, self.reason = index, reason
        super().__init__(reason)


def _vanishes(expr: ca.SX, inputs: list[ca.SX], seed: int = 0) -> bool:
    """True when every entry of ``expr`` is structurally zero, or numerically zero (< 1e-12)
    at 5 random points of ``inputs``."""
    expr = ca.densify(expr)
    if all(ca.SX(expr[k]).is_zero() for k in range(expr.numel())):
        return True
    f = ca.Function("v", inputs, [expr])
    rng = np.random.default_rng(seed)
    for _ in range(5):
        out = np.asarray(f(*[rng.uniform(-2, 2, x.numel()) for x in inputs]))
        if np.max(np.abs(out)) > 1e-12:
            return False
    return True


def kinematic_regressor(v: ca.SX, p: ca.SX, indices: list[int], state: list[ca.SX]) -> ca.SX:
    """Compute Y^k = ∂v/∂θ^k with v = Y^k θ^k (Cheah et al. 2006; seed 003 eq. (4)).

    Parameters
    ----------
    v : casadi.SX
        (3, 1) velocity [m/s] in terms of ``state`` and ``p``.
    p : casadi.SX
        (np, 1) parameters.
    indices : list of int
        Indices into p of θ^k.
    state : list of casadi.SX
        The other inputs of v (e.g. [q, qd]).

    Returns
    -------
    casadi.SX
        (3, len(indices)) Y^k; :class:`NotLinearError` when v is not linear in θ^k.
    """
    theta = ca.vertcat(*[p[i] for i in indices])
    Yk = ca.jacobian(v, theta)
    inputs = state + [p]
    for col, i in enumerate(indices):  # a parameter nonlinear in itself (an angle) is the culprit first
        if not _vanishes(ca.jacobian(Yk[:, col], theta[col]), inputs):
            raise NotLinearError(
                i,
                "the frame velocity is not linear in this parameter (∂²v/∂θ² ≠ 0); an angle "
                "(rpy) or a parameter used nonlinearly cannot be a kinematic parameter: list "
                "lengths that enter joint or frame origins linearly",
            )
    for col, i in enumerate(indices):
        second = ca.jacobian(Yk[:, col], theta)
        if not _vanishes(second, inputs):
            raise NotLinearError(
                i,
                "the frame velocity is not linear in this parameter jointly with the others "
                "(a product of two kinematic parameters, ∂²v/∂θ_i∂θ_j ≠ 0)",
            )
    rest = ca.substitute([v], [theta], [ca.SX.zeros(theta.shape)])[0]
    if not _vanishes(rest, inputs):
        raise NotLinearError(
            None,
            "the frame velocity has a term that no kinematic parameter scales (a fixed "
            "length in a joint or frame origin): J q̇ = Y^k θ^k needs every length on the "
            "path to the frame to be a listed kinematic parameter (or a multiple of one)",
        )
    return Yk
