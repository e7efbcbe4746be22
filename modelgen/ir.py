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
    ca.OP_ASSIGN: ("assign", 1), ca.OP_ADD: ("add", 2), ca.OP_SUB: ("sub", 2), ca.OP_MUL: ("mul", 2),
    ca.OP_DIV: ("div", 2), ca.OP_NEG: ("neg", 1), ca.OP_EXP: ("exp", 1), ca.OP_LOG: ("log", 1),
    ca.OP_POW: ("pow", 2), ca.OP_CONSTPOW: ("pow", 2), ca.OP_SQRT: ("sqrt", 1), ca.OP_SQ: ("sq", 1),
    ca.OP_TWICE: ("twice", 1), ca.OP_SIN: ("sin", 1), ca.OP_COS: ("cos", 1), ca.OP_TAN: ("tan", 1),
    ca.OP_ASIN: ("asin", 1), ca.OP_ACOS: ("acos", 1), ca.OP_ATAN: ("atan", 1), ca.OP_ATAN2: ("atan2", 2),
    ca.OP_SIGN: ("sign", 1), ca.OP_FABS: ("fabs", 1), ca.OP_TANH: ("tanh", 1), ca.OP_INV: ("inv", 1),
    ca.OP_FMIN: ("fmin", 2), ca.OP_FMAX: ("fmax", 2),
}
ARITHMETIC = {name for name, _ in _OPS.values()} - {"assign"}


@dataclass(frozen=True)
class Arg:
    """A routine argument or result: ``shape`` is (n,) or (rows, cols); doc gives the unit."""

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
    """``op`` ∈ {input, output, const} ∪ arithmetic. input: (arg, flat index) → reg;
    output: reg → (result, flat row-major index); const: value → reg."""

    op: str
    out: int
    args: tuple[int, ...] = ()
    index: tuple[int, int] = (0, 0)
    value: float = 0.0


@dataclass(frozen=True)
class Api:
    """How a routine appears in the generated package: public function ``name`` (routines that
    share a name and differ by ``frame`` are dispatched by a ``frame=`` keyword), its docstring
    (shapes and units), and the default frame."""

    name: str
    doc: str
    frame: str | None = None
    scalar: bool = False  # the routine's (1,) output is returned as a scalar (shape (...))


@dataclass(frozen=True)
class Routine:
    name: str
    inputs: tuple[Arg, ...]
    outputs: tuple[Arg, ...]
    body: tuple[Instr, ...]
    n_work: int
    doc: str = ""
    api: Api | None = None

    @property
    def op_count(self) -> int:
        return sum(1 for ins in self.body if ins.op in ARITHMETIC)

    def written(self, k: int) -> set[int]:
        """Row-major flat indices of output ``k`` that the body writes (the rest are zero)."""
        return {ins.index[1] for ins in self.body if ins.op == "output" and ins.index[0] == k}


def lower(name: str, inputs: list[tuple[Arg, ca.SX]], outputs: list[tuple[Arg, ca.SX]], doc: str = "",
          api: Api | None = None) -> Routine:
    """Lower SX expressions to a :class:`Routine` (CSE, then CasADi's register allocation)."""
    exprs = ca.cse([_as_matrix(e, a) for a, e in outputs])
    fn = ca.Function("routine", [s for _, s in inputs], exprs,  # the IR name is ours: CasADi restricts its own
                     {"cse": True} if _has_cse_option() else {})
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
