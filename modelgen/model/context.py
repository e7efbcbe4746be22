"""What kernel families share while deriving one spec: the tree, symbols, full-coordinate terms
and the coordinate sets. A family adds routines with :meth:`DerivationContext.add`."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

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
    full: dict = field(default_factory=dict)  # full-coordinate expressions: M, C, G, tau, friction, ...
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
