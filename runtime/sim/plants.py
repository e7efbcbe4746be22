"""Rigid plants assembled from a generated model: one robot, or several robots of one model.

Every plant is second order: positions x (n,) and velocities v (n,) with

    M(x) v̇ + h(x, v) + Aᵀ f_friction = u_gen + Jᵀ F_contact + τ_ext

and offers the same small interface to the integrators (``integrators.py``):

- ``begin_step(x, v, u)``: decide friction stick/slip (``friction.py``) at the step start;
- ``accel(x, v, u)``: v̇ for RK4 stages; ``implicit_accel(x, v, u, h)``: v̇ of the linearly
  implicit (semi-implicit) Euler step, stiff contact springs treated implicitly;
- ``end_step(x, v)``: friction stops and the contact anchor; returns the new v;
- ``outputs(x, v)``: true signals in the controller's space ('q', 'qd', extras);
- ``signals(x, v)``: internal signals for the log.

All dynamics come from the generated kernels (M, tau, G, fk, jacobian, forward_dynamics_nofriction
in joint, ``_reduced`` or ``_drive`` coordinates): h = tau(x, v, 0) = C v + G. While no friction
element is stuck, v̇ is one call of the generated ``forward_dynamics_nofriction`` (the
simulator's own friction force is added to τ; checked against the M solve once at construction);
a stuck element, a contact treated implicitly or a package without it uses the generated M and
tau with numpy.linalg.solve.

Backend (every plant's ``backend=`` argument, ``backend.py``): 'auto' (default: C kernels when
they load, else NumPy), 'c' or 'numpy'.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag

from .api import Plant
from .backend import _checked_fd, bind_kernels, raw_kernel, select_backend
from .contact import Contact
from .friction import Friction, elements_for


def make_friction(model, space, p, friction, n):
    """Build the friction elements of a plant.

    Parameters
    ----------
    model : module
        A generated package.
    space : str
        'joint', 'reduced' or 'drive'.
    p : numpy.ndarray
        Parameter vector (model.PARAM_NAMES).
    friction : str or Friction or dict or None
        'model' (the generated tables), None/False (off), a Friction, or a dict
        {'maps': (m, n), 'params': (m, 3), 'names', 'smooth'}.
    n : int
        Number of plant coordinates.

    Returns
    -------
    Friction or None
        The elements, None without friction.
    """
    if friction is None or friction is False:
        return None
    if isinstance(friction, Friction):
        return friction
    if isinstance(friction, str):
        if friction != "model":
            raise ValueError(f"friction={friction!r}: expected 'model', None, a Friction or a dict")
        maps, params, names = elements_for(model, space, p)
        return Friction(maps, params, names) if len(names) else None
    if isinstance(friction, dict):
        unknown = set(friction) - {"maps", "params", "names", "smooth"}
        if unknown:
            raise ValueError(f"friction dict: unknown keys {sorted(unknown)}; expected maps, params, names, smooth")
        return Friction(
            friction.get("maps", np.eye(n)), friction["params"], friction.get("names"), smooth=friction.get("smooth")
        )
    raise ValueError(f"friction={friction!r}: expected 'model', None, a Friction or a dict")


def command_limits(model, space, saturate, n):
    """Return the command limits of ``saturate`` (see :class:`RigidPlant`).

    Parameters
    ----------
    model : module
        A generated package.
    space : str
        'joint', 'reduced' or 'drive'.
    saturate : bool or array_like
        True (the package's TAU_MAX of ``space``), False or an (n,) array of limits ≥ 0.
    n : int
        Number of plant coordinates.

    Returns
    -------
    numpy.ndarray or None
        (n,) limits [N·m or N], None when ``saturate`` is False.
    """
    if saturate is None or (isinstance(saturate, (bool, np.bool_)) and not saturate):
        return None
    if isinstance(saturate, (bool, np.bool_)):
        name = "TAU_MAX" + {"joint": "", "reduced": "_REDUCED", "drive": "_DRIVE"}[space]
        limits = getattr(model, name, None)
        if limits is None:
            raise ValueError(f"saturate=True: model {model.NAME} has no {name} (regenerate it with modelgen build)")
    else:
        limits = saturate
    u_max = np.array(limits, dtype=float).reshape(-1)
    if u_max.shape != (n,) or np.any(np.isnan(u_max)) or np.any(u_max < 0):
        raise ValueError(f"saturate: expected True, False or {n} limits >= 0, got {limits!r}")
    return u_max


class RigidPlant(Plant):
    """One rigid robot: M v̇ + C v + G + friction = u + Jᵀ F_contact + tau_ext.

    Parameters
    ----------
    model : module
        A generated package (``from generated import seed000_finger``).
    space : str
        'joint' (all NQ joints, couplings ignored), 'reduced' (independent joints, coupled
        ones follow REDUCTION_MAP) or 'drive' (motor coordinates θ = ACTUATION q_ind; the
        command is then motor torque and τ_joint = ACTUATIONᵀ τ_motor; seed 000).
    p : array_like or None
        Parameter vector (model.PARAM_NAMES), default model.P0.
    friction : str or Friction or dict or None
        'model' (friction_params / motor_friction_params mapped into ``space``), None, or see
        :func:`make_friction`.
    gravity : bool
        False drops G (h = tau(x, v, 0) − G(x)).
    contact : Contact or None
        A :class:`~runtime.sim.contact.Contact` at frame ``frame``.
    frame : str
        Generated frame name of the contact point.
    tau_ext : array_like or None
        (n,) constant generalized load added to the command [N·m].
    q0, qd0 : array_like or None
        Initial state (n,) in ``space`` (default zeros).
    backend : str
        'auto' | 'c' | 'numpy', see :func:`~runtime.sim.backend.select_backend` (``self.backend``
        says which one is used).
    saturate : bool or array_like
        False (default: the command acts as given), True (clip each command entry to ±TAU_MAX
        of ``space``: TAU_MAX, TAU_MAX_REDUCED or TAU_MAX_DRIVE, from the URDF ``<limit
        effort>`` or the spec's ``limits``; inf where none is given) or an (n,) array of limits
        [N·m or N]. Only u is clipped (not tau_ext, friction or contact forces); ``self.u_max``
        holds the limits (None when off). Position and velocity limits are not enforced.
    """

    def __init__(
        self,
        model,
        *,
        space="joint",
        p=None,
        friction="model",
        gravity=True,
        contact: Contact | None = None,
        frame="tip",
        tau_ext=None,
        q0=None,
        qd0=None,
        backend="auto",
        saturate=False,
    ):
        k = bind_kernels(model, space, p, backend)
        self.model, self.space, self.p, self.backend = model, space, k["p"], k["backend"]
        self.n, self.names = k["n"], list(k["names"])
        self._M, self._tau, self._G, self._fk, self._J = k["M"], k["tau"], k["G"], k["fk"], k["jacobian"]
        self.u_max = command_limits(model, space, saturate, self.n)
        self._fd = _checked_fd(k["fd"], self._M, self._tau, self.n, self.p)
        self.gravity, self.frame, self.contact = bool(gravity), frame, contact
        self.friction = make_friction(model, space, self.p, friction, self.n)
        self.tau_ext = np.zeros(self.n) if tau_ext is None else np.asarray(tau_ext, dtype=float).reshape(self.n)
        self._has_ext = bool(np.any(self.tau_ext != 0))
        self.q0 = np.zeros(self.n) if q0 is None else np.asarray(q0, dtype=float).reshape(self.n)
        self.qd0 = np.zeros(self.n) if qd0 is None else np.asarray(qd0, dtype=float).reshape(self.n)
        self.nu = self.n
        self._zero = np.zeros(self.n)
        self.state_names = [f"q[{s}]" for s in self.names] + [f"qd[{s}]" for s in self.names]
        self.reset()

    def reset(self) -> None:
        if self.friction is not None:
            self.friction.reset()
        if self.contact is not None:
            self.contact.reset()
        self._start = None

    def initial_state(self):
        return self.q0.copy(), self.qd0.copy()

    # -- dynamics ---------------------------------------------------------------------------
    def _bias(self, x, v):
        h = self._tau(x, v, self._zero, self.p)
        return h if self.gravity else h - self._G(x, self.p)

    def _contact_force(self, x, v):
        """Generalized contact force Jᵀ F (n,), and F, p, J."""
        X = self._fk(x, self.p, self.frame)
        J = self._J(x, self.p, self.frame)[:3]
        pos = X[:3, 3]
        F = self.contact.force(pos, J @ v)
        return J.T @ F, F, pos, J

    def applied(self, x, v, u):
        """Return the generalized applied force u + tau_ext + Jᵀ F (no friction, no C v + G).

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n,).
        u : numpy.ndarray
            Command (n,) [N·m] (clipped to ±u_max when saturating).

        Returns
        -------
        numpy.ndarray
            (n,) [N·m].
        """
        if self.u_max is not None:
            u = np.clip(u, -self.u_max, self.u_max)
        a = u + self.tau_ext if self._has_ext else np.asarray(u, dtype=float)
        if self.contact is not None:
            a = a + self._contact_force(x, v)[0]
        return a

    def begin_step(self, x, v, u) -> None:
        """Decide friction stick/slip at the step start (held over the step).

        Only when an element may stick are M, C v + G and the applied forces evaluated here (the
        held v̇ is kept for the first stage); otherwise every stage is one forward-dynamics call.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n,) at the step start.
        u : numpy.ndarray
            Held command (n,).
        """
        fr = self.friction
        if fr is not None and fr.start(v):
            rhs = self.applied(x, v, u) - self._bias(x, v)
            self._start = (x, v, fr.begin_step(v, lambda: self._M(x, self.p), rhs))
        else:
            self._start = (x, v, None)

    def _at_start(self, x, v):
        """True when (x, v) are the very arrays begin_step saw (the step-start stage)."""
        s = self._start
        return s is not None and s[0] is x and s[1] is v

    def accel(self, x, v, u):
        if self._at_start(x, v) and self._start[2] is not None:  # v̇ held by begin_step
            return self._start[2]
        fr = self.friction
        if fr is not None and fr.all_held:  # every coordinate stuck: v̇ = 0 exactly
            return np.zeros(self.n)
        a = self.applied(x, v, u)
        if fr is not None:
            a = a - fr.force(v)
            if fr.any_stuck:
                return fr.accel(self._M(x, self.p), a - self._bias(x, v))
        if self._fd is not None:  # generated straight-line M⁻¹(τ − C v − G)
            return self._fd(x, v, a if self.gravity else a + self._G(x, self.p), self.p)
        return np.linalg.solve(self._M(x, self.p), a - self._bias(x, v))

    def implicit_accel(self, x, v, u, h):
        """Return v̇ of one linearly implicit Euler step.

        (M + h D + h² K) v̇ = rhs − friction − h K v, with K, D the contact stiffness and damping
        mapped to coordinates (Jᵀ K J, Jᵀ D J).

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n,) at the step start.
        u : numpy.ndarray
            Held command (n,).
        h : float
            Physics step [s].

        Returns
        -------
        numpy.ndarray
            v̇ (n,).
        """
        if not self._at_start(x, v):
            self.begin_step(x, v, u)
        KD = None
        if self.contact is not None:
            X = self._fk(x, self.p, self.frame)
            J = self._J(x, self.p, self.frame)[:3]
            KD = self.contact.stiffness_matrices(X[:3, 3])
        if KD is None:
            return self.accel(x, v, u)
        M, bias, app = self._M(x, self.p), self._bias(x, v), self.applied(x, v, u)
        K, D = J.T @ KD[0] @ J, J.T @ KD[1] @ J
        r = app - bias - h * (K @ v)
        Mh = M + h * D + h * h * K
        if self.friction is not None:
            return self.friction.accel(Mh, r - self.friction.force(v))
        return np.linalg.solve(Mh, r)

    def end_step(self, x, v):
        self._start = None
        if self.friction is not None:
            v = self.friction.end_step(v, lambda: self._M(x, self.p))
        if self.contact is not None:
            X = self._fk(x, self.p, self.frame)
            J = self._J(x, self.p, self.frame)[:3]
            self.contact.end_step(X[:3, 3], J @ v)
        return v

    # -- what the sensors see ---------------------------------------------------------------
    def outputs(self, x, v) -> dict:
        out = {"q": x, "qd": v}
        if self.contact is not None:
            out["force"] = -self._contact_force(x, v)[1]  # finger on object [N]
        return out

    def signals(self, x, v) -> dict:
        s = {}
        if self.friction is not None:
            s["friction_stuck"] = self.friction.stuck.astype(float)
            s["friction_hold"] = self.friction.hold.copy()
        if self.contact is not None:
            s["contact_force"] = self._contact_force(x, v)[1]
            s["contact_sliding"] = np.array([float(self.contact.sliding)])
        return s


class MultiRigidPlant(Plant):
    """k robots of one model, each with its own parameters and base position (seed 003).

    Positions are stacked robot by robot (x = [q_1, …, q_k], n = k·NQ); the command is (k·NQ,)
    or (k, NQ) joint torques; ``outputs`` gives q, qd as (k, NQ) and, per robot, the world
    position of ``frame`` (base + fk) as 'x' (k, 3). Without friction v̇ is the generated
    forward_dynamics_nofriction of all robots: one batched call with the NumPy kernels, one C
    call per robot with the C backend (the C batch entry costs more per call in ctypes argument
    conversion than k ≤ 8 single-state calls; same C code, same numbers). With friction: one
    batched M and one batched tau call (p broadcast per robot) and the block-diagonal solve.

    Parameters
    ----------
    model : module
        A generated package.
    P : array_like
        (k, NP) parameters, one row per robot.
    bases : array_like or None
        (k, 3) base positions [m] (default zeros).
    q0, qd0 : array_like or None
        (k, NQ) initial state (default zeros).
    friction : str or None
        None or 'model' (each robot's friction_params, exact sticking).
    frame : str
        Generated frame whose world position is output 'x'.
    backend : str
        'auto' | 'c' | 'numpy', see :func:`~runtime.sim.backend.select_backend`.
    """

    SINGLE_CALLS_UP_TO = 8  # C backend: per-robot calls up to this many robots, batched beyond

    def __init__(self, model, P, *, bases=None, q0=None, qd0=None, friction=None, frame="tip", backend="auto"):
        self.model = model
        self.P = np.atleast_2d(np.asarray(P, dtype=float))
        self.k, self.nq = self.P.shape[0], model.NQ
        if self.P.shape[1] != model.NP:
            raise ValueError(f"P: expected shape (k, {model.NP}), got {self.P.shape}")
        self._kern, self.backend = select_backend(model, backend)
        self._Prows = [np.ascontiguousarray(r) for r in self.P]
        fd = getattr(self._kern, "forward_dynamics_nofriction", None)
        self._fd = _checked_fd(fd, self._kern.M, self._kern.tau, self.nq, self._Prows[0]) if fd is not None else None
        self._single = self.backend == "c" and self.k <= self.SINGLE_CALLS_UP_TO
        self._raw_fd = None
        if self._single and self._fd is not None:
            z = np.linspace(0.1, 0.9, self.nq)
            self._raw_fd = raw_kernel(
                self._kern, "forward_dynamics_nofriction", self._fd, (z, -z, 2 * z, self._Prows[0]), (self.nq,)
            )
        self.n = self.nu = self.k * self.nq
        self.bases = np.zeros((self.k, 3)) if bases is None else np.asarray(bases, dtype=float).reshape(self.k, 3)
        shp = (self.k, self.nq)
        self.q0 = np.zeros(shp) if q0 is None else np.asarray(q0, dtype=float).reshape(shp)
        self.qd0 = np.zeros(shp) if qd0 is None else np.asarray(qd0, dtype=float).reshape(shp)
        self.frame = frame
        self.friction = None
        if friction == "model":
            Pf = np.asarray(model.friction_params(self.P)).reshape(self.n, 3)
            if np.any(Pf > 0):
                self.friction = Friction(np.eye(self.n), Pf)
        elif friction is not None:
            raise ValueError(f"friction={friction!r}: expected None or 'model'")
        self._zero = np.zeros(shp)
        self.state_names = [f"q{r}[{j}]" for r in range(self.k) for j in model.JOINT_NAMES]
        self.state_names += [s.replace("q", "qd", 1) for s in self.state_names]
        self.reset()

    def reset(self) -> None:
        if self.friction is not None:
            self.friction.reset()

    def initial_state(self):
        return self.q0.reshape(-1).copy(), self.qd0.reshape(-1).copy()

    def _Mr(self, x, v, u):
        q, qd = x.reshape(self.k, self.nq), v.reshape(self.k, self.nq)
        M = self._kern.M(q, self.P)
        r = np.reshape(u, (self.k, self.nq)) - self._kern.tau(q, qd, self._zero, self.P)
        return M, r

    @staticmethod
    def _block(M):
        """Block-diagonal (k·NQ, k·NQ) mass matrix from the (k, NQ, NQ) batch."""
        return block_diag(*M)

    def begin_step(self, x, v, u) -> None:
        if self.friction is not None:
            M, r = self._Mr(x, v, u)
            self.friction.begin_step(v, self._block(M), r.reshape(-1))

    def _forward(self, x, v, u):
        """v̇ (n,) of all robots without friction: the generated forward_dynamics_nofriction."""
        k, nq, fd = self.k, self.nq, self._fd
        if self._single:
            X = np.ascontiguousarray(x, dtype=float).reshape(k, nq)
            V = np.ascontiguousarray(v, dtype=float).reshape(k, nq)
            U = np.ascontiguousarray(u, dtype=float).reshape(k, nq)
            out = np.empty((k, nq))
            raw = self._raw_fd
            if raw is not None:  # rows of C-contiguous float64 (k, nq) arrays: exact sizes
                for i, pr in enumerate(self._Prows):
                    raw(X[i], V[i], U[i], pr, out[i])
            else:
                for i, pr in enumerate(self._Prows):
                    out[i] = fd(X[i], V[i], U[i], pr)
            return out.reshape(-1)
        return fd(x.reshape(k, nq), v.reshape(k, nq), np.reshape(u, (k, nq)), self.P).reshape(-1)

    def accel(self, x, v, u):
        if self.friction is None and self._fd is not None:
            return self._forward(x, v, u)
        M, r = self._Mr(x, v, u)
        if self.friction is not None:
            r = r.reshape(-1) - self.friction.force(v)
            return self.friction.accel(self._block(M), r)
        return np.linalg.solve(M, r[..., None])[..., 0].reshape(-1)

    def implicit_accel(self, x, v, u, h):
        return self.accel(x, v, u)

    def end_step(self, x, v):
        if self.friction is not None:
            v = self.friction.end_step(v, None)
        return v

    def outputs(self, x, v) -> dict:
        q = x.reshape(self.k, self.nq)
        if self._single:
            fk, fr = self._kern.fk, self.frame
            pos = np.array([fk(q[i], pr, fr)[:3, 3] for i, pr in enumerate(self._Prows)])
        else:
            pos = self._kern.fk(q, self.P, self.frame)[:, :3, 3]
        return {"q": q, "qd": v.reshape(self.k, self.nq), "x": pos + self.bases}

    def signals(self, x, v) -> dict:
        return {}
