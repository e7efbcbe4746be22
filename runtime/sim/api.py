"""The plain simulation API that every controller and plant follows.

Time belongs to the simulator. At each control instant t_k = k·T_c the simulator hands the
controller a :class:`Measurement` (what the sensors read, in the controller's coordinate space)
and the reference; the controller returns a command that is held (zero-order hold) until the
next control instant. Convention for delay: the measurement at t_k is taken *before* the command
computed from it is applied; with ``delay_steps = 1`` (a one-sample computation delay) the command
computed at t_k is applied from t_{k+1} on.

A controller is a small object with explicit state:

    class MyController:
        output = "joint_torque"          # or "motor_torque", "position_setpoint", ...
        def reset(self) -> None: ...     # back to the state it had when built
        def update(self, t: float, y: Measurement, ref: Reference) -> np.ndarray: ...

Gains are keyword-only constructor arguments, validated there (non-positive gains raise
ValueError naming the gain and its value). ``update`` never returns NaN for finite inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass
class Measurement:
    """What the controller sees at one control instant (SI units, rad).

    Parameters
    ----------
    q : numpy.ndarray
        (n,) measured positions in the controller's coordinates (joint, reduced or motor space,
        as the plant is configured).
    qd : numpy.ndarray
        (n,) velocity estimates, same coordinates.
    extra : dict
        Named further sensors, e.g. ``tau_sensor`` (joint-torque sensor, N·m), ``force``
        (fingertip force, N, base axes), ``theta`` / ``theta_d`` (motor side of an elastic joint).
    """

    q: np.ndarray
    qd: np.ndarray
    extra: dict = field(default_factory=dict)


@dataclass
class Reference:
    """Desired trajectory sample at time t.

    Parameters
    ----------
    pos : numpy.ndarray
        Desired position (any space the controller documents: joint, motor or task space).
    vel : numpy.ndarray
        Desired velocity, same space.
    acc : numpy.ndarray
        Desired acceleration, same space.
    extra : dict
        Named extras (e.g. 'force', a desired force [N]).
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    extra: dict = field(default_factory=dict)


def _inherit_docs(cls, protocol) -> None:
    """Give the methods ``cls`` defines without a docstring the docstring of the protocol
    method they implement (one description of the interface, kept beside the protocol)."""
    for name, member in vars(cls).items():
        base = vars(protocol).get(name)
        if base is None or name.startswith("_") or getattr(member, "__doc__", None):
            continue
        fn = member.fget if isinstance(member, property) else member
        if callable(fn) and not isinstance(fn, type):
            try:
                fn.__doc__ = (base.fget if isinstance(base, property) else base).__doc__
            except AttributeError:  # a builtin
                pass


class Controller(Protocol):
    """What the :class:`~runtime.sim.simulator.Simulator` calls on a controller.

    Controllers in :mod:`runtime.controllers` subclass it; their ``reset`` and ``update``
    without a docstring of their own get the one below.

    Parameters
    ----------
    *args, **kwargs
        Unused: a protocol is not instantiated (implementations take keyword-only gains).

    Attributes
    ----------
    output : str
        The command's space: ``'joint_torque'`` [N·m], ``'motor_torque'`` [N·m],
        ``'position_setpoint'`` [rad], ...
    """

    output: str

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _inherit_docs(cls, Controller)

    def reset(self) -> None:
        """Return to the state the controller had when it was built."""

    def update(self, t: float, y: Measurement, ref: Reference) -> np.ndarray:
        """Return the command (held until the next control instant).

        Parameters
        ----------
        t : float
            Control instant t_k [s].
        y : Measurement
            What the sensors read at t_k.
        ref : Reference
            Desired trajectory sample at t_k.

        Returns
        -------
        numpy.ndarray
            The command, shape (nu,) of the plant (or one of ``Plant.nu_accepted``).
        """


class Plant(Protocol):
    """What the simulator, the integrators and the sensors use of a plant (second order).

    The state is positions x (n_x,) and velocities v (n_x,) (SI units, rad); the command u
    (``nu``,) is held over each physics step h [s]. Plants in :mod:`runtime.sim` subclass this
    protocol, so they inherit the defaults of the optional members (``nu_accepted``,
    ``default_command``, ``full_command``, ``on_physics_step``) and, for methods without a
    docstring of their own, the docstrings below.

    Parameters
    ----------
    *args, **kwargs
        Unused: a protocol is not instantiated (implementations take their own arguments).

    Attributes
    ----------
    nu : int
        Size of the command the plant applies.
    state_names : list of str
        Names of the 2·n_x entries of [x, v] (logs, divergence messages).
    nu_accepted : tuple of int
        Command sizes a controller may return (default ``(nu,)``); ``full_command`` maps an
        accepted command to the (nu,) applied one.
    """

    nu: int
    state_names: list

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _inherit_docs(cls, Plant)

    @property
    def nu_accepted(self) -> tuple:
        """Command sizes a controller may return (default ``(nu,)``)."""
        return (self.nu,)

    def reset(self) -> None:
        """Forget friction, contact and inner-loop state (called at the start of every run)."""

    def initial_state(self) -> tuple:
        """Return the initial positions and velocities.

        Returns
        -------
        tuple of numpy.ndarray
            (x0, v0), each (n_x,) [rad, m; rad/s, m/s].
        """

    def default_command(self) -> np.ndarray:
        """Return the command applied before the first controller command arrives.

        Returns
        -------
        numpy.ndarray
            (nu,) zeros unless the plant says otherwise (e.g. an inner loop's setpoint).
        """
        return np.zeros(self.nu)

    def full_command(self, cmd: np.ndarray) -> np.ndarray:
        """Map a controller command of a size in ``nu_accepted`` to the applied (nu,) command.

        Parameters
        ----------
        cmd : numpy.ndarray
            The controller's command.

        Returns
        -------
        numpy.ndarray
            The applied command (default: ``cmd`` unchanged).
        """
        return cmd

    def on_physics_step(self, t: float, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> None:
        """Run plant-side discrete logic (e.g. an inner loop) before the step from t [s].

        Parameters
        ----------
        t : float
            Start time of the physics step [s].
        x, v : numpy.ndarray
            State (n_x,) at t.
        u : numpy.ndarray
            Held command (nu,).
        """

    def begin_step(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> None:
        """Decide friction stick/slip at the step start (held over the step).

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,) at the step start.
        u : numpy.ndarray
            Held command (nu,).
        """

    def accel(self, x: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Return the acceleration v̇ (n_x,) at (x, v) under command u (an RK4 stage).

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,).
        u : numpy.ndarray
            Held command (nu,).

        Returns
        -------
        numpy.ndarray
            v̇ (n_x,) [rad/s², m/s²].
        """

    def implicit_accel(self, x: np.ndarray, v: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
        """Return v̇ of one linearly implicit Euler step, (M + h D + h² K) v̇ = rhs − h K v.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,) at the step start.
        u : numpy.ndarray
            Held command (nu,).
        h : float
            Physics step [s].

        Returns
        -------
        numpy.ndarray
            v̇ (n_x,) [rad/s², m/s²].
        """

    def end_step(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Apply friction stops and move the contact anchor after a step.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,) after the step.

        Returns
        -------
        numpy.ndarray
            The velocities (n_x,) after friction stops.
        """

    def outputs(self, x: np.ndarray, v: np.ndarray) -> dict:
        """Return the true signals the sensors read, in the controller's space.

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,).

        Returns
        -------
        dict
            ``'q'``, ``'qd'`` (controller coordinates) and named extras (``'force'`` [N],
            ``'tau_sensor'`` [N·m], ...).
        """

    def signals(self, x: np.ndarray, v: np.ndarray) -> dict:
        """Return internal signals for the log (friction state, contact force, ...).

        Parameters
        ----------
        x, v : numpy.ndarray
            State (n_x,).

        Returns
        -------
        dict
            Name -> numpy.ndarray.
        """


def check_gain(name: str, value, positive: bool = True, shape: tuple | None = None) -> np.ndarray:
    """Validate a gain: finite, > 0 (or ≥ 0 with positive=False), of the given shape.

    Parameters
    ----------
    name : str
        Gain name for the message ("gain K_p=-1.0: must be > 0").
    value : array_like
        Scalar or array.
    positive : bool
        Require > 0 (True) or ≥ 0 (False).
    shape : tuple of int or None
        Expected shape; a scalar is broadcast to it.

    Returns
    -------
    numpy.ndarray
        The gain as a float array.
    """
    arr = np.asarray(value, dtype=float)
    if shape is not None and arr.shape != shape and arr.ndim != 0:
        raise ValueError(f"gain {name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"gain {name}={value!r}: must be finite")
    if positive and not np.all(arr > 0):
        raise ValueError(f"gain {name}={value!r}: must be > 0")
    if not positive and not np.all(arr >= 0):
        raise ValueError(f"gain {name}={value!r}: must be >= 0")
    if shape is not None and arr.ndim == 0:
        arr = np.full(shape, float(arr))
    return arr
