"""Classical position-based force control (seed 004, Sec. III-B and V-B, Fig. 11): the baseline.

A PI on the force error produces a fingertip position set-point; the joint position loops track
it through the inverse kinematics at a fixed (full) torque saturation:

    X_d,k = X_0 + ΔX_k,   ΔX = C_F(z) (F_d − F_c),   C_F(z) = k_p + k_i T_s / (z − 1)

i.e. ΔX_k = k_p e_k + S_k, S_{k+1} = S_k + k_i T_s e_k (forward-type integrator), q_d = G⁻¹(X_d).
X_0 is the fingertip position when the loop starts (or given). F is the force of the finger on
the object, so ΔX along F pushes into the object. Units: k_p [m/N], k_i [m/(N·s)]; the force
loop gain through a contact of stiffness k_e is k_e·(k_p + k_i T_s …), so one set of gains must
keep k_i T_s k_e < 2 on the stiffest object. (The paper's k_p = 0.001, k_i = 0.03 read in m/N give
k_p k_e = 10 on 10 kN/m and would not be stable; they are mm-scale or dimensionless numbers.)
"""

from __future__ import annotations

import numpy as np

from runtime.controllers.max_torque_force import inverse_kinematics
from runtime.sim.api import Measurement, Reference, check_gain


class PositionForce:
    """Position-based force PI (seed 004 baseline); output [q_d (3) rad, τ_max (3) N·m].

    Parameters (keyword-only)
    ----------
    model : generated seed-004 package. k_p [m/N] ≥ 0, k_i [m/(N·s)] > 0, dt T_s [s].
    tau_limit : (3,) or scalar fixed joint torque saturation [N·m].
    X_0 : (3,) [m] base set-point, None = fingertip position at the first update.
    max_step : m, bound on |ΔX| (a safety clamp, also the anti-windup of S).
    """

    output = "position_setpoint_torque_limit"

    def __init__(self, *, model, k_p, k_i, dt, tau_limit, X_0=None, max_step=0.02, frame="tip", p=None):
        self.model, self.p = model, np.array(model.P0 if p is None else p, dtype=float)
        self.n = int(model.NQ_REDUCED)
        self.k_p = float(check_gain("k_p", k_p, positive=False))
        self.k_i = float(check_gain("k_i", k_i))
        self.dt = float(check_gain("dt", dt))
        self.tau_limit = check_gain("tau_limit", tau_limit, shape=(self.n,))
        self.max_step = float(check_gain("max_step", max_step))
        self.X_0_given = None if X_0 is None else np.asarray(X_0, dtype=float).reshape(3)
        self.frame = frame
        self.reset()

    def reset(self) -> None:
        self.S = np.zeros(3)
        self.X_0 = None if self.X_0_given is None else self.X_0_given.copy()
        self.q_last = None

    def law(self, q_c, F_c, F_d):
        q_c = np.asarray(q_c, dtype=float)
        e = np.asarray(F_d, dtype=float) - np.asarray(F_c, dtype=float)
        e = np.where(np.isfinite(e), e, 0.0)
        if self.X_0 is None:
            self.X_0 = self.model.fk_reduced(q_c, self.p, self.frame)[:3, 3]
        dX = self.k_p * e + self.S
        self.S = np.clip(self.S + self.k_i * self.dt * e, -self.max_step, self.max_step)
        dX = np.clip(dX, -self.max_step, self.max_step)
        start = q_c if self.q_last is None else self.q_last
        q_d = inverse_kinematics(self.model, self.X_0 + dX, start, self.p, self.frame)
        if not np.all(np.isfinite(q_d)):
            q_d = q_c
        self.q_last = q_d
        return q_d, self.tau_limit.copy()

    def update(self, t: float, y: Measurement, ref: Reference) -> np.ndarray:
        F_d = ref.extra.get("force", ref.pos)
        q_d, tau_max = self.law(y.q, y.extra["force"], F_d)
        return np.concatenate([q_d, tau_max])
