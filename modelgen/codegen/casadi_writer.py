"""CasADi emitter: each IR routine becomes a serialized ``casadi.Function`` (a ``<name>.casadi`` file).

The body is interpreted once with CasADi SX symbols, instruction by instruction, exactly as the
printers print it: ``input`` reads entry ``index[1]`` of input ``index[0]`` (a column vector of
the argument's size), ``output`` writes the row-major entry ``index[1]`` of a result shaped like
its :class:`~modelgen.ir.Arg` ((n,) → n×1, (rows, cols) → rows×cols); entries the body never
writes are structural zeros. Inputs and outputs keep the routine's names (an output named like an
input gets ``_out`` appended, CasADi wants distinct names). The function is serialized with
CasADi's own serializer; the text is what ``casadi.Function.save`` writes (an ASCII string,
deterministic for a given CasADi version), so ``casadi.Function.load(path)`` reads the file.

CasADi is imported inside the functions only: :mod:`modelgen.codegen` stays importable without it.
"""

from __future__ import annotations

import re

from modelgen.ir import Routine

SUFFIX = ".casadi"

# IR op -> how to build it from SX operands (the module ``ca`` is passed in, imported lazily)
_UNARY = {
    "assign": lambda ca, a: a,
    "neg": lambda ca, a: -a,
    "exp": lambda ca, a: ca.exp(a),
    "log": lambda ca, a: ca.log(a),
    "sqrt": lambda ca, a: ca.sqrt(a),
    "sq": lambda ca, a: a * a,
    "twice": lambda ca, a: 2 * a,
    "sin": lambda ca, a: ca.sin(a),
    "cos": lambda ca, a: ca.cos(a),
    "tan": lambda ca, a: ca.tan(a),
    "asin": lambda ca, a: ca.asin(a),
    "acos": lambda ca, a: ca.acos(a),
    "atan": lambda ca, a: ca.atan(a),
    "sign": lambda ca, a: ca.sign(a),
    "fabs": lambda ca, a: ca.fabs(a),
    "tanh": lambda ca, a: ca.tanh(a),
    "inv": lambda ca, a: 1 / a,
}
_BINARY = {
    "add": lambda ca, a, b: a + b,
    "sub": lambda ca, a, b: a - b,
    "mul": lambda ca, a, b: a * b,
    "div": lambda ca, a, b: a / b,
    "pow": lambda ca, a, b: ca.power(a, b),
    "atan2": lambda ca, a, b: ca.atan2(a, b),
    "fmin": lambda ca, a, b: ca.fmin(a, b),
    "fmax": lambda ca, a, b: ca.fmax(a, b),
}


def file_name(r: Routine) -> str:
    """The package file that holds the serialized function of ``r``.

    Parameters
    ----------
    r : Routine
        The routine.

    Returns
    -------
    str
        ``<r.name>.casadi``.
    """
    return r.name + SUFFIX


def function_name(kernel: str) -> str:
    """The CasADi name of a kernel's Function: the kernel name, made valid where CasADi refuses it.

    CasADi names start with a letter and have no ``__``, no trailing ``_`` and are not ``null``,
    ``jac`` or ``hess``; a kernel such as ``fk_iris__base_link`` (frame ``iris__base_link``)
    becomes ``fk_iris_base_link``. The file name keeps the kernel name.

    Parameters
    ----------
    kernel : str
        The routine's name.

    Returns
    -------
    str
        A name CasADi accepts.
    """
    name = re.sub(r"_+", "_", kernel).strip("_")
    if not name or not name[0].isalpha() or name in ("null", "jac", "hess"):
        name = f"k_{name}"
    return name


def output_names(r: Routine) -> list[str]:
    """Names of the CasADi function's outputs: the routine's, ``_out`` appended where an input has it.

    Parameters
    ----------
    r : Routine
        The routine.

    Returns
    -------
    list of str
        One name per output, distinct from the input names.
    """
    taken = {a.name for a in r.inputs}
    return [o.name + "_out" if o.name in taken else o.name for o in r.outputs]


def routine_function(r: Routine):
    """The ``casadi.Function`` of ``r``: its body interpreted with SX symbols.

    Parameters
    ----------
    r : Routine
        The routine.

    Returns
    -------
    casadi.Function
        An SX function named :func:`function_name` of ``r.name``, inputs ``r.inputs`` (column vectors of their size),
        outputs ``r.outputs`` (n×1 or rows×cols, unwritten entries structural zeros).

    Raises
    ------
    NotImplementedError
        The body has an op this emitter does not know.
    """
    import casadi as ca

    syms = [ca.SX.sym(a.name, a.size) for a in r.inputs]
    regs: dict[int, object] = {}
    written: list[dict[int, object]] = [{} for _ in r.outputs]
    for ins in r.body:
        if ins.op == "input":
            regs[ins.out] = syms[ins.index[0]][ins.index[1]]
        elif ins.op == "const":
            regs[ins.out] = ca.SX(ins.value)
        elif ins.op == "output":
            written[ins.index[0]][ins.index[1]] = regs[ins.out]
        elif ins.op == "sincos":
            a = regs[ins.args[0]]
            regs[ins.out], regs[ins.out2] = ca.sin(a), ca.cos(a)
        elif ins.op in _UNARY:
            regs[ins.out] = _UNARY[ins.op](ca, regs[ins.args[0]])
        elif ins.op in _BINARY:
            regs[ins.out] = _BINARY[ins.op](ca, regs[ins.args[0]], regs[ins.args[1]])
        else:
            raise NotImplementedError(f"routine {r.name}: no CasADi equivalent of op {ins.op!r}")
    outs = [_result(ca, out.shape, entries) for out, entries in zip(r.outputs, written)]
    return ca.Function(function_name(r.name), syms, outs, [a.name for a in r.inputs], output_names(r))


def _result(ca, shape: tuple[int, ...], entries: dict):
    """An SX matrix of ``shape`` holding ``entries`` (row-major flat index → SX), zeros structural."""
    rows, cols = (shape[0], 1) if len(shape) == 1 else shape
    order = sorted(entries, key=lambda flat: (flat % cols, flat // cols))  # column-major, CasADi's nonzero order
    sparsity = ca.Sparsity.triplet(rows, cols, [f // cols for f in order], [f % cols for f in order])
    return ca.SX(sparsity, ca.vertcat(*[entries[f] for f in order]) if order else ca.SX(0, 1))


def serialize(fn) -> str:
    """The text ``fn.save(path)`` would write: what ``casadi.Function.load(path)`` reads back.

    Parameters
    ----------
    fn : casadi.Function
        The function.

    Returns
    -------
    str
        CasADi's serialization (ASCII).
    """
    import casadi as ca

    stream = ca.StringSerializer()
    stream.pack(fn)
    return stream.encode()


def casadi_files(routines) -> dict[str, str]:
    """``{<name>.casadi: serialized function}`` for ``routines``.

    Parameters
    ----------
    routines : sequence of Routine
        The routines to emit.

    Returns
    -------
    dict of str to str
        File name → text (see :func:`serialize`).
    """
    return {file_name(r): serialize(routine_function(r)) for r in routines}
