"""Joint friction torque τ_f = b q̇ + c sign(q̇) (viscous b [N·m·s/rad], Coulomb c [N·m]).

The static (breakaway) level is not part of this smooth-in-rate law: the simulator uses it for
sticking (runtime/friction.py). The model's friction opposes motion: it appears on the left of
M q̈ + C q̇ + G + τ_f = τ.
"""

from __future__ import annotations

import casadi as ca

from modelgen.model.types import Friction


def friction_torque(frictions: list[Friction], qd: ca.SX) -> ca.SX:
    """Compute τ_f = b q̇ + c sign(q̇) per coordinate.

    Parameters
    ----------
    frictions : list of Friction
        One per coordinate.
    qd : casadi.SX
        (n, 1) rates [rad/s or m/s].

    Returns
    -------
    casadi.SX
        (n, 1) friction torque [N·m or N].
    """
    out = []
    for k, fr in enumerate(frictions):
        b, c = fr.viscous, fr.coulomb
        out.append(b * qd[k] + c * ca.sign(qd[k]))
    return ca.vertcat(*out) if out else ca.SX.zeros(0, 1)


def friction_parameters(frictions: list[Friction]) -> list:
    """List the friction parameters per coordinate.

    Parameters
    ----------
    frictions : list of Friction
        One per coordinate.

    Returns
    -------
    list of tuple
        (viscous, coulomb, static) per coordinate, floats or SX of p.
    """
    return [(f.viscous, f.coulomb, f.static) for f in frictions]
