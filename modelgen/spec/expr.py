"""Parameter expressions: a spec value is a number, a parameter name or a formula of them.

``"r1/2"``, ``"-l2"``, ``"m1*r1**2/12"`` are allowed; the grammar is Python arithmetic
(``+ - * / **``, parentheses, numbers, parameter names, ``sin cos sqrt pi``). The same
:class:`Expr` is evaluated with floats (Pinocchio reference) or CasADi symbols (derivation).
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Mapping, Union

_FUNCS = ("sin", "cos", "sqrt", "tan")
_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load, ast.Call,
            ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)


@dataclass(frozen=True)
class Expr:
    """A formula over named parameters (SI units, radians)."""

    text: str
    names: tuple[str, ...]
    _code: object = field(compare=False, repr=False)

    def __call__(self, env: Mapping[str, object]):
        scope = {"__builtins__": {}, "pi": math.pi}
        scope.update({f: _dispatch(f) for f in _FUNCS})
        scope.update(env)
        return eval(self._code, scope)  # noqa: S307 - the AST was whitelisted in parse_expr


Value = Union[float, Expr]


def _dispatch(fname: str):
    def fn(x):
        if isinstance(x, (int, float)):
            return getattr(math, fname)(x)
        return getattr(x, fname)() if fname != "sqrt" else x ** 0.5
    return fn


def parse_expr(text: str, known: Mapping[str, float]) -> Value:
    """Parse ``text``; raise ValueError with a reason when it is not a valid formula."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ValueError("not a number or a formula of parameters") from None
    names = []
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED):
            raise ValueError(f"'{type(node).__name__}' is not allowed in a formula")
        if isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id in _FUNCS) or node.keywords:
                raise ValueError(f"only {', '.join(_FUNCS)} may be called")
        elif isinstance(node, ast.Name) and node.id not in _FUNCS and node.id != "pi":
            if node.id not in known:
                from modelgen.errors import did_you_mean
                raise ValueError(f"unknown parameter '{node.id}'{did_you_mean(node.id, known)}")
            names.append(node.id)
        elif isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)):
            raise ValueError("only numbers may appear as constants")
    code = compile(tree, "<spec>", "eval")
    if not names:
        return float(eval(code, {"__builtins__": {}, "pi": math.pi, **{f: _dispatch(f) for f in _FUNCS}}))
    return Expr(text.strip(), tuple(dict.fromkeys(names)), code)


def evaluate(value: Value, env: Mapping[str, object]):
    """Evaluate a spec value: floats pass through, formulas use ``env``."""
    return value(env) if isinstance(value, Expr) else value
