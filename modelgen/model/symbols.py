"""Symbols of a model: q, qd, qdd [rad or m, /s, /s²] and the parameter vector p."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from modelgen.model.tree import Tree
from modelgen.spec.expr import Value, evaluate


@dataclass
class Symbols:
    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    p: ca.SX
    env: dict  # parameter name -> SX element of p

    def value(self, v: Value):
        """A spec value as a float (literal) or an SX expression of p."""
        out = evaluate(v, self.env)
        return float(out) if isinstance(out, (int, float)) else out


def make_symbols(tree: Tree) -> Symbols:
    n = tree.nq
    names = list(tree.spec.parameters)
    p = ca.SX.sym("p", len(names))
    env = {name: p[i] for i, name in enumerate(names)}
    return Symbols(ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n), p, env)
