"""Kinematics and dynamics kernels in every coordinate set (suffix "", "_reduced", "_drive").

  fk_<frame>{s}(q, p) → 4×4 pose X_0F [m];  jacobian_<frame>{s}(q, p) → 6×n (LOCAL_WORLD_ALIGNED);
  M{s}(q, p) → n×n;  C{s}(q, qd, p) → n×n (Christoffel);  G{s}(q, p) → n;
  tau{s}(q, qd, qdd, p) → n (no friction);  friction{s}(qd, p) → n.
In a coordinate set x with q = T x + c:  M_x = Tᵀ M T,  C_x = Tᵀ C(q, T ẋ) T,  G_x = Tᵀ G,
τ_x = Tᵀ τ,  J_x = J T,  friction_x = Tᵀ f(T ẋ) (+ motor friction in drive space).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.friction import friction_torque
from modelgen.algorithms.kinematics import frame_jacobian, frame_pose
from modelgen.model.context import DerivationContext

COORD = {"joint": "q: joint positions (..., NQ) [rad or m]",
         "reduced": "q: independent joint positions (..., NQ_REDUCED) [rad or m]",
         "drive": "q: motor positions theta = ACTUATION @ q_ind (..., NQ_DRIVE) [rad]"}


def emit(ctx: DerivationContext) -> None:
    poses = {f: frame_pose(ctx.tree, ctx.sym, ctx.world, f) for f in ctx.tree.frames}
    jacs = {f: frame_jacobian(ctx.tree, ctx.sym, ctx.world, f) for f in ctx.tree.frames}
    for cs in ctx.coordinates:
        n, s = cs.n, cs.suffix
        T = ca.DM(cs.T)
        Tt = T.T
        coord = COORD[cs.kind]
        drive = " Motor space: tau_joint = ACTUATION.T @ tau_motor." if cs.kind == "drive" else ""
        _, xd, _ = ctx.coordinate_symbols(cs)
        fr = ca.mtimes(Tt, ctx.through(cs, ctx.full["friction"]))
        if cs.extra_friction:
            fr = fr + friction_torque(list(cs.extra_friction), ctx.sym, xd)
        full = ctx.full
        ctx.add(f"M{s}", ctx.args(cs, "q"), ca.mtimes([Tt, ctx.through(cs, full["M"]), T]), (n, n),
                "inertia matrix M", f"M{s}", api_doc=f"Inertia matrix M(q), (..., n, n) [kg·m²]. {coord}.{drive}")
        ctx.add(f"C{s}", ctx.args(cs, "q", "qd"), ca.mtimes([Tt, ctx.through(cs, full["C"]), T]), (n, n),
                "Coriolis matrix C (Christoffel)", f"C{s}",
                api_doc=f"Coriolis matrix C(q, qd) from the Christoffel symbols of M (Mdot - 2C skew), (..., n, n) "
                        f"[N·m·s/rad]. {coord}; qd its rates.{drive}")
        ctx.add(f"G{s}", ctx.args(cs, "q"), ca.mtimes(Tt, ctx.through(cs, full["G"])), (n,), "gravity vector G",
                f"G{s}", api_doc=f"Gravity vector G(q) = dP/dq, (..., n) [N·m or N]. {coord}.{drive}")
        ctx.add(f"tau{s}", ctx.args(cs, "q", "qd", "qdd"), ca.mtimes(Tt, ctx.through(cs, full["tau"])), (n,),
                "inverse dynamics", f"tau{s}",
                api_doc=f"Inverse dynamics M qdd + C qd + G, (..., n) [N·m or N], without friction. {coord}.{drive}")
        ctx.add(f"friction{s}", ctx.args(cs, "qd"), fr, (n,), "friction torque", f"friction{s}",
                api_doc=f"Friction torque viscous*qd + coulomb*sign(qd), (..., n) [N·m or N]; it opposes motion "
                        f"(M qdd + C qd + G + friction = tau). qd: rates of the coordinates below. {coord}.{drive}")
        for frame, stem in ctx.frame_kernels.items():
            ctx.add(f"fk_{stem}{s}", ctx.args(cs, "q"), ctx.through(cs, poses[frame]), (4, 4), f"pose of {frame}",
                    f"fk{s}", frame, api_doc=f"Pose X_0F of ``frame`` in the base frame, (..., 4, 4) [m]. {coord}.")
            ctx.add(f"jacobian_{stem}{s}", ctx.args(cs, "q"), ca.mtimes(ctx.through(cs, jacs[frame]), T), (6, n),
                    f"geometric Jacobian of {frame}", f"jacobian{s}", frame,
                    api_doc=f"Geometric Jacobian of ``frame``, (..., 6, n): rows [linear (m/s); angular (rad/s)] "
                            f"per unit rate, base axes at the frame origin (LOCAL_WORLD_ALIGNED). {coord}.")
