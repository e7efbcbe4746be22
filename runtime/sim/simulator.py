"""The simulation loop: physics steps, a slower control period, sensors, delay, logs.

Timing (see api.py): physics step h, control period T = m·h (m an integer ≥ 1). At each control
instant t_k = k·T the sensors read the plant state x(t_k) and the controller returns a command;
with ``delay_steps = d`` the command computed at t_k acts (zero-order hold) over
[t_{k+d}, t_{k+d+1}); before the first command arrives the plant gets ``u0`` (zeros).
d = 0: no computation delay; d = 1: the usual one-sample delay of a real controller.

After every physics step the state is checked; a non-finite or exploding value
(|·| > ``limit``) stops the run with SimulationDiverged naming the time and the state.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .api import Measurement, Reference
from .integrators import INTEGRATORS
from .log import Log
from .sensors import Sensors


class SimulationDiverged(RuntimeError):
    pass


def zero_reference(shape):
    z = np.zeros(shape)
    return lambda t: Reference(z, z, z)


class Simulator:
    """Run ``controller`` (or none: command u0) on ``plant``.

    Parameters
    ----------
    plant : a plant from plants.py / transmissions.py.
    controller : object with reset() and update(t, y, ref) (api.Controller), or None.
    reference : callable t -> api.Reference (default zeros of the measurement shape).
    dt : physics step h [s]. control_period : T [s], a multiple of dt (default dt).
    integrator : 'rk4' or 'semi_implicit'. delay_steps : d ≥ 0 control periods.
    sensors : a sensors.Sensors (default ideal). seed : int for the sensor noise generator.
    limit : divergence bound on |state|. log_signals : record the plant's internal signals.
    """

    def __init__(self, plant, controller=None, *, reference=None, dt=1e-3, control_period=None,
                 integrator="rk4", delay_steps=0, sensors=None, seed=0, limit=1e6, u0=None,
                 log_signals=True):
        if not dt > 0:
            raise ValueError(f"dt={dt!r}: must be > 0 s")
        T = dt if control_period is None else control_period
        m = int(round(T / dt))
        if m < 1 or abs(m * dt - T) > 1e-9 * T:
            raise ValueError(f"control_period={T!r}: expected a positive multiple of dt={dt!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator={integrator!r}: expected one of {sorted(INTEGRATORS)}")
        if int(delay_steps) != delay_steps or delay_steps < 0:
            raise ValueError(f"delay_steps={delay_steps!r}: expected an integer >= 0")
        self.plant, self.controller = plant, controller
        self.dt, self.T, self.substeps = float(dt), m * float(dt), m
        self.step = INTEGRATORS[integrator]
        self.integrator, self.delay = integrator, int(delay_steps)
        self.sensors = sensors or Sensors()
        self.seed, self.limit, self.log_signals = seed, float(limit), log_signals
        if u0 is None:
            u0 = plant.default_command() if hasattr(plant, "default_command") else np.zeros(plant.nu)
        self.u0 = np.asarray(u0, dtype=float).reshape(-1)
        self.reference = reference

    def run(self, duration: float, x0=None, v0=None) -> Log:
        """Simulate [0, duration]; returns the finished Log (one row per control instant)."""
        plant = self.plant
        plant.reset()
        x, v = plant.initial_state()
        if x0 is not None:
            x = np.array(x0, dtype=float).reshape(x.shape)
        if v0 is not None:
            v = np.array(v0, dtype=float).reshape(v.shape)
        rng = np.random.default_rng(self.seed)
        self.sensors.reset(rng)
        if self.controller is not None:
            self.controller.reset()
        ref_fn = self.reference
        queue = deque([self.u0.copy()] * self.delay)
        log = Log({"dt": self.dt, "control_period": self.T, "integrator": self.integrator,
                   "delay_steps": self.delay, "seed": self.seed, "state_names": list(plant.state_names)})
        n_ctrl = int(round(duration / self.T))
        u = self.u0
        tick = getattr(plant, "on_physics_step", None)
        accepted = getattr(plant, "nu_accepted", (plant.nu,))
        full_command = getattr(plant, "full_command", None)
        step, dt, limit2 = self.step, self.dt, self.limit * self.limit
        for k in range(n_ctrl + 1):
            t = k * self.T
            out = plant.outputs(x, v)
            q, qd, extra = self.sensors.measure(out, self.T)
            if self.controller is not None:
                if ref_fn is None:
                    ref_fn = zero_reference(np.shape(q))
                cmd = np.asarray(self.controller.update(t, Measurement(q, qd, extra), ref_fn(t)), dtype=float)
                if cmd.size not in accepted:
                    raise ValueError(f"controller command: expected {plant.nu} values, got shape {cmd.shape}")
                if full_command is not None:
                    cmd = full_command(cmd)
                if not np.isfinite(cmd).all():
                    raise SimulationDiverged(f"controller returned a non-finite command at t={t:.6g} s: {cmd}")
            else:
                cmd = self.u0
            queue.append(cmd.reshape(-1))
            u = queue.popleft()
            sig = {f"y.{name}": val for name, val in extra.items()}
            if self.log_signals:
                sig.update(plant.signals(x, v))
            log.append(t=t, x=x, v=v, y_q=q, y_qd=qd, u=u, cmd=cmd.reshape(-1), signals=sig)
            if k == n_ctrl:
                break
            for s in range(self.substeps):
                if tick is not None:
                    tick(t + s * dt, x, v, u)
                x, v = step(plant, x, v, u, dt)
                # Σ state² < limit² implies every |state| < limit (one cheap test per step);
                # otherwise the exact test (NaN fails both)
                if not (float(np.vdot(x, x)) + float(np.vdot(v, v)) < limit2) and not (
                        np.abs(x).max() < self.limit and np.abs(v).max() < self.limit):
                    self._diverged(t + (s + 1) * dt, x, v)
        return log.finish()

    def _diverged(self, t, x, v):
        state = np.concatenate([np.ravel(x), np.ravel(v)])
        bad = ~np.isfinite(state) | (np.abs(np.nan_to_num(state, nan=np.inf)) >= self.limit)
        i = int(np.argmax(bad))
        names = self.plant.state_names
        raise SimulationDiverged(
            f"simulation diverged at t={t:.6g} s: {names[i] if i < len(names) else f'state[{i}]'}"
            f"={float(state[i])!r} (limit {self.limit:g}); state={np.array2string(state, precision=4)}")
