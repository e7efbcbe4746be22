"""Resolve a spec into the model, once: the only module of ``modelgen.model`` that reads spec types.

Every spec :data:`~modelgen.spec.expr.Value` (a literal or a parameter formula) becomes a
:data:`~modelgen.model.types.Scalar` (a float, or an SX expression of the parameter vector p of
the model's :class:`~modelgen.model.symbols.Symbols`); joints, frames, link inertias, friction,
transmissions, limits, couplings and actuation become the model types of
:mod:`modelgen.model.types`, held by a :class:`~modelgen.model.tree.Tree`.
"""

from __future__ import annotations

from modelgen.model import types as m
from modelgen.model.symbols import Symbols, make_symbols
from modelgen.model.tree import Body, Tree
from modelgen.spec import types as s
from modelgen.spec.expr import Value, evaluate


def build_model(spec: s.RobotSpec) -> tuple[Tree, Symbols]:
    """Build the tree and the symbols of a spec.

    Parameters
    ----------
    spec : RobotSpec
        A validated spec (joints in tree order, parents first).

    Returns
    -------
    tree : Tree
        Bodies in parent-first order (index 0 the base), moving joints numbered in that order,
        every value resolved against ``sym``.
    sym : Symbols
        q, qd, qdd (one entry per moving joint) and p (one entry per spec parameter).
    """
    sym = make_symbols(len(spec.moving_joints), list(spec.parameters))
    r = _Resolver(sym)
    bodies = [Body(0, spec.base, -1, None, None, r.inertia(spec.links.get(spec.base)))]
    index = {spec.base: 0}
    names = []
    for joint in spec.joints:
        coordinate = None
        if joint.type != "fixed":
            coordinate = len(names)
            names.append(joint.name)
        b = Body(
            len(bodies),
            joint.child,
            index[joint.parent],
            r.joint(joint),
            coordinate,
            r.inertia(spec.links.get(joint.child)),
        )
        index[joint.child] = b.index
        bodies.append(b)
    frames = {b.name: m.Frame(b.name, b.name, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) for b in bodies}
    frames.update({f.name: m.Frame(f.name, f.parent, r.values(f.xyz), r.values(f.rpy)) for f in spec.frames})
    couplings = tuple(m.Coupling(c.joint, c.master, c.ratio, c.offset) for c in spec.couplings)
    tree = Tree(
        tuple(bodies),
        tuple(names),
        frames,
        r.values(spec.gravity),
        tuple(spec.parameters),
        couplings,
        r.actuation(spec.actuation),
    )
    return tree, sym


class _Resolver:
    """Spec values to model scalars against one set of symbols."""

    def __init__(self, sym: Symbols):
        self.env = sym.env

    def value(self, v: Value) -> m.Scalar:
        out = evaluate(v, self.env)
        return float(out) if isinstance(out, (int, float)) else out

    def values(self, vs) -> tuple:
        return tuple(self.value(v) for v in vs)

    def inertia(self, i: s.Inertial | None) -> m.Inertia | None:
        if i is None:
            return None
        return m.Inertia(self.value(i.mass), self.values(i.com), self.values(i.inertia))

    def friction(self, f: s.Friction) -> m.Friction:
        return m.Friction(self.value(f.viscous), self.value(f.coulomb), self.value(f.static))

    @staticmethod
    def limits(x: s.Limits) -> m.Limits:
        return m.Limits(x.lower, x.upper, x.velocity, x.effort)

    def joint(self, j: s.Joint) -> m.Joint:
        tr = m.Transmission(j.transmission.kind, tuple((k, self.value(v)) for k, v in j.transmission.values))
        return m.Joint(
            j.name,
            j.type,
            self.values(j.xyz),
            self.values(j.rpy),
            tuple(j.axis),
            self.friction(j.friction),
            tr,
            self.value(j.armature),
            self.limits(j.limits),
        )

    def actuation(self, a: s.Actuation | None) -> m.Actuation | None:
        if a is None:
            return None
        return m.Actuation(
            tuple(a.joints),
            tuple(tuple(row) for row in a.matrix),
            tuple(a.motors),
            tuple(self.friction(f) for f in a.motor_friction),
            tuple(self.limits(x) for x in a.motor_limits),
        )
