"""The one intermediate representation: straight-line routines that every printer prints.

A :class:`Routine` is a list of register instructions lowered from a CasADi SX graph after
common-subexpression elimination (the only place CSE happens). Printers see only op names,
registers, constants and the row-major position of each output entry: they know routines,
not robots.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

# CasADi op code -> IR op name and arity. Anything else is rejected at lowering time.
_OPS = {
    ca.OP_ASSIGN: ("assign", 1),
    ca.OP_ADD: ("add", 2),
    ca.OP_SUB: ("sub", 2),
    ca.OP_MUL: ("mul", 2),
    ca.OP_DIV: ("div", 2),
    ca.OP_NEG: ("neg", 1),
    ca.OP_EXP: ("exp", 1),
    ca.OP_LOG: ("log", 1),
    ca.OP_POW: ("pow", 2),
    ca.OP_CONSTPOW: ("pow", 2),
    ca.OP_SQRT: ("sqrt", 1),
    ca.OP_SQ: ("sq", 1),
    ca.OP_TWICE: ("twice", 1),
    ca.OP_SIN: ("sin", 1),
    ca.OP_COS: ("cos", 1),
    ca.OP_TAN: ("tan", 1),
    ca.OP_ASIN: ("asin", 1),
    ca.OP_ACOS: ("acos", 1),
    ca.OP_ATAN: ("atan", 1),
    ca.OP_ATAN2: ("atan2", 2),
    ca.OP_SIGN: ("sign", 1),
    ca.OP_FABS: ("fabs", 1),
    ca.OP_TANH: ("tanh", 1),
    ca.OP_INV: ("inv", 1),
    ca.OP_FMIN: ("fmin", 2),
    ca.OP_FMAX: ("fmax", 2),
}
ARITHMETIC = {name for name, _ in _OPS.values()} - {"assign"}


@dataclass(frozen=True)
class Arg:
    """A routine argument or result: ``shape`` is (n,) or (rows, cols); doc gives the unit.

    Parameters
    ----------
    name : str
        Argument name (a Python and C identifier).
    shape : tuple of int
        (n,) or (rows, cols); matrices are stored row-major.
    doc : str, optional
        Description, giving the unit.
    """

    name: str
    shape: tuple[int, ...]
    doc: str = ""

    @property
    def size(self) -> int:
        out = 1
        for s in self.shape:
            out *= s
        return out


@dataclass(frozen=True)
class Instr:
    """One register instruction.

    ``op`` ∈ {input, output, const, sincos} ∪ arithmetic. input: (arg, flat index) → reg ``out``;
    output: reg ``out`` → (result, flat row-major index); const: ``value`` → reg; sincos (made
    only by :func:`modelgen.ir_passes.hoist_input_trig`): sin of reg ``args[0]`` → ``out`` and its
    cos → ``out2``.

    Parameters
    ----------
    op : str
        Operation name.
    out : int
        Register written (for ``output``: the register read).
    args : tuple of int, optional
        Registers read by an arithmetic op or ``sincos``.
    index : tuple of int, optional
        ``input``: (argument, flat index); ``output``: (result, flat row-major index).
    value : float, optional
        The constant of a ``const``.
    out2 : int, optional
        The cos register of a ``sincos`` (-1 otherwise).
    """

    op: str
    out: int
    args: tuple[int, ...] = ()
    index: tuple[int, int] = (0, 0)
    value: float = 0.0
    out2: int = -1


@dataclass(frozen=True)
class Api:
    """How a routine appears in the generated package.

    Routines that share a public function name and differ by ``frame`` are dispatched by a ``frame=`` keyword.

    Parameters
    ----------
    name : str
        Public function name.
    doc : str
        Its docstring text (shapes and units).
    frame : str or None, optional
        The frame this routine serves, None when the function has no ``frame=`` keyword.
    scalar : bool, optional
        The routine's (1,) output is returned as a scalar (shape (...)).
    """

    name: str
    doc: str
    frame: str | None = None
    scalar: bool = False  # the routine's (1,) output is returned as a scalar (shape (...))


@dataclass(frozen=True)
class Routine:
    """A straight-line routine: inputs, outputs and the register instructions between them.

    Parameters
    ----------
    name : str
        Kernel name (a Python and C identifier).
    inputs : tuple of Arg
        Arguments, in call order.
    outputs : tuple of Arg
        Results, in call order.
    body : tuple of Instr
        The instructions, in execution order; output entries never written are zero.
    n_work : int
        Number of work registers (CasADi's ``sz_w``).
    doc : str, optional
        One-line description.
    api : Api or None, optional
        How the routine appears in the package; None: private kernel.
    """

    name: str
    inputs: tuple[Arg, ...]
    outputs: tuple[Arg, ...]
    body: tuple[Instr, ...]
    n_work: int
    doc: str = ""
    api: Api | None = None

    @property
    def op_count(self) -> int:
        """Arithmetic operations in the body (a sincos counts as its sin and its cos)."""
        return sum(2 if ins.op == "sincos" else 1 for ins in self.body if ins.op in ARITHMETIC or ins.op == "sincos")

    def written(self, k: int) -> set[int]:
        """Row-major flat indices of output ``k`` that the body writes (the rest are zero).

        Parameters
        ----------
        k : int
            Index of the output.

        Returns
        -------
        set of int
            The written flat indices.
        """
        return {ins.index[1] for ins in self.body if ins.op == "output" and ins.index[0] == k}


def lower(
    name: str, inputs: list[tuple[Arg, ca.SX]], outputs: list[tuple[Arg, ca.SX]], doc: str = "", api: Api | None = None
) -> Routine:
    """Lower SX expressions to a :class:`Routine` (CSE, then CasADi's register allocation).

    Parameters
    ----------
    name : str
        Kernel name.
    inputs : list of tuple of (Arg, casadi.SX)
        Each argument and its symbolic input.
    outputs : list of tuple of (Arg, casadi.SX)
        Each result and its expression, of the result's (rows, cols) shape.
    doc : str, optional
        One-line description of the routine.
    api : Api or None, optional
        How the routine appears in the package.

    Returns
    -------
    Routine
        The lowered routine.

    Raises
    ------
    ValueError
        An output expression does not have its argument's shape.
    NotImplementedError
        The graph has a CasADi operation with no IR equivalent.
    """
    exprs = ca.cse([_as_matrix(e, a) for a, e in outputs])
    fn = ca.Function(
        "routine",
        [s for _, s in inputs],
        exprs,  # the IR name is ours: CasADi restricts its own
        {"cse": True} if _has_cse_option() else {},
    )
    body = []
    sparsities = [fn.sparsity_out(k) for k in range(fn.n_out())]
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        ins, outs = fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_INPUT:
            body.append(Instr("input", outs[0], index=(ins[0], ins[1])))
        elif op == ca.OP_OUTPUT:
            result, nz = outs
            row, col = _nz_position(sparsities[result], nz)
            cols = outputs[result][0].shape[1] if len(outputs[result][0].shape) == 2 else 1
            body.append(Instr("output", ins[0], (), (result, row * cols + col)))
        elif op == ca.OP_CONST:
            body.append(Instr("const", outs[0], value=float(fn.instruction_constant(k))))
        elif op in _OPS:
            opname, arity = _OPS[op]
            body.append(Instr(opname, outs[0], tuple(ins[:arity])))
        else:
            raise NotImplementedError(f"routine {name}: CasADi operation {op} has no IR equivalent")
    return Routine(name, tuple(a for a, _ in inputs), tuple(a for a, _ in outputs), tuple(body), fn.sz_w(), doc, api)


def _as_matrix(expr: ca.SX, arg: Arg) -> ca.SX:
    rows = arg.shape[0]
    cols = arg.shape[1] if len(arg.shape) == 2 else 1
    expr = ca.SX(expr)
    if expr.shape != (rows, cols):
        raise ValueError(f"output {arg.name}: expected shape {(rows, cols)}, got {expr.shape}")
    return expr


def _nz_position(sp: ca.Sparsity, nz: int) -> tuple[int, int]:
    rows, cols = sp.get_triplet()
    return rows[nz], cols[nz]


_CSE = None


def _has_cse_option() -> bool:
    global _CSE
    if _CSE is None:
        try:
            x = ca.SX.sym("x")
            ca.Function("f", [x], [x], {"cse": True})
            _CSE = True
        except RuntimeError:
            _CSE = False
    return _CSE


@dataclass(frozen=True)
class CoordinateMap:
    """One coordinate set of a package, as plain numbers.

    ``kind`` is "joint", "reduced" (independent joints, q = ``matrix`` @ q_ind + ``offset``) or
    "drive" (motor positions, θ = ``matrix`` @ q_ind); ``suffix`` ("", "_reduced", "_drive") ends
    the names of its kernels and constants; ``limits`` maps "q_min", "q_max", "qd_max" and
    "tau_max" to one value per coordinate (rad or m, rad/s or m/s, N·m or N; ±inf: none given).

    Parameters
    ----------
    kind : str
        "joint", "reduced" or "drive".
    suffix : str
        "", "_reduced" or "_drive".
    names : tuple of str
        Coordinate names.
    limits : dict
        Limit name → one value per coordinate.
    matrix : tuple of tuple of float or None, optional
        The map from q_ind (reduced, drive), None for "joint".
    offset : tuple of float or None, optional
        The offset of the "reduced" map, else None.
    """

    kind: str
    suffix: str
    names: tuple[str, ...]
    limits: dict
    matrix: tuple[tuple[float, ...], ...] | None = None
    offset: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Package:
    """What the code writers need to write one model package: plain data, no SX, no spec.

    The derivation hands this over (:func:`modelgen.derive.describe.describe`); every writer
    reads only this. ``routines`` are in build order; ``frames`` are sorted and ``default_frame``
    is the frame a ``frame=`` keyword defaults to; ``constants`` are further module constants
    (name → a value with an exact ``repr``); ``manifest`` holds the JSON-able model facts of
    ``manifest.json`` (coordinates, limits, base parameters, tool versions).

    Parameters
    ----------
    name : str
        Model (and package) name.
    description : str
        The spec's description.
    source : str
        The spec path as shown to the user.
    spec_sha256 : str
        The spec's sha256.
    joint_names : tuple of str
        Joint coordinate names, in q order.
    param_names : tuple of str
        Parameter names, in p order.
    p0 : tuple of float
        Default parameter vector.
    parameter_sets : dict
        Set name → its parameter values, in p order.
    frames : tuple of str
        Frame names, sorted.
    default_frame : str or None
        The frame a ``frame=`` keyword defaults to.
    gravity : tuple of float
        Default gravity vector (m/s²).
    coordinates : tuple of CoordinateMap
        The coordinate sets of the model.
    constants : dict
        Further module constants.
    routines : tuple of Routine
        The kernels, in build order.
    manifest : dict
        JSON-able model facts.
    """

    name: str
    description: str
    source: str
    spec_sha256: str
    joint_names: tuple[str, ...]
    param_names: tuple[str, ...]
    p0: tuple[float, ...]
    parameter_sets: dict
    frames: tuple[str, ...]
    default_frame: str | None
    gravity: tuple[float, ...]
    coordinates: tuple[CoordinateMap, ...]
    constants: dict
    routines: tuple[Routine, ...]
    manifest: dict

    @property
    def nq(self) -> int:
        """Number of joint coordinates."""
        return len(self.joint_names)
