"""Joint friction torque τ_f = b q̇ + c sign(q̇) (viscous b [N·m·s/rad], Coulomb c [N·m]).

The static (breakaway) level is not part of this smooth-in-rate law: the simulator uses it for
sticking (runtime/friction.py). The model's friction opposes motion: it appears on the left of
M q̈ + C q̇ + G + τ_f = τ.
"""

from __future__ import annotations

import casadi as ca

from modelgen.model.symbols import Symbols
from modelgen.spec.types import Friction


def friction_torque(frictions: list[Friction], sym: Symbols, qd: ca.SX) -> ca.SX:
    out = []
    for k, fr in enumerate(frictions):
        b, c = sym.value(fr.viscous), sym.value(fr.coulomb)
        out.append(b * qd[k] + c * ca.sign(qd[k]))
    return ca.vertcat(*out) if out else ca.SX.zeros(0, 1)


def friction_parameters(frictions: list[Friction], sym: Symbols) -> list:
    """[(viscous, coulomb, static)] per coordinate, as floats or SX of p."""
    return [(sym.value(f.viscous), sym.value(f.coulomb), sym.value(f.static)) for f in frictions]
