"""Exact numbers and SymPy read-backs: the one IR interpreter to SymPy and the one float-to-rational rule.

:func:`routine_to_sympy` interprets an IR routine (:class:`modelgen.ir.Routine`, read through its
fields only) as SymPy matrices; an SX expression is read back by lowering it to a routine first
(:func:`modelgen.ir.lower`). It is an interpreter, not a printer: reports (``modelgen show``, the
manifest's readable base parameters) may simplify what it returns.

:func:`rational` turns a float into an exact fraction when it is "simple" by one of two tests
(a short decimal print, or a fraction of small denominator within a tolerance), else rounds it
to a number of significant digits; :func:`sympy_number` is the same rule giving a SymPy number.

This module imports nothing from modelgen, so every layer may use it (base parameters snap
their coefficients with :func:`rational`).
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

# IR op name -> SymPy function (every arithmetic op of modelgen.ir; "sincos" is handled apart).
OPS = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "neg": lambda a: -a,
    "sq": lambda a: a**2,
    "twice": lambda a: 2 * a,
    "inv": lambda a: 1 / a,
    "pow": lambda a, b: a**b,
    "assign": lambda a: a,
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "atan2": sp.atan2,
    "tanh": sp.tanh,
    "fabs": sp.Abs,
    "sign": sp.sign,
    "fmin": sp.Min,
    "fmax": sp.Max,
}


def rational(
    x: float,
    *,
    short_decimal: int = 0,
    max_den: int | None = None,
    rel: float = 0.0,
    zero: float = 0.0,
    digits: int | None = None,
) -> Fraction | float:
    """Return a float as an exact fraction when it is simple, else as a (rounded) float.

    The tests, in order: ``|x| < zero`` gives 0; a print ``repr(x)`` of at most
    ``short_decimal`` characters without an exponent gives that decimal exactly (0.5 → 1/2,
    9.81 → 981/100); with ``max_den``, the closest fraction p/q with q ≤ ``max_den`` when it is
    within ``rel · max(1, |x|)`` of x (``rel = 0``: only when it equals x).

    Parameters
    ----------
    x : float
        The number.
    short_decimal : int, optional
        Longest decimal print read exactly (0: no decimal test).
    max_den : int or None, optional
        Largest denominator of the fraction test (None: no fraction test).
    rel : float, optional
        Relative tolerance of the fraction test.
    zero : float, optional
        Magnitudes below this are 0 (0.0: no zero test).
    digits : int or None, optional
        Significant digits of the result when no test holds (None: x unchanged).

    Returns
    -------
    Fraction or float
        The exact fraction, or ``x`` rounded to ``digits`` significant digits.
    """
    x = float(x)
    if abs(x) < zero:
        return Fraction(0)
    if math.isfinite(x):
        text = repr(x)
        if short_decimal and len(text) <= short_decimal and "e" not in text:
            return Fraction(text)
        if max_den is not None:
            f = Fraction(x).limit_denominator(max_den)
            if abs(float(f) - x) <= rel * max(1.0, abs(x)):
                return f
    return x if digits is None else float(f"{x:.{digits}g}")


def sympy_number(x: float, **rule):
    """Return :func:`rational` of a float as a SymPy number.

    Parameters
    ----------
    x : float
        The number.
    **rule
        Keyword arguments of :func:`rational` (``short_decimal``, ``max_den``, ``rel``, ``zero``,
        ``digits``).

    Returns
    -------
    sympy.Rational or sympy.Float
        The exact fraction, else a Float of ``digits`` significant digits (default precision
        when ``digits`` is None).
    """
    r = rational(x, **rule)
    if isinstance(r, Fraction):
        return sp.Rational(r.numerator, r.denominator)
    return sp.Float(r) if rule.get("digits") is None else sp.Float(r, rule["digits"])


def routine_to_sympy(r, symbols: list, constant=None) -> tuple[list, list[dict]]:
    """Interpret an IR routine with SymPy.

    Parameters
    ----------
    r : Routine
        An IR routine (:class:`modelgen.ir.Routine`).
    symbols : list of list
        ``symbols[i][k]``: the SymPy expression standing for entry k of input i.
    constant : callable, optional
        Float → SymPy number for the routine's constants (default: :func:`sympy_number` with
        ``short_decimal=10``, short decimals exact, the others floats).

    Returns
    -------
    outputs : list of sympy.Matrix
        One (rows, cols) matrix per output ((n, 1) for a vector), entries the body does not
        write are 0.
    sizes : list of dict
        Per output, {(row, col): number of nodes of the entry's expression tree, CSE undone}.
    """
    if constant is None:
        constant = _short_decimal
    reg: dict[int, object] = {}
    size: dict[int, int] = {}
    outs = [sp.zeros(o.shape[0], o.shape[1] if len(o.shape) == 2 else 1) for o in r.outputs]
    sizes: list[dict] = [{} for _ in r.outputs]
    for ins in r.body:
        if ins.op == "input":
            reg[ins.out], size[ins.out] = symbols[ins.index[0]][ins.index[1]], 1
        elif ins.op == "const":
            reg[ins.out], size[ins.out] = constant(ins.value), 1
        elif ins.op == "output":
            k, flat = ins.index
            cols = outs[k].shape[1]
            outs[k][flat // cols, flat % cols] = reg[ins.out]
            sizes[k][(flat // cols, flat % cols)] = size[ins.out]
        elif ins.op == "sincos":
            a = reg[ins.args[0]]
            reg[ins.out], reg[ins.out2] = sp.sin(a), sp.cos(a)
            size[ins.out] = size[ins.out2] = 1 + size[ins.args[0]]
        else:
            reg[ins.out] = OPS[ins.op](*[reg[a] for a in ins.args])
            size[ins.out] = 1 + sum(size[a] for a in ins.args)
    return outs, sizes


def _short_decimal(value: float):
    """Short decimals as exact rationals (0.5 → 1/2, 9.81 → 981/100), others as floats."""
    return sympy_number(value, short_decimal=10)
