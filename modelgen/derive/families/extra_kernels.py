"""Jacobian derivatives, forward dynamics and energies in every coordinate set (suffix s = "",
"_reduced", "_drive"; q = T x + c, q̇ = T ẋ as in families/dynamics.py):

  jacobian_dot_<frame>{s}(q, qd, p) → 6×n  J̇_x = J̇(q, T ẋ) T (LOCAL_WORLD_ALIGNED, like jacobian)
  jacobian_dot_qd_<frame>{s}(q, qd, p) → 6  J̇_x ẋ: [classical p̈ of the origin; ω̇] at ẍ = 0
  forward_dynamics{s}(q, qd, tau, p) → n   ẍ = M_x⁻¹ (τ_x − Tᵀ h(q, T ẋ) − friction_x(ẋ))
  forward_dynamics_nofriction{s}(q, qd, tau, p) → n   the same without the friction term
  kinetic_energy{s}(q, qd, p) → scalar (...)  ½ ẋᵀ M_x ẋ [J]
  potential_energy{s}(q, p) → scalar (...)  P(T x + c) [J], Pinocchio's zero

h = C q̇ + G is the recursive Newton–Euler τ at q̈ = 0 (cheaper than C q̇ + G). friction_x is the
model friction of ``friction{s}`` (viscous + Coulomb sign, motor friction in drive space). A
simulator with stick–slip friction computes its own friction torque τ_f and calls
``forward_dynamics_nofriction(q, qd, tau - tau_f)``.
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.energy import kinetic_energy, potential_energy
from modelgen.algorithms.forward_dynamics import forward_dynamics
from modelgen.algorithms.jacobian_dot import classical_acceleration_bias, jacobian_time_derivative
from modelgen.derive.context import DerivationContext
from modelgen.derive.families.dynamics import COORD
from modelgen.ir import Arg

TAU = {
    "joint": "tau: joint torques (..., n) [N·m or N]",
    "reduced": "tau: generalized forces on the independent joints, T.T @ tau_joint (..., n) [N·m or N]",
    "drive": "tau: motor torques (..., n) [N·m]",
}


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
    P = potential_energy(ctx.tree, ctx.world)
    for cs in ctx.coordinates:
        n, s, kind = cs.n, cs.suffix, cs.kind
        x, xd, _ = ctx.coordinate_symbols(cs)
        coord = COORD[kind]
        M, h, fr = ctx.term(cs, "M"), ctx.term(cs, "h"), ctx.term(cs, "friction")
        tau = ca.SX.sym(f"tau_{kind}", n)
        fd_args = ctx.args(cs, "q", "qd")
        fd_args.insert(2, (Arg("tau", (n,), TAU[kind]), tau))
        ctx.add(
            f"forward_dynamics{s}",
            fd_args,
            forward_dynamics(M, h + fr, tau),
            (n,),
            "forward dynamics with model friction",
            f"forward_dynamics{s}",
            api_doc=f"Forward dynamics qdd = M^-1 (tau - C qd - G - friction(qd)), (..., n) [rad/s² or m/s²], "
            f"friction = viscous*qd + coulomb*sign(qd) as in ``friction{s}`` (LDL^T solve). {coord}; "
            f"qd its rates; {TAU[kind]}.",
        )
        ctx.add(
            f"forward_dynamics_nofriction{s}",
            fd_args,
            forward_dynamics(M, h, tau),
            (n,),
            "forward dynamics without friction",
            f"forward_dynamics_nofriction{s}",
            api_doc=f"Forward dynamics without friction qdd = M^-1 (tau - C qd - G), (..., n) [rad/s² or m/s²]: "
            f"for a simulator that adds its own (stick-slip) friction torque to tau. {coord}; qd its "
            f"rates; {TAU[kind]}.",
        )
        ctx.add(
            f"kinetic_energy{s}",
            ctx.args(cs, "q", "qd"),
            kinetic_energy(M, xd),
            (),
            "kinetic energy",
            f"kinetic_energy{s}",
            api_doc=f"Kinetic energy 1/2 qd^T M qd (armature included), shape (...) [J]. {coord}; qd its rates.",
        )
        ctx.add(
            f"potential_energy{s}",
            ctx.args(cs, "q"),
            ctx.through(cs, P),
            (),
            "potential energy",
            f"potential_energy{s}",
            api_doc="Gravitational potential energy -sum m g.p_com over the moving links, shape (...) [J]; "
            f"same zero as Pinocchio's computePotentialEnergy; G = dP/dq. {coord}.",
        )
        for frame, stem in ctx.frame_kernels.items():
            J = ctx.term(cs, f"J:{frame}")
            ctx.add(
                f"jacobian_dot_{stem}{s}",
                ctx.args(cs, "q", "qd"),
                jacobian_time_derivative(J, x, xd),
                (6, n),
                f"Jacobian time derivative of {frame}",
                f"jacobian_dot{s}",
                frame,
                api_doc=f"Time derivative dJ/dt of ``jacobian{s}`` along qd, (..., 6, n) (LOCAL_WORLD_ALIGNED, "
                f"rows [linear; angular]). {coord}; qd its rates.",
            )
            ctx.add(
                f"jacobian_dot_qd_{stem}{s}",
                ctx.args(cs, "q", "qd"),
                classical_acceleration_bias(J, x, xd),
                (6,),
                f"acceleration bias of {frame}",
                f"jacobian_dot_qd{s}",
                frame,
                api_doc=f"Acceleration bias Jdot qd, (..., 6): [classical acceleration d²p/dt² of the frame origin "
                f"at qdd = 0 (m/s²); angular acceleration (rad/s²)], base axes. {coord}; qd its rates.",
            )
