"""What kernel families share while deriving one spec: the tree, symbols, full-coordinate terms
and the coordinate sets. A family adds routines with :meth:`DerivationContext.add`."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from modelgen.algorithms.friction import friction_torque
from modelgen.ir import Api, Arg, Routine, lower
from modelgen.model.coordinates import CoordinateSet
from modelgen.model.symbols import Symbols
from modelgen.model.tree import Tree
from modelgen.spec.types import RobotSpec

UNITS = {"q": "rad or m", "qd": "rad/s or m/s", "qdd": "rad/s² or m/s²"}


@dataclass
class DerivationContext:
    spec: RobotSpec
    tree: Tree
    sym: Symbols
    coordinates: list[CoordinateSet]
    frame_kernels: dict[str, str]  # frame name -> identifier stem used in kernel names
    local: list  # link placements in their parents (SX)
    world: list  # link placements in the base frame (SX)
    full: dict = field(default_factory=dict)  # full-coordinate expressions: M, C, G, tau, h, friction, J:<frame>
    routines: list[Routine] = field(default_factory=list)
    progress: object = None

    @property
    def parg(self) -> Arg:
        return Arg("p", (len(self.spec.parameters),), "parameters, see PARAM_NAMES")

    def coordinate_symbols(self, cs: CoordinateSet) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(x, ẋ, ẍ) of a coordinate set (the model's own q, qd, qdd for the joint set)."""
        if cs.kind == "joint":
            return self.sym.q, self.sym.qd, self.sym.qdd
        if not hasattr(self, "_xsyms"):
            self._xsyms = {}
        if cs.kind not in self._xsyms:
            self._xsyms[cs.kind] = tuple(ca.SX.sym(f"{nm}_{cs.kind}", cs.n) for nm in ("x", "xd", "xdd"))
        return self._xsyms[cs.kind]

    def through(self, cs: CoordinateSet, expr: ca.SX) -> ca.SX:
        """``expr`` (in q, qd, qdd) evaluated at q = T x + c, qd = T ẋ, qdd = T ẍ."""
        if cs.kind == "joint":
            return expr
        x, xd, xdd = self.coordinate_symbols(cs)
        T = ca.DM(cs.T)
        to = [ca.mtimes(T, x) + ca.DM(cs.c), ca.mtimes(T, xd), ca.mtimes(T, xdd)]
        return ca.substitute([expr], [self.sym.q, self.sym.qd, self.sym.qdd], to)[0]

    def term(self, cs: CoordinateSet, key: str) -> ca.SX:
        """``full[key]`` in coordinate set ``cs`` (q = T x + c, cached per set and key):
        Tᵀ X T for the matrices "M" and "C", X T for a Jacobian "J:<frame>", Tᵀ v for the
        generalized forces "G", "tau", "h" (τ at q̈ = 0) and "friction" (plus the set's own motor
        friction on ẋ)."""
        cache = self.__dict__.setdefault("_terms", {})
        if (cs.kind, key) not in cache:
            T = ca.DM(cs.T)
            e = self.through(cs, self.full[key])
            if key in ("M", "C"):
                e = ca.mtimes([T.T, e, T])
            elif key.startswith("J:"):
                e = ca.mtimes(e, T)
            else:
                e = ca.mtimes(T.T, e)
            if key == "friction" and cs.extra_friction:
                e = e + friction_torque(list(cs.extra_friction), self.sym, self.coordinate_symbols(cs)[1])
            cache[(cs.kind, key)] = e
        return cache[(cs.kind, key)]

    def args(self, cs: CoordinateSet, *names: str) -> list[tuple[Arg, ca.SX]]:
        """Routine inputs among q, qd, qdd of ``cs`` (in that naming), then p."""
        syms = dict(zip(("q", "qd", "qdd"), self.coordinate_symbols(cs)))
        return [(Arg(n, (cs.n,), UNITS[n]), syms[n]) for n in names] + [(self.parg, self.sym.p)]

    def add(self, name: str, inputs, expr: ca.SX, shape: tuple[int, ...], doc: str,
            api: str | None = None, frame: str | None = None, api_doc: str | None = None) -> Routine:
        """Lower ``expr`` to a routine named ``name``; ``api`` names its public function.
        ``shape == ()`` is a scalar: the routine has a (1,) output, the public function returns
        shape (...)."""
        if self.progress:
            self.progress(name)
        scalar = shape == ()
        r = lower(name, inputs, [(Arg("out", (1,) if scalar else shape), expr)], doc,
                  Api(api, api_doc or doc, frame, scalar) if api else None)
        self.routines.append(r)
        return r
