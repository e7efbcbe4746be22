"""Partial derivatives of the dynamics for optimal control, in every coordinate set (suffix s = "",
"_reduced", "_drive"; q = T x + c, q̇ = T ẋ as in families/dynamics.py):

  tau_derivatives{s}(q, qd, qdd, p) → (dtau_dq, dtau_dqd), (n, n) each      ∂τ/∂q̈ = M (not repeated)
  forward_dynamics_derivatives{s}(q, qd, tau, p) → (dqdd_dq, dqdd_dqd, dqdd_dtau)  of
      ``forward_dynamics_nofriction{s}``: q̈ = M⁻¹ (τ − h)
  viscous_friction_matrix{s}(p) → B = ∂friction/∂q̇ (n, n), only where the spec declares viscous friction

∂τ/∂q and ∂τ/∂q̇ are CasADi reverse-mode AD of the RNEA τ of the set (τ_x = Tᵀ τ(T x + c, T ẋ, T ẍ), so AD on it is
the chain rule Tᵀ ∂τ/∂q T). Forward dynamics by implicit differentiation of τ(q, q̇, q̈) = τ_in:
  ∂q̈/∂q = −M⁻¹ ∂τ/∂q |_{q̈ = FD},  ∂q̈/∂q̇ = −M⁻¹ (∂τ/∂q̇ |_{q̈ = FD} + B),  ∂q̈/∂τ = M⁻¹,
all solved with one LDLᵀ factorization of M, which also gives q̈ = FD (the forward pass, AD
tape and solves share one routine and one CSE).
Reverse mode over (q, q̇) together costs 7.8k ops for the Panda (forward mode 10.9k); a world-frame
analytical formulation (Carpentier & Mansard 2018 style, composite inertias and Coriolis terms)
was measured at 8.1k (Panda) and 15k (Allegro hand, against 5.1k by AD), so AD stays.

Viscous friction: the smooth model q̈_v(q, q̇, τ) = q̈(q, q̇, τ − B q̇) (B constant) has, exactly,
  ∂q̈_v/∂q = ∂q̈/∂q,  ∂q̈_v/∂q̇ = ∂q̈/∂q̇ − M⁻¹ B,  ∂q̈_v/∂τ = M⁻¹,  all at τ − B q̇,
so it needs no second derivative kernel (which would repeat the whole AD tape at a second q̈: +10.8k
ops on the Panda); B comes from ``viscous_friction_matrix{s}`` (joint viscous coefficients through
Tᵀ diag(b) T, plus the motor viscous friction in drive space). Coulomb friction c sign(q̇) is
non-smooth and is left out (its derivative is zero almost everywhere, undefined at q̇ = 0).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.forward_dynamics import ldlt
from modelgen.derive.context import DerivationContext
from modelgen.derive.families.dynamics import COORD
from modelgen.derive.families.extra_kernels import TAU
from modelgen.ir import Api, Arg, lower

UNIT_X = {"q": "rad or m", "qd": "rad/s or m/s", "qdd": "rad/s² or m/s²", "tau": "N·m or N"}


def _solve_columns(L: list[list], D: list, B: ca.SX) -> ca.SX:
    """Solve M X = B column by column with the factors of M = L D Lᵀ (see algorithms/forward_dynamics)."""
    n = len(D)
    cols = []
    for j in range(B.shape[1]):
        y = [None] * n
        for i in range(n):
            s = B[i, j]
            for k in range(i):
                s = s - L[i][k] * y[k]
            y[i] = s
        x = [None] * n
        for i in reversed(range(n)):
            s = y[i] / D[i]
            for k in range(i + 1, n):
                s = s - L[k][i] * x[k]
            x[i] = s
        cols.append(ca.vertcat(*x))
    return ca.horzcat(*cols) if cols else ca.SX.zeros(n, 0)


def _viscous(fr: ca.SX, xd: ca.SX) -> ca.SX | None:
    """B = ∂friction/∂q̇ (sign' = 0 in CasADi: only the viscous part), None when structurally zero."""
    B = ca.jacobian(fr, xd)
    return B if any(not B.nz[k].is_zero() for k in range(B.nnz())) else None


def _add(ctx: DerivationContext, name: str, inputs, outputs, doc: str, api_doc: str) -> None:
    if ctx.progress:
        ctx.progress(name)
    ctx.routines.append(lower(name, inputs, outputs, doc, Api(name, api_doc)))


def emit(ctx: DerivationContext) -> None:
    """Add this family's routines (module docstring) to the context.

    Parameters
    ----------
    ctx : DerivationContext
        The shared derivation state.

    Returns
    -------
    None
        Nothing: no manifest entries.
    """
    for cs in ctx.coordinates:
        n, s, kind = cs.n, cs.suffix, cs.kind
        x, xd, xdd = ctx.coordinate_symbols(cs)
        coord = COORD[kind]
        tau_x = ctx.term(cs, "tau")
        # reverse mode over (x, ẋ) together: one adjoint sweep per τ_i gives both rows (7.8k ops for the
        # Panda against 10.9k for forward mode or separate Jacobians)
        jac = ca.jacobian(tau_x, ca.vertcat(x, xd), {"allow_forward": False})
        dq, dqd = jac[:, :n], jac[:, n:]
        nn = (n, n)
        du = "N·m/rad or N/m" if kind != "drive" else "N·m/rad"
        _add(
            ctx,
            f"tau_derivatives{s}",
            ctx.args(cs, "q", "qd", "qdd"),
            [
                (Arg("dtau_dq", nn, f"Partial derivative d tau / d q [{du}]"), dq),
                (Arg("dtau_dqd", nn, "Partial derivative d tau / d qd [N·m·s/rad or N·s/m]"), dqd),
            ],
            "partial derivatives of the inverse dynamics",
            f"Partial derivatives of the inverse dynamics ``tau{s}`` (no friction): row i, column j is "
            f"d tau_i / d q_j (Pinocchio's computeRNEADerivatives); d tau / d qdd is ``M{s}``. {coord}; qd, "
            f"qdd its rates (..., n).",
        )
        M, h = ctx.term(cs, "M"), ctx.term(cs, "h")
        L, D = ldlt(M)
        tau = ca.SX.sym(f"tau_{kind}", n)
        fd_args = ctx.args(cs, "q", "qd")
        fd_args.insert(2, (Arg("tau", (n,), TAU[kind]), tau))
        minv = _solve_columns(L, D, ca.SX.eye(n))
        acc = _solve_columns(L, D, tau - h)  # the forward pass q̈, from the same factors
        at = [ca.substitute(e, xdd, acc) for e in (dq, dqd)]
        _add(
            ctx,
            f"forward_dynamics_derivatives{s}",
            fd_args,
            [
                (Arg("dqdd_dq", nn, "Partial derivative d qdd / d q [1/s²]"), -_solve_columns(L, D, at[0])),
                (Arg("dqdd_dqd", nn, "Partial derivative d qdd / d qd [1/s]"), -_solve_columns(L, D, at[1])),
                (Arg("dqdd_dtau", nn, "Partial derivative d qdd / d tau = M^-1 [1/(kg·m²) or 1/kg]"), minv),
            ],
            "partial derivatives of the friction-free forward dynamics",
            f"Partial derivatives of the friction-free forward dynamics ``forward_dynamics_nofriction{s}``, "
            f"qdd = M^-1 (tau - C qd - G): row i, column j is d qdd_i / d q_j (Pinocchio's "
            f"computeABADerivatives). With viscous friction (``viscous_friction_matrix{s}`` B), evaluate at "
            f"tau - B @ qd and subtract dqdd_dtau @ B from dqdd_dqd. {coord}; qd its rates; {TAU[kind]}.",
        )
        B = _viscous(ctx.term(cs, "friction"), xd)
        if B is not None:
            if ca.depends_on(B, ca.vertcat(x, xd)):
                raise ValueError("friction is not viscous + Coulomb: its rate derivative depends on the state")
            ctx.add(
                f"viscous_friction_matrix{s}",
                [(ctx.parg, ctx.sym.p)],
                B,
                (n, n),
                "viscous friction matrix",
                f"viscous_friction_matrix{s}",
                api_doc=f"Viscous friction matrix B = d friction{s} / d qd (Coulomb part left out: not smooth), "
                f"(..., n, n) [N·m·s/rad or N·s/m]: the smooth model qdd = M^-1 (tau - C qd - G - B qd) has the "
                f"derivatives of ``forward_dynamics_derivatives{s}`` at tau - B @ qd, with dqdd_dqd - dqdd_dtau @ B.",
            )
