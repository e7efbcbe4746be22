"""Tendon-driven joints with backlash and the Shadow-hand joint position loop (seed 004).

Per independent joint i (rows of tendon_params(p): pretension P, backlash b, stiffness k,
friction f_t), an actuator coordinate θ_i (motor + tendon, in joint-angle units) drives the
joint through a double-acting tendon pair:

    δ = θ − q,     τ_t(δ) = k·dz(δ, b/2) + k_p·δ,   dz(δ, w) = sign(δ)·max(|δ| − w, 0)

Both tendons are held at the pretension P by their (very compliant) pretension springs, so
inside the dead band |δ| ≤ b/2 their pulls cancel and no torque reaches the joint (k_p, the
pretension springs' net stiffness, defaults to 0); beyond it the taut tendon transmits with
stiffness k. Tendon tensions (strain gauges): P + max(τ_t, 0) and P + max(−τ_t, 0).
Dynamics:

    link:      M q̈ + C q̇ + G + f_joint = τ_t + Jᵀ F_contact       (reduced coordinates)
    actuator:  J_a θ̈ + b_a θ̇ + τ_t + f_path = τ_a

with dry friction on the tendon path (Coulomb = static = f_t, exact sticking) on θ̇. τ_a comes
from :class:`JointPositionLoop` (the inner loop, its own period) or directly from the command
(``inner_loop=None``).
"""

from __future__ import annotations

import numpy as np

from .api import check_gain
from .sensors import quantize
from .transmissions import _TwoMass

ENCODER_RESOLUTION = np.deg2rad(0.2)  # default motor-encoder step [rad]


class JointPositionLoop:
    """Cascaded joint position loop of the Shadow hand (seed 004, Sec. V-A), every ``period``.

        e_q = dz(q_d − q̂, dz_pos);  ω_d = K_p_pos e_q + K_i_pos ∫ e_q
        e_ω = dz(ω_d − ω̂, dz_vel);  τ_a = sat(K_p_vel e_ω + K_i_vel ∫ e_ω + K_d_vel ė_ω, ±τ_max)

    q̂ = quantize(q, resolution) (joint sensor, 0.2° default), ω̂ its difference per loop
    period. Integrators freeze while the output saturates (conditional anti-windup) and inside
    a dead band. τ_max (n,) [N·m] is set by the outer controller (command [q_d, τ_max]).
    The defaults (K_p_pos 30, K_p_vel 2e-3, K_i_vel 1, dz_pos 5 mrad) make a stable sampled loop
    with the TendonPlant defaults (actuator damping 1e-2): the velocity is measured on the joint
    but the torque acts across the tendon, so larger K_p_vel or less actuator damping excite the
    tendon resonance (~50 Hz); tests/test_sim_tendon_loop.py checks the spectral radius.

    Parameters
    ----------
    n : int
        Number of joints.
    period : float
        Loop period [s] (1 kHz default).
    K_p_pos : float or array_like
        Position gain [1/s], > 0.
    K_i_pos : float or array_like
        Position integral gain [1/s²], ≥ 0.
    K_p_vel : float or array_like
        Velocity gain [N·m·s/rad], > 0.
    K_i_vel : float or array_like
        Velocity integral gain [N·m/rad], ≥ 0.
    K_d_vel : float or array_like
        Velocity derivative gain [N·m·s²/rad], ≥ 0.
    dz_pos : float or array_like
        Position dead band [rad], ≥ 0.
    dz_vel : float or array_like
        Velocity dead band [rad/s], ≥ 0.
    tau_max : float or array_like
        Initial torque saturation [N·m], ≥ 0.
    resolution : float
        Joint sensor resolution [rad].
    """

    def __init__(
        self,
        n,
        *,
        period=1e-3,
        K_p_pos=30.0,
        K_i_pos=0.0,
        K_p_vel=2e-3,
        K_i_vel=1.0,
        K_d_vel=0.0,
        dz_pos=0.005,
        dz_vel=0.0,
        tau_max=0.1,
        resolution=ENCODER_RESOLUTION,
    ):
        self.n = n
        self.period = float(check_gain("period", period))
        self.K_p_pos, self.K_p_vel = (
            check_gain("K_p_pos", K_p_pos, shape=(n,)),
            check_gain("K_p_vel", K_p_vel, shape=(n,)),
        )
        self.K_i_pos = check_gain("K_i_pos", K_i_pos, positive=False, shape=(n,))
        self.K_i_vel = check_gain("K_i_vel", K_i_vel, positive=False, shape=(n,))
        self.K_d_vel = check_gain("K_d_vel", K_d_vel, positive=False, shape=(n,))
        self.dz_pos = check_gain("dz_pos", dz_pos, positive=False, shape=(n,))
        self.dz_vel = check_gain("dz_vel", dz_vel, positive=False, shape=(n,))
        self.tau_max0 = check_gain("tau_max", tau_max, positive=False, shape=(n,))
        self.resolution = float(resolution)
        self.reset()

    def reset(self) -> None:
        """Clear the integrators and the previous sample; τ_max back to its initial value."""
        self.tau_max = self.tau_max0.copy()
        self.iq, self.iw = np.zeros(self.n), np.zeros(self.n)
        self.q_prev, self.ew_prev = None, np.zeros(self.n)
        self.tau = np.zeros(self.n)
        self.next_t = 0.0

    def update(self, q, q_d):
        """Run one loop period.

        Parameters
        ----------
        q : numpy.ndarray
            (n,) true joint positions [rad] (quantized here).
        q_d : numpy.ndarray
            (n,) joint set-points [rad].

        Returns
        -------
        numpy.ndarray
            τ_a (n,) actuator torques [N·m], saturated at ±τ_max.
        """
        T = self.period
        qm = quantize(q, self.resolution)
        w = np.zeros(self.n) if self.q_prev is None else (qm - self.q_prev) / T
        self.q_prev = qm
        eq = _dz(q_d - qm, self.dz_pos)
        wd = self.K_p_pos * eq + self.K_i_pos * self.iq
        ew = _dz(wd - w, self.dz_vel)
        raw = self.K_p_vel * ew + self.K_i_vel * self.iw + self.K_d_vel * (ew - self.ew_prev) / T
        self.ew_prev = ew
        tau = np.clip(raw, -self.tau_max, self.tau_max)
        free = tau == raw
        self.iq += np.where(free, eq, 0.0) * T
        self.iw += np.where(free, ew, 0.0) * T
        self.tau = tau
        return tau


def _dz(e, w):
    return np.sign(e) * np.maximum(np.abs(e) - w, 0.0)


class TendonPlant(_TwoMass):
    """Tendon-driven finger (seed 004): see the module docstring.

    Parameters
    ----------
    model : module
        Generated package with tendon_params (reduced coordinates when coupled).
    p : array_like or None
        Parameter vector (model.PARAM_NAMES), default model.P0.
    inner_loop : JointPositionLoop or None
        The joint loop (command q_d (n,) or [q_d, τ_max] (2n,)); None: command = actuator
        torque τ_a (n,).
    friction : str or Friction or None
        'model' (joint friction and the tendon-path friction f_t), a Friction, or None.
    gravity : bool
        False drops G.
    clamp_link : bool
        Hold the link fixed (test rig).
    contact : Contact or None
        A :class:`~runtime.sim.contact.Contact` at ``frame``.
    frame : str
        Generated frame of the contact point.
    q0, theta0 : array_like or None
        (n,) initial joint and actuator positions [rad] (θ0 default q0).
    actuator_inertia : float
        J_a [kg·m²], > 0 (not in the paper; small against the link).
    actuator_damping : float
        b_a [N·m·s/rad], ≥ 0; 1e-2 (back-EMF and gear losses) damps the tendon resonance the
        loop would excite.
    pretension_stiffness : float
        Net stiffness of the pretension springs [N·m/rad], ≥ 0.
    backend : str
        'auto' | 'c' | 'numpy' kernels (:func:`~runtime.sim.backend.select_backend`).
    """

    def __init__(
        self,
        model,
        *,
        p=None,
        inner_loop: JointPositionLoop | None = None,
        friction="model",
        gravity=True,
        clamp_link=False,
        contact=None,
        frame="tip",
        q0=None,
        theta0=None,
        actuator_inertia=1e-4,
        actuator_damping=1e-2,
        pretension_stiffness=0.0,
        backend="auto",
    ):
        if not hasattr(model, "tendon_params"):
            raise ValueError(f"model {model.NAME} has no tendon_params (no tendon transmission)")
        space = "reduced" if hasattr(model, "NQ_REDUCED") else "joint"
        self.A = np.eye(kernels_n(model, space))
        self._setup(model, space, p, gravity, clamp_link, contact, frame, q0, theta0, backend)
        Tp = np.asarray(model.tendon_params(self.p))
        n = self.n
        if Tp.shape[0] != n:
            raise ValueError(f"tendon_params: expected {n} rows (one per {space} joint), got {Tp.shape[0]}")
        self.P, self.b, self.k, self.f_path = (Tp[:, i].copy() for i in range(4))
        self.Jm = np.full(n, float(check_gain("actuator_inertia", actuator_inertia)))
        self.ba = np.full(n, float(check_gain("actuator_damping", actuator_damping, positive=False)))
        self.kp = np.full(n, float(check_gain("pretension_stiffness", pretension_stiffness, positive=False)))
        path = [[0.0, f, f] for f in self.f_path]
        self.friction = self._make_friction(friction, np.eye(n), path, [f"tendon:{s}" for s in self.names])
        self.loop = inner_loop
        self.nu = 2 * n if inner_loop is not None else n
        self.reset()

    @property
    def nu_accepted(self) -> tuple:
        """Command sizes accepted: (n,) actuator torques, or with the inner loop q_d (n,) and
        [q_d, τ_max] (2n,)."""
        return (self.n, 2 * self.n) if self.loop is not None else (self.n,)

    def reset(self) -> None:
        super().reset()
        if self.loop is not None:
            self.loop.reset()

    def default_command(self):
        if self.loop is None:
            return np.zeros(self.n)
        return np.concatenate([self.q0, self.loop.tau_max0])

    def full_command(self, cmd):
        """Map q_d (n,) to [q_d, current τ_max] (2n,) when the inner loop is on.

        Parameters
        ----------
        cmd : numpy.ndarray
            (n,) or (2n,) command.

        Returns
        -------
        numpy.ndarray
            The applied command, flat.
        """
        cmd = np.asarray(cmd, dtype=float).reshape(-1)
        if self.loop is not None and cmd.size == self.n:
            return np.concatenate([cmd, self.loop.tau_max])
        return cmd

    def tendon_torque(self, x):
        """Return the tendon torque τ_t(δ) = k dz(δ, b/2) + k_p δ, δ = θ − q.

        Parameters
        ----------
        x : numpy.ndarray
            Positions (2n,) [q, θ] [rad].

        Returns
        -------
        numpy.ndarray
            τ_t (n,) [N·m].
        """
        n = self.n
        d = x[n:] - x[:n]
        return self.k * _dz(d, self.b / 2) + self.kp * d

    def on_physics_step(self, t, x, v, u) -> None:
        """Run the inner loop when its sample time is reached (called before each step).

        Parameters
        ----------
        t : float
            Start time of the physics step [s].
        x, v : numpy.ndarray
            State (2n,) [q, θ] at t.
        u : numpy.ndarray
            Held command [q_d, τ_max] (2n,) or q_d (n,).
        """
        if self.loop is None or t + 1e-12 < self.loop.next_t:
            return
        u = np.asarray(u, dtype=float)
        if u.size == 2 * self.n:
            self.loop.tau_max = np.maximum(u[self.n :], 0.0)
        self.loop.update(x[: self.n], u[: self.n])
        self.loop.next_t += self.loop.period

    def _coupling(self, x, v, u):
        tt = self.tendon_torque(x)
        ta = self.loop.tau if self.loop is not None else np.asarray(u, dtype=float)[: self.n]
        return tt, ta - self.ba * v[self.n :] - tt

    def _stiff(self, x):
        n = self.n
        d = x[n:] - x[:n]
        kk = self.k * (np.abs(d) > self.b / 2) + self.kp
        K = np.zeros((2 * n, 2 * n))
        K[:n, :n], K[:n, n:], K[n:, :n], K[n:, n:] = np.diag(kk), -np.diag(kk), -np.diag(kk), np.diag(kk)
        D = np.zeros((2 * n, 2 * n))
        D[n:, n:] = np.diag(self.ba)
        return K, D

    def outputs(self, x, v) -> dict:
        n, tt = self.n, self.tendon_torque(x)
        out = {
            "q": x[:n],
            "qd": v[:n],
            "tau_tendon": tt,
            "tension": np.stack([self.P + np.maximum(tt, 0), self.P + np.maximum(-tt, 0)], axis=-1),
        }
        return self._contact_output(x, v, out)

    def signals(self, x, v) -> dict:
        s = {"tau_tendon": self.tendon_torque(x), "theta": x[self.n :].copy()}
        if self.loop is not None:
            s["tau_actuator"], s["tau_max"] = self.loop.tau.copy(), self.loop.tau_max.copy()
        if self.friction is not None:
            s["friction_stuck"] = self.friction.stuck.astype(float)
        if self.contact is not None:
            s["contact_force"] = self._contact_force(x, v)
            s["contact_sliding"] = np.array([float(self.contact.sliding)])
        return s


def kernels_n(model, space):
    """Number of coordinates of a model in a space.

    Parameters
    ----------
    model : module
        A generated package.
    space : str
        'reduced' or 'joint'.

    Returns
    -------
    int
        NQ_REDUCED or NQ.
    """
    return model.NQ_REDUCED if space == "reduced" else model.NQ
