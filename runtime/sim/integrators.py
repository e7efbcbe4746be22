"""Fixed-step integrators for the second-order plants (positions x, velocities v).

Both call ``plant.begin_step`` once (friction stick/slip decided and held over the step) and
``plant.end_step`` once (friction stops, contact anchor) around the update:

- ``rk4``: classical Runge–Kutta 4 on (ẋ, v̇) = (v, accel(x, v, u)); 4 evaluations per step.
  Fourth order; the choice for energy-accurate smooth dynamics.
- ``semi_implicit``: linearly implicit Euler, v⁺ = v + h v̇ with
  (M + h D + h² K) v̇ = rhs(x, v) − h K v (K, D the plant's stiff springs and dampers: contact,
  elastic and tendon transmissions), then x⁺ = x + h v⁺ (symplectic in x). One evaluation per
  step, first order, stable for stiff contact (27 kN/m) at steps where explicit methods blow up.

The command u is held constant over the step (zero-order hold).
"""

from __future__ import annotations


def rk4(plant, x, v, u, h):
    """Classical Runge–Kutta 4 step on (ẋ, v̇) = (v, accel(x, v, u)).

    Parameters
    ----------
    plant : Plant
        The plant (:class:`~runtime.sim.api.Plant`).
    x, v : numpy.ndarray
        State (n_x,) at the step start.
    u : numpy.ndarray
        Command (nu,), held over the step.
    h : float
        Step [s].

    Returns
    -------
    tuple of numpy.ndarray
        (x, v) after the step (v after ``plant.end_step``).
    """
    plant.begin_step(x, v, u)
    a1 = plant.accel(x, v, u)
    x2, v2 = x + 0.5 * h * v, v + 0.5 * h * a1
    a2 = plant.accel(x2, v2, u)
    x3, v3 = x + 0.5 * h * v2, v + 0.5 * h * a2
    a3 = plant.accel(x3, v3, u)
    x4, v4 = x + h * v3, v + h * a3
    a4 = plant.accel(x4, v4, u)
    x = x + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return x, plant.end_step(x, v)


def semi_implicit(plant, x, v, u, h):
    """Linearly implicit Euler step: v⁺ = v + h v̇ (implicit in the stiff springs), x⁺ = x + h v⁺.

    Parameters
    ----------
    plant : Plant
        The plant (:class:`~runtime.sim.api.Plant`).
    x, v : numpy.ndarray
        State (n_x,) at the step start.
    u : numpy.ndarray
        Command (nu,), held over the step.
    h : float
        Step [s].

    Returns
    -------
    tuple of numpy.ndarray
        (x, v) after the step (v after ``plant.end_step``).
    """
    plant.begin_step(x, v, u)
    v = v + h * plant.implicit_accel(x, v, u, h)
    x = x + h * v
    return x, plant.end_step(x, v)


INTEGRATORS = {"rk4": rk4, "semi_implicit": semi_implicit}
