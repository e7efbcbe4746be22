"""Parameter expressions: a spec value is a number, a parameter name or a formula of them.

``"r1/2"``, ``"-l2"``, ``"m1*r1**2/12"`` are allowed; the grammar is Python arithmetic
(``+ - * / **``, parentheses, numbers, parameter names, ``sin cos tan sqrt`` of one argument,
``pi``). A formula is never handed to ``eval``: :func:`parse_expr` checks the syntax tree
against that grammar and the limits below, and :class:`Expr` interprets the checked tree with
floats (defaults, Pinocchio reference) or CasADi symbols (derivation). Every number is a float,
so no formula can build a huge integer (``9**9**9`` overflows at once instead of running for
ever); a formula whose value is not a finite real number at the default parameters (and at
every parameter set) is an error.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

MAX_TEXT = 500  # characters of one formula
MAX_NODES = 200  # syntax-tree nodes of one formula
MAX_DEPTH = 24  # nesting depth of one formula's syntax tree

FUNCTIONS = ("sin", "cos", "tan", "sqrt")
CONSTANTS = {"pi": math.pi}

_BINARY: dict[type, Callable] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type, Callable] = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_SYMBOLS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


@dataclass(frozen=True)
class Expr:
    """A formula over named parameters (SI units, radians), as a checked syntax tree.

    Calling it, ``expr(env)``, evaluates it with ``env`` (parameter name → float or CasADi symbol).

    Parameters
    ----------
    text : str
        The formula as written (stripped).
    names : tuple of str
        The parameters it uses, in order of first use.
    _tree : ast.AST
        The checked syntax tree (not compared, not shown).
    """

    text: str
    names: tuple[str, ...]
    _tree: ast.AST = field(compare=False, repr=False)

    def __call__(self, env: Mapping[str, object]):
        return _eval(self._tree, env)


Value = float | Expr


def _call(fname: str, x):
    if isinstance(x, (int, float)):
        return getattr(math, fname)(x)
    return x**0.5 if fname == "sqrt" else getattr(x, fname)()


def _eval(node: ast.AST, env: Mapping[str, object]):
    if isinstance(node, ast.Expression):
        return _eval(node.body, env)
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return CONSTANTS[node.id] if node.id in CONSTANTS else env[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_eval(node.left, env), _eval(node.right, env))
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, env))
    if isinstance(node, ast.Call):
        return _call(node.func.id, _eval(node.args[0], env))
    raise AssertionError(f"unchecked node {type(node).__name__}")  # parse_expr admits no other node


def _depth(node: ast.AST) -> int:
    children = list(ast.iter_child_nodes(node))
    return 1 + max((_depth(c) for c in children), default=0)


def _check(tree: ast.Expression, known: Mapping[str, float]) -> list[str]:
    """Raise ValueError unless ``tree`` is in the formula grammar; return the parameter names used."""
    nodes = list(ast.walk(tree))
    if len(nodes) > MAX_NODES:
        raise ValueError(f"formula too large ({len(nodes)} terms; at most {MAX_NODES})")
    if _depth(tree) > MAX_DEPTH:
        raise ValueError(f"formula nested too deeply (at most {MAX_DEPTH} levels)")
    called = {id(n.func) for n in nodes if isinstance(n, ast.Call)}
    names = []
    for node in nodes:
        if isinstance(node, (ast.Expression, ast.Load)) or type(node) in _SYMBOLS or type(node) in _UNARY:
            continue
        if isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                raise ValueError(
                    f"the operator '{type(node.op).__name__}' is not allowed in a formula "
                    f"(only {' '.join(_SYMBOLS.values())})"
                )
            continue
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            continue
        if isinstance(node, (ast.Compare, ast.BoolOp, ast.UnaryOp)):  # a UnaryOp here is `not`
            raise ValueError("comparisons and logic are not allowed in a formula")
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{value!r} is not a number; only numbers may appear as constants")
            try:
                if not math.isfinite(float(value)):
                    raise ValueError(f"the constant {value!r} is not finite")
            except OverflowError:
                raise ValueError("a constant in the formula is too large") from None
            continue
        if isinstance(node, ast.Call):
            fname = node.func.id if isinstance(node.func, ast.Name) else None
            if fname not in FUNCTIONS:
                raise ValueError(f"only {', '.join(FUNCTIONS)} may be called")
            if node.keywords or len(node.args) != 1:
                raise ValueError(f"{fname}() takes exactly one argument")
            continue
        if isinstance(node, ast.Name):
            if node.id in FUNCTIONS:
                if id(node) not in called:
                    raise ValueError(f"'{node.id}' is a function: call it, e.g. {node.id}(x)")
            elif node.id not in CONSTANTS:
                if node.id not in known:
                    from modelgen.errors import did_you_mean

                    raise ValueError(f"unknown parameter '{node.id}'{did_you_mean(node.id, known)}")
                names.append(node.id)
            continue
        raise ValueError(
            f"'{type(node).__name__}' is not allowed in a formula "
            f"(numbers, parameters, + - * / **, {', '.join(FUNCTIONS)}, pi)"
        )
    return names


def _finite(value, where: str) -> float:
    if isinstance(value, complex) or not math.isfinite(value):
        raise ValueError(f"the formula is not a finite real number {where} (it gives {value!r})")
    return float(value)


def value_at(tree: ast.AST, env: Mapping[str, float], where: str) -> float:
    """Evaluate a checked formula with floats; ValueError (with ``where``) unless finite and real.

    Parameters
    ----------
    tree : ast.AST
        The checked syntax tree.
    env : Mapping of str to float
        Parameter name → value.
    where : str
        Where the values come from, for the message (e.g. "at the default parameters").

    Returns
    -------
    float
        The finite real value.

    Raises
    ------
    ValueError
        Division by zero, overflow, a math domain error, or a value that is not finite and real.
    """
    try:
        value = _eval(tree, env)
    except ZeroDivisionError:
        raise ValueError(f"division by zero {where}") from None
    except OverflowError:
        raise ValueError(f"the formula overflows {where}") from None
    except ValueError as exc:  # math domain error
        raise ValueError(f"the formula is undefined {where} ({exc})") from None
    return _finite(value, where)


def parse_expr(
    text: str, known: Mapping[str, float], parameter_sets: Sequence[tuple[str, Mapping[str, float]]] = ()
) -> Value:
    """Parse and check ``text``; raise ValueError with a reason when it is not a valid formula.

    Parameters
    ----------
    text : str
        The formula.
    known : Mapping of str to float
        Parameter name → default value.
    parameter_sets : sequence of tuple of (str, Mapping of str to float), optional
        (set name, full parameter values) at which the value must be finite too.

    Returns
    -------
    float or Expr
        A float for a formula without parameters, else an :class:`Expr`.

    Raises
    ------
    ValueError
        The text is not a valid formula, or its value is not finite and real at the defaults or in a set.
    """
    text = text.strip()
    if len(text) > MAX_TEXT:
        raise ValueError(f"formula too long ({len(text)} characters; at most {MAX_TEXT})")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise ValueError("not a number or a formula of parameters") from None
    names = _check(tree, known)
    default = value_at(tree, known, "at the default parameters")
    if not names:
        return default
    for set_name, values in parameter_sets:
        value_at(tree, values, f"in parameter set '{set_name}'")
    return Expr(text, tuple(dict.fromkeys(names)), tree)


def evaluate(value: Value, env: Mapping[str, object]):
    """Evaluate a spec value: floats pass through, formulas use ``env`` (floats or CasADi symbols).

    Parameters
    ----------
    value : float or Expr
        A spec value.
    env : Mapping of str to object
        Parameter name → float or CasADi symbol.

    Returns
    -------
    float or casadi.SX
        The value (a CasADi expression when ``env`` holds symbols).
    """
    return value(env) if isinstance(value, Expr) else value
