"""Kinematics and dynamics kernels in every coordinate set (suffix "", "_reduced", "_drive").

  fk_<frame>{s}(q, p) → 4×4 pose X_0F [m];  jacobian_<frame>{s}(q, p) → 6×n (LOCAL_WORLD_ALIGNED);
  M{s}(q, p) → n×n;  C{s}(q, qd, p) → n×n (Christoffel);  G{s}(q, p) → n;
  tau{s}(q, qd, qdd, p) → n (no friction);  friction{s}(qd, p) → n.
In a coordinate set x with q = T x + c:  M_x = Tᵀ M T,  C_x = Tᵀ C(q, T ẋ) T,  G_x = Tᵀ G,
τ_x = Tᵀ τ,  J_x = J T,  friction_x = Tᵀ f(T ẋ) (+ motor friction in drive space).
"""

from __future__ import annotations

from modelgen.algorithms.kinematics import frame_pose
from modelgen.derive.context import DerivationContext

COORD = {
    "joint": "q: joint positions (..., NQ) [rad or m]",
    "reduced": "q: independent joint positions (..., NQ_REDUCED) [rad or m]",
    "drive": "q: motor positions theta = ACTUATION @ q_ind (..., NQ_DRIVE) [rad]",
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
    poses = {f: frame_pose(ctx.tree, ctx.world, f) for f in ctx.tree.frames}
    for cs in ctx.coordinates:
        n, s = cs.n, cs.suffix
        coord = COORD[cs.kind]
        drive = " Motor space: tau_joint = ACTUATION.T @ tau_motor." if cs.kind == "drive" else ""
        ctx.add(
            f"M{s}",
            ctx.args(cs, "q"),
            ctx.term(cs, "M"),
            (n, n),
            "inertia matrix M",
            f"M{s}",
            api_doc=f"Inertia matrix M(q), (..., n, n) [kg·m²]. {coord}.{drive}",
        )
        ctx.add(
            f"C{s}",
            ctx.args(cs, "q", "qd"),
            ctx.term(cs, "C"),
            (n, n),
            "Coriolis matrix C (Christoffel)",
            f"C{s}",
            api_doc=f"Coriolis matrix C(q, qd) from the Christoffel symbols of M (Mdot - 2C skew), (..., n, n) "
            f"[N·m·s/rad]. {coord}; qd its rates.{drive}",
        )
        ctx.add(
            f"G{s}",
            ctx.args(cs, "q"),
            ctx.term(cs, "G"),
            (n,),
            "gravity vector G",
            f"G{s}",
            api_doc=f"Gravity vector G(q) = dP/dq, (..., n) [N·m or N]. {coord}.{drive}",
        )
        ctx.add(
            f"tau{s}",
            ctx.args(cs, "q", "qd", "qdd"),
            ctx.term(cs, "tau"),
            (n,),
            "inverse dynamics",
            f"tau{s}",
            api_doc=f"Inverse dynamics M qdd + C qd + G, (..., n) [N·m or N], without friction. {coord}.{drive}",
        )
        ctx.add(
            f"friction{s}",
            ctx.args(cs, "qd"),
            ctx.term(cs, "friction"),
            (n,),
            "friction torque",
            f"friction{s}",
            api_doc=f"Friction torque viscous*qd + coulomb*sign(qd), (..., n) [N·m or N]; it opposes motion "
            f"(M qdd + C qd + G + friction = tau). qd: rates of the coordinates below. {coord}.{drive}",
        )
        for frame, stem in ctx.frame_kernels.items():
            ctx.add(
                f"fk_{stem}{s}",
                ctx.args(cs, "q"),
                ctx.through(cs, poses[frame]),
                (4, 4),
                f"pose of {frame}",
                f"fk{s}",
                frame,
                api_doc=f"Pose X_0F of ``frame`` in the base frame, (..., 4, 4) [m]. {coord}.",
            )
            ctx.add(
                f"jacobian_{stem}{s}",
                ctx.args(cs, "q"),
                ctx.term(cs, f"J:{frame}"),
                (6, n),
                f"geometric Jacobian of {frame}",
                f"jacobian{s}",
                frame,
                api_doc=f"Geometric Jacobian of ``frame``, (..., 6, n): rows [linear (m/s); angular (rad/s)] "
                f"per unit rate, base axes at the frame origin (LOCAL_WORLD_ALIGNED). {coord}.",
            )
