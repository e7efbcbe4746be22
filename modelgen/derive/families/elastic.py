"""Two-mass (series-elastic) state derivative, for specs whose independent joints all have an
``elastic`` transmission (seed 001). Emitted in the independent coordinates x (q = T x + c):

  state s = [x (n), θ (n), ẋ (n), θ̇ (n)], θ the motor positions (drive coordinates, θ = A x at rest)
  spring (motor space)   τ_s = K (θ − A x)                    [N·m], K = diag(stiffness)
  link side              M_x ẍ + C_x ẋ + G_x + friction_x(ẋ) = Aᵀ τ_s
  motor side             J_m θ̈ + B_m θ̇ + friction_m(θ̇) + τ_s = τ_m
  elastic_state_derivative(s, tau_m, p) → ṡ = [ẋ, θ̇, ẍ, θ̈] (4n)
  elastic_state_derivative_nofriction(s, tau_m, tau_link, p): friction_x = friction_m = 0 and an
      external link-side torque tau_link added to Aᵀ τ_s (n, independent-joint space): a simulator
      with its own stick–slip friction passes tau_link = −(its joint friction) + contact torques
      and subtracts its motor friction from tau_m.

Signs follow from the spring energy ½ (θ − A x)ᵀ K (θ − A x): its force on x is +Aᵀ K (θ − A x),
on θ it is −K (θ − A x). This is seed 001's single-joint form τ = k(θ_m − θ_l); the paper's
multi-joint form τ = K(L q − θ_m) entering the link side as +τ has the wrong sign (it would make
the spring push the link away from the motor; docs/seed_parameters.md, 001 note 1).
friction_x is the joint friction of ``friction_reduced`` (or ``friction``); friction_m the
``actuation.friction`` of each motor (zero for drive coordinates without a motor). Rows of K, J_m,
B_m follow the drive coordinates (elastic_params).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.forward_dynamics import forward_dynamics
from modelgen.algorithms.friction import friction_torque
from modelgen.derive.context import DerivationContext
from modelgen.ir import Arg
from modelgen.model.coordinates import actuation_matrix


def emit(ctx: DerivationContext) -> None:
    """Add this family's routines (module docstring) to the context.

    Parameters
    ----------
    ctx : DerivationContext
        The shared derivation state.

    Returns
    -------
    None
        Nothing (no routine unless every independent joint is elastic).
    """
    independent = ctx.tree.independent_joints
    if not independent or any(j.transmission.kind != "elastic" for j in independent):
        return
    sym = ctx.sym
    cs = next((c for c in ctx.coordinates if c.kind == "reduced"), ctx.coordinates[0])
    drive = next((c for c in ctx.coordinates if c.kind == "drive"), None)
    n = cs.n
    A = ca.DM(actuation_matrix(ctx.tree)[0])
    x, xd, _ = ctx.coordinate_symbols(cs)
    th, thd, tau_m, tau_l = (ca.SX.sym(nm, n) for nm in ("theta", "thetad", "tau_m", "tau_link"))
    K, Jm, Bm = ([j.transmission.get(k) for j in independent] for k in ("stiffness", "motor_inertia", "motor_damping"))
    spring = ca.vertcat(*[K[i] * e for i, e in enumerate(ca.vertsplit(th - ca.mtimes(A, x)))])
    M, h, f_link = ctx.term(cs, "M"), ctx.term(cs, "h"), ctx.term(cs, "friction")
    f_motor = friction_torque(list(drive.extra_friction), thd) if drive and drive.extra_friction else ca.SX.zeros(n)
    state = ca.vertcat(x, th, xd, thd)
    inputs = [
        (Arg("x", (4 * n,), "state [q_ind, theta_m, qd_ind, thetad_m] [rad, rad/s]"), state),
        (Arg("tau_m", (n,), "motor torques [N·m]"), tau_m),
    ]
    link_in = (Arg("tau_link", (n,), "external torques on the independent joints [N·m]"), tau_l)
    for name, with_friction in (("elastic_state_derivative", True), ("elastic_state_derivative_nofriction", False)):
        args = inputs + ([] if with_friction else [link_in]) + [(ctx.parg, sym.p)]
        link = (
            forward_dynamics(M, h + f_link, ca.mtimes(A.T, spring))
            if with_friction
            else forward_dynamics(M, h, ca.mtimes(A.T, spring) + tau_l)
        )
        motor_rhs = tau_m - spring - ca.vertcat(*[Bm[i] * thd[i] for i in range(n)]) - (f_motor if with_friction else 0)
        motor = ca.vertcat(*[motor_rhs[i] / Jm[i] for i in range(n)])
        what = (
            "with joint and motor friction"
            if with_friction
            else "without friction, with an external link torque tau_link (..., n) [N·m] (a simulator's own friction)"
        )
        lhs, rhs, fm = (" + friction", "", " + friction_m") if with_friction else ("", " + tau_link", "")
        ctx.add(
            name,
            args,
            ca.vertcat(xd, thd, link, motor),
            (4 * n,),
            f"two-mass elastic dynamics {what}",
            name,
            api_doc=f"Series-elastic two-mass state derivative {what}, (..., 4n): x = [q_ind, theta_m, qd_ind, "
            f"thetad_m] -> [qd_ind, thetad_m, qdd_ind, thetadd_m]; link M qdd + C qd + G{lhs} = "
            f"A^T K (theta - A q){rhs}, motor Jm thetadd + Bm thetad{fm} + K (theta - A q) = tau_m. "
            f"q_ind: independent joints (..., n) [rad]; theta_m: motor (drive) positions [rad], rows as "
            f"MOTOR_NAMES; tau_m: motor torques (..., n) [N·m].",
        )
