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
    """What kernel families share while deriving one spec.

    Parameters
    ----------
    spec : RobotSpec
        The spec (parameter defaults, kinematic parameters, source for errors).
    tree : Tree
        Its resolved tree.
    sym : Symbols
        The model's symbols.
    coordinates : list of CoordinateSet
        The coordinate sets.
    frame_kernels : dict of str to str
        Frame name → identifier stem used in kernel names.
    local : list
        Link placements (R, p) in their parents (SX).
    world : list
        Link placements in the base frame (SX).
    full : dict
        Full-coordinate expressions: "M", "C", "G", "tau", "h", "friction", "J:<frame>".
    routines : list of Routine
        The routines added so far.
    progress : callable or None
        Told of each kernel name.
    """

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
        """The parameter argument p of every routine, (np,)."""
        return Arg("p", (len(self.spec.parameters),), "parameters, see PARAM_NAMES")

    def coordinate_symbols(self, cs: CoordinateSet) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Return the symbols of a coordinate set.

        Parameters
        ----------
        cs : CoordinateSet
            A coordinate set.

        Returns
        -------
        tuple of casadi.SX
            (x, ẋ, ẍ), (n, 1) each: the model's own q, qd, qdd for the joint set.
        """
        if cs.kind == "joint":
            return self.sym.q, self.sym.qd, self.sym.qdd
        if not hasattr(self, "_xsyms"):
            self._xsyms = {}
        if cs.kind not in self._xsyms:
            self._xsyms[cs.kind] = tuple(ca.SX.sym(f"{nm}_{cs.kind}", cs.n) for nm in ("x", "xd", "xdd"))
        return self._xsyms[cs.kind]

    def through(self, cs: CoordinateSet, expr: ca.SX) -> ca.SX:
        """Substitute q = T x + c, qd = T ẋ, qdd = T ẍ into an expression.

        Parameters
        ----------
        cs : CoordinateSet
            A coordinate set.
        expr : casadi.SX
            An expression in q, qd, qdd.

        Returns
        -------
        casadi.SX
            The expression in the set's symbols.
        """
        if cs.kind == "joint":
            return expr
        x, xd, xdd = self.coordinate_symbols(cs)
        T = ca.DM(cs.T)
        to = [ca.mtimes(T, x) + ca.DM(cs.c), ca.mtimes(T, xd), ca.mtimes(T, xdd)]
        return ca.substitute([expr], [self.sym.q, self.sym.qd, self.sym.qdd], to)[0]

    def term(self, cs: CoordinateSet, key: str) -> ca.SX:
        """Return ``full[key]`` in a coordinate set (q = T x + c, cached per set and key).

        Tᵀ X T for the matrices "M" and "C", X T for a Jacobian "J:<frame>", Tᵀ v for the
        generalized forces "G", "tau", "h" (τ at q̈ = 0) and "friction" (plus the set's own motor
        friction on ẋ).

        Parameters
        ----------
        cs : CoordinateSet
            A coordinate set.
        key : str
            A key of ``full``.

        Returns
        -------
        casadi.SX
            The term in the set's coordinates.
        """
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
                e = e + friction_torque(list(cs.extra_friction), self.coordinate_symbols(cs)[1])
            cache[(cs.kind, key)] = e
        return cache[(cs.kind, key)]

    def args(self, cs: CoordinateSet, *names: str) -> list[tuple[Arg, ca.SX]]:
        """Build routine inputs among q, qd, qdd of a coordinate set, then p.

        Parameters
        ----------
        cs : CoordinateSet
            A coordinate set.
        *names : str
            Among "q", "qd", "qdd", in argument order.

        Returns
        -------
        list of tuple
            (Arg, SX symbol) per input.
        """
        syms = dict(zip(("q", "qd", "qdd"), self.coordinate_symbols(cs)))
        return [(Arg(n, (cs.n,), UNITS[n]), syms[n]) for n in names] + [(self.parg, self.sym.p)]

    def add(
        self,
        name: str,
        inputs,
        expr: ca.SX,
        shape: tuple[int, ...],
        doc: str,
        api: str | None = None,
        frame: str | None = None,
        api_doc: str | None = None,
    ) -> Routine:
        """Lower an expression to a routine and add it.

        Parameters
        ----------
        name : str
            Routine (kernel) name.
        inputs : list of tuple
            (Arg, SX symbol) per input.
        expr : casadi.SX
            The output expression.
        shape : tuple of int
            Output shape; () is a scalar (a (1,) output, the public function returns shape (...)).
        doc : str
            One-line description.
        api : str or None, optional
            Name of its public function (None: internal).
        frame : str or None, optional
            The frame it belongs to (dispatched by ``frame=``).
        api_doc : str or None, optional
            Docstring of the public function (default ``doc``).

        Returns
        -------
        Routine
            The added routine.
        """
        if self.progress:
            self.progress(name)
        scalar = shape == ()
        r = lower(
            name,
            inputs,
            [(Arg("out", (1,) if scalar else shape), expr)],
            doc,
            Api(api, api_doc or doc, frame, scalar) if api else None,
        )
        self.routines.append(r)
        return r
