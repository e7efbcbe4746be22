"""Plants with a transmission between motor and link: elastic (seed 001) and tendon (seed 004).

Both have positions x = [q (n link coordinates), θ (n motor/actuator coordinates)] and a
block-diagonal mass diag(M(q), J_m); friction elements act on q̇ (joint friction) and θ̇ (motor
or tendon-path friction) with the exact sticking of ``friction.py``.
"""

from __future__ import annotations

import numpy as np

from .api import Plant
from .backend import bind_kernels, kernels
from .contact import Contact
from .friction import Friction, elements_for


class _TwoMass(Plant):
    """Shared machinery: subclasses define _coupling(x, v, u) -> (link force, motor force)
    and _stiff() -> (K, D) (2n, 2n) or None."""

    contact: Contact | None = None

    def _setup(self, model, space, p, gravity, clamp_link, contact, frame, q0, theta0, backend="auto"):
        k = bind_kernels(model, space, p, backend)
        self.model, self.space, self.p, self.backend = model, space, k["p"], k["backend"]
        self.n, self.names = k["n"], list(k["names"])
        self._M, self._tau, self._G, self._fk, self._J = k["M"], k["tau"], k["G"], k["fk"], k["jacobian"]
        self._kern = k["module"]
        self.gravity, self.clamp_link, self.contact, self.frame = bool(gravity), bool(clamp_link), contact, frame
        n = self.n
        self.q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(n)
        self.theta0 = (self.A @ self.q0) if theta0 is None else np.asarray(theta0, dtype=float).reshape(n)
        self._zero = np.zeros(n)
        self.state_names = [f"q[{s}]" for s in self.names] + [f"theta[{i}]" for i in range(n)]
        self.state_names += [s.replace("q[", "qd[", 1).replace("theta[", "theta_d[", 1) for s in self.state_names]

    def _make_friction(self, friction, motor_rows, motor_params, motor_names):
        if friction is None or friction is False:
            return None
        if isinstance(friction, Friction):
            return friction
        n = self.n
        jm, jp, jn = elements_for(self.model, self.space, self.p, which=("joint",))
        rows = [np.concatenate([r, np.zeros(n)]) for r in jm]
        rows += [np.concatenate([np.zeros(n), r]) for r in motor_rows]
        params = list(jp) + list(motor_params)
        return (
            Friction(np.array(rows).reshape(-1, 2 * n), np.array(params).reshape(-1, 3), list(jn) + list(motor_names))
            if rows
            else None
        )

    def initial_state(self):
        return np.concatenate([self.q0, self.theta0]), np.zeros(2 * self.n)

    def reset(self) -> None:
        if self.friction is not None:
            self.friction.reset()
        if self.contact is not None:
            self.contact.reset()
        self._start = None

    def _contact(self, q, qd):
        X = self._fk(q, self.p, self.frame)
        J = self._J(q, self.p, self.frame)[:3]
        return X[:3, 3], J

    def contact_state(self, x, v):
        """Return the contact frame's position and the environment's force on it.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (2n,) [q, θ] and its rates.

        Returns
        -------
        tuple of numpy.ndarray
            (pos, F): position of ``frame`` (3,) [m] and force of the environment on it (3,) [N],
            base axes (needs a contact).
        """
        n = self.n
        pos, J = self._contact(x[:n], v[:n])
        return pos, self.contact.force(pos, J @ v[:n])

    def _contact_force(self, x, v):
        """Force of the environment on the fingertip F (3,) [N], base axes (needs a contact)."""
        n = self.n
        pos, J = self._contact(x[:n], v[:n])
        return self.contact.force(pos, J @ v[:n])

    def _contact_output(self, x, v, out) -> dict:
        """Add out['force'] = −F (finger on object [N]) when the plant has a contact."""
        if self.contact is not None:
            out["force"] = -self._contact_force(x, v)
        return out

    def _mass_rhs(self, x, v, u):
        n = self.n
        q, qd = x[:n], v[:n]
        Mf = np.zeros((2 * n, 2 * n))
        Mf[:n, :n] = self._M(q, self.p)
        Mf[n:, n:] = np.diag(self.Jm)
        link, motor = self._coupling(x, v, u)
        bias = self._tau(q, qd, self._zero, self.p)
        if not self.gravity:
            bias = bias - self._G(q, self.p)
        link = link - bias
        if self.contact is not None:
            pos, J = self._contact(q, qd)
            link = link + J.T @ self.contact.force(pos, J @ qd)
        return Mf, np.concatenate([link, motor])

    def _solve(self, Mf, r, v):
        fr = self.friction
        if fr is not None:
            return fr.accel(Mf, r - fr.force(v))
        return np.linalg.solve(Mf, r)

    def _clamp(self, a):
        if self.clamp_link:
            a = a.copy()
            a[: self.n] = 0.0
        return a

    def begin_step(self, x, v, u) -> None:
        Mf, r = self._mass_rhs(x, v, u)
        if self.clamp_link:  # an infinitely heavy link: only the motor side moves
            Mf[: self.n, : self.n] = np.eye(self.n) * 1e12
        a0 = self.friction.begin_step(v, Mf, r) if self.friction is not None else np.linalg.solve(Mf, r)
        self._start = (x, v, Mf, r, self._clamp(a0))

    def accel(self, x, v, u):
        s = self._start
        if s is not None and s[0] is x and s[1] is v:
            return s[4]
        Mf, r = self._mass_rhs(x, v, u)
        return self._clamp(self._solve(Mf, r, v))

    def implicit_accel(self, x, v, u, h):
        s = self._start
        if s is None or s[0] is not x:
            self.begin_step(x, v, u)
            s = self._start
        _, _, Mf, r, a0 = s
        K, D = self._stiff(x)
        if self.contact is not None:
            n = self.n
            pos, J = self._contact(x[:n], v[:n])
            KD = self.contact.stiffness_matrices(pos)
            if KD is not None:
                K, D = K.copy(), D.copy()
                K[:n, :n] += J.T @ KD[0] @ J
                D[:n, :n] += J.T @ KD[1] @ J
        return self._clamp(self._solve(Mf + h * D + h * h * K, r - h * (K @ v), v))

    def end_step(self, x, v):
        s, self._start = self._start, None
        if self.clamp_link:
            v = v.copy()
            v[: self.n] = 0.0
        if self.friction is not None:
            v = self.friction.end_step(v, s[2] if s is not None else None)
        if self.contact is not None:
            n = self.n
            pos, J = self._contact(x[:n], v[:n])
            self.contact.end_step(pos, J @ v[:n])
        return v


class ElasticPlant(_TwoMass):
    """Series-elastic joints (seed 001), spring in motor space.

        link:   M(q) q̈ + C q̇ + G + f_joint = Aᵀ τ_s + Jᵀ F_contact
        motor:  J_m θ̈ + B_m θ̇ + τ_s + f_motor = u          (u: motor torque command)
        spring: τ_s = K (θ − A q)

    The law is the generated ``elastic_state_derivative_nofriction`` (modelgen's elastic
    family); the plant adds its own exact-sticking friction (f_joint through tau_link, f_motor
    through τ_m) and the contact force (tau_link). A = ACTUATION (differential base; identity
    without one); K, J_m, B_m per drive coordinate from elastic_params(p). The joint-torque
    sensor reads τ_s per drive coordinate ('tau_sensor', N·m) and Aᵀ τ_s ('tau_joint').

    Parameters
    ----------
    model : module
        Generated package with elastic_params and elastic_state_derivative_nofriction.
    p : array_like or None
        Parameter vector (model.PARAM_NAMES), default model.P0.
    friction : str or Friction or None
        'model' (joint friction_params and motor_friction_params), a Friction, or None.
    gravity : bool
        False drops G.
    clamp_link : bool
        Hold the link fixed (test rig).
    contact : Contact or None
        A :class:`~runtime.sim.contact.Contact` at ``frame``.
    frame : str
        Generated frame of the contact point.
    q0, theta0 : array_like or None
        (n,) initial link and motor positions [rad] (θ0 default A q0).
    backend : str
        'auto' | 'c' | 'numpy' kernels (:func:`~runtime.sim.backend.select_backend`).
    """

    def __init__(
        self,
        model,
        *,
        p=None,
        friction="model",
        gravity=True,
        clamp_link=False,
        contact=None,
        frame="tip",
        q0=None,
        theta0=None,
        backend="auto",
    ):
        if not hasattr(model, "elastic_params"):
            raise ValueError(f"model {model.NAME} has no elastic_params (no elastic transmission)")
        space = "reduced" if hasattr(model, "NQ_REDUCED") else "joint"
        self.A = np.asarray(getattr(model, "ACTUATION", np.eye(kernels(model, space)["n"])), dtype=float)
        self._setup(model, space, p, gravity, clamp_link, contact, frame, q0, theta0, backend)
        self._esd = getattr(self._kern, "elastic_state_derivative_nofriction", None)
        if self._esd is None:
            raise ValueError(
                f"model {model.NAME} has no elastic_state_derivative_nofriction (regenerate it with modelgen build)"
            )
        E = np.asarray(model.elastic_params(self.p))
        self.K, self.Jm, self.Bm = E[:, 0].copy(), E[:, 1].copy(), E[:, 2].copy()
        n = self.n
        if hasattr(model, "motor_friction_params"):
            Pm = np.asarray(model.motor_friction_params(self.p))
            keep = [i for i in range(n) if np.any(Pm[i] > 0)]
            mrows, mpar, mnames = np.eye(n)[keep], Pm[keep], [f"motor:{model.MOTOR_NAMES[i]}" for i in keep]
        else:
            mrows, mpar, mnames = [], [], []
        self.friction = self._make_friction(friction, mrows, mpar, mnames)
        KA = self.K[:, None] * self.A
        Kf = np.zeros((2 * n, 2 * n))
        Kf[:n, :n], Kf[:n, n:], Kf[n:, :n], Kf[n:, n:] = self.A.T @ KA, -KA.T, -KA, np.diag(self.K)
        Df = np.zeros((2 * n, 2 * n))
        Df[n:, n:] = np.diag(self.Bm)
        self._KD = (Kf, Df)
        self.nu = n
        self.reset()

    def spring_torque(self, x):
        """Return the spring torque τ_s = K (θ − A q) the joint-torque sensor reads.

        Parameters
        ----------
        x : numpy.ndarray
            Positions (2n,) [q, θ] [rad].

        Returns
        -------
        numpy.ndarray
            τ_s (n,) [N·m], one per drive coordinate.
        """
        n = self.n
        return self.K * (x[n:] - self.A @ x[:n])

    def _link_load(self, x, v):
        """Link-side load the generated law takes as tau_link (n,) [N·m]: Jᵀ F_contact, plus G
        when gravity is off (cancelling the kernel's G)."""
        n = self.n
        q, qd = x[:n], v[:n]
        load = np.zeros(n)
        if not self.gravity:
            load = load + self._G(q, self.p)
        if self.contact is not None:
            pos, J = self._contact(q, qd)
            load = load + J.T @ self.contact.force(pos, J @ qd)
        return load

    def _law(self, x, v, tau_m, tau_link):
        """[q̈, θ̈] (2n,) of the generated friction-free two-mass law
        ``elastic_state_derivative_nofriction`` (seed 001)."""
        n = self.n
        return np.asarray(self._esd(np.concatenate([x, v]), tau_m, tau_link, self.p))[2 * n :]

    def _mass_rhs(self, x, v, u):
        """Block mass diag(M(q), J_m) (2n, 2n) and the friction-free right-hand side
        r = diag(M, J_m) [q̈, θ̈] of the generated law (friction.py and the implicit step need
        the mass and the force separately)."""
        n = self.n
        Mf = np.zeros((2 * n, 2 * n))
        Mf[:n, :n] = self._M(x[:n], self.p)
        Mf[n:, n:] = np.diag(self.Jm)
        return Mf, Mf @ self._law(x, v, np.asarray(u, dtype=float), self._link_load(x, v))

    def accel(self, x, v, u):
        """Return v̇ = [q̈, θ̈] (2n,): one call of the generated law while no friction element is
        stuck (sliding friction enters as tau_link and τ_m), else the held-friction solve.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (2n,) [q, θ] and its rates.
        u : numpy.ndarray
            Motor torque command (n,) [N·m].

        Returns
        -------
        numpy.ndarray
            v̇ (2n,) [rad/s²].
        """
        s = self._start
        if s is not None and s[0] is x and s[1] is v:
            return s[4]
        fr, n = self.friction, self.n
        if fr is not None and fr.any_stuck:
            Mf, r = self._mass_rhs(x, v, u)
            return self._clamp(self._solve(Mf, r, v))
        tau_m, tau_link = np.asarray(u, dtype=float), self._link_load(x, v)
        if fr is not None:
            f = fr.force(v)
            tau_link, tau_m = tau_link - f[:n], tau_m - f[n:]
        return self._clamp(self._law(x, v, tau_m, tau_link))

    def _stiff(self, x):
        return self._KD

    def outputs(self, x, v) -> dict:
        n, ts = self.n, self.spring_torque(x)
        out = {"q": x[:n], "qd": v[:n], "tau_sensor": ts, "tau_joint": self.A.T @ ts, "theta": x[n:], "theta_d": v[n:]}
        return self._contact_output(x, v, out)

    def signals(self, x, v) -> dict:
        s = {"tau_spring": self.spring_torque(x)}
        if self.friction is not None:
            s["friction_stuck"] = self.friction.stuck.astype(float)
        return s
