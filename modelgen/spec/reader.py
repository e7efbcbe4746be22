"""Typed access to parsed spec data that raises :class:`SpecError` with file, line and key path."""

from __future__ import annotations

import math

from modelgen.errors import SpecError, short, did_you_mean
from modelgen.spec import names
from modelgen.spec.expr import Value, parse_expr
from modelgen.spec.yaml_lines import LineMap


class Reader:
    """Reads one spec file; every failure names ``file:line key.path=value``."""

    def __init__(self, file: str, lines: LineMap | None = None):
        self.file = file
        self.lines = lines or LineMap()
        self.params: dict[str, float] = {}
        self.parameter_sets: list[tuple[str, dict[str, float]]] = []  # formulas must be finite at each

    def fail(self, path: str, value, reason: str):
        raise SpecError(self.file, self.lines.line(path), path, value, reason)

    def mapping(self, data, path: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
        if not isinstance(data, dict):
            self.fail(path, data, f"expected a mapping with keys {', '.join(allowed)}")
        for key in data:
            if key not in allowed:
                self.fail(_join(path, key), None, f"unknown key '{short(key)}'{did_you_mean(str(key), allowed)}; "
                          f"allowed: {', '.join(allowed)}")
        for key in required:
            if key not in data:
                self.fail(path, None, f"missing required key '{key}'")
        return data

    def sequence(self, data, path: str) -> list:
        if not isinstance(data, list):
            self.fail(path, data, "expected a list")
        return data

    def name(self, data, path: str) -> str:
        """A joint, link, frame or motor name (see :mod:`modelgen.spec.names`)."""
        return self._checked(data, path, names.name_problem(data))

    def identifier(self, data, path: str) -> str:
        """A parameter-like name: an ASCII identifier, not a keyword or reserved word."""
        return self._checked(data, path, names.parameter_name_problem(data))

    def model_name(self, data, path: str) -> str:
        return self._checked(data, path, names.model_name_problem(data))

    def text(self, data, path: str, limit: int = names.MAX_DESCRIPTION) -> str:
        """Free text (a description): a string, bounded, without control characters but newline and tab."""
        if not isinstance(data, str):
            self.fail(path, data, "expected text (a string)")
        return self._checked(data, path, names.text_problem(data, limit, newlines=True))

    def _checked(self, data, path: str, problem: str | None) -> str:
        if problem is not None:
            self.fail(path, data, problem)
        return data

    def number(self, data, path: str) -> float:
        """A plain finite number (no parameters allowed)."""
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            self.fail(path, data, "expected a finite number")
        try:
            value = float(data)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            self.fail(path, data, "expected a finite number")
        return value

    def value(self, data, path: str) -> Value:
        """A number, a parameter name or a formula of parameters."""
        if isinstance(data, bool):
            self.fail(path, data, "expected a number or a parameter formula")
        if isinstance(data, (int, float)):
            return self.number(data, path)
        if isinstance(data, str):
            try:
                return parse_expr(data, self.params, self.parameter_sets)
            except ValueError as exc:
                self.fail(path, data, str(exc))
        self.fail(path, data, "expected a number or a parameter formula")

    def vector(self, data, path: str, n: int, numeric: bool = False) -> tuple:
        if not isinstance(data, list) or len(data) != n:
            self.fail(path, data, f"expected a list of {n} numbers")
        read = self.number if numeric else self.value
        return tuple(read(x, f"{path}[{i}]") for i, x in enumerate(data))

    def matrix(self, data, path: str, rows: int, cols: int) -> tuple[tuple[float, ...], ...]:
        if not isinstance(data, list) or len(data) != rows:
            self.fail(path, data, f"expected a {rows}x{cols} matrix (list of {rows} rows)")
        return tuple(self.vector(r, f"{path}[{i}]", cols, numeric=True) for i, r in enumerate(data))


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key
