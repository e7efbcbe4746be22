"""Symbols of a model: q, qd, qdd [rad or m, /s, /s²] and the parameter vector p."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca


@dataclass
class Symbols:
    """The SX symbols every expression of a model is written in.

    Parameters
    ----------
    q, qd, qdd : casadi.SX
        (nq, 1) joint positions, rates and accelerations [rad or m, /s, /s²].
    p : casadi.SX
        (np, 1) parameters.
    env : dict
        Parameter name → its SX entry of p.
    """

    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    p: ca.SX
    env: dict


def make_symbols(nq: int, parameters: Sequence[str]) -> Symbols:
    """Create the symbols of a model.

    Parameters
    ----------
    nq : int
        Number of moving joints.
    parameters : sequence of str
        Parameter names, in the order of p.

    Returns
    -------
    Symbols
        Fresh symbols q, qd, qdd (nq each) and p (len(parameters)).
    """
    names = list(parameters)
    p = ca.SX.sym("p", len(names))
    env = {name: p[i] for i, name in enumerate(names)}
    return Symbols(ca.SX.sym("q", nq), ca.SX.sym("qd", nq), ca.SX.sym("qdd", nq), p, env)
