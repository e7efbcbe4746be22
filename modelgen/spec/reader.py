"""Typed access to parsed spec data that raises :class:`SpecError` with file, line and key path."""

from __future__ import annotations

import math

from modelgen.errors import SpecError, did_you_mean, short
from modelgen.spec import names
from modelgen.spec.expr import Value, parse_expr
from modelgen.spec.yaml_lines import LineMap


class Reader:
    """Reads one spec file; every failure names ``file:line key.path=value``.

    Parameters
    ----------
    file : str
        The spec file as shown to the user.
    lines : LineMap or None, optional
        Key path → line of the file (None: lines unknown).
    """

    def __init__(self, file: str, lines: LineMap | None = None):
        self.file = file
        self.lines = lines or LineMap()
        self.params: dict[str, float] = {}
        self.parameter_sets: list[tuple[str, dict[str, float]]] = []  # formulas must be finite at each

    def fail(self, path: str, value, reason: str):
        """Raise the SpecError ``file:line path=value: reason``.

        Parameters
        ----------
        path : str
            Key path of the offending entry (its line is looked up).
        value : object
            The offending value, or None.
        reason : str
            What is wrong and what was expected.

        Raises
        ------
        SpecError
            Always.
        """
        raise SpecError(self.file, self.lines.line(path), path, value, reason)

    def mapping(self, data, path: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
        """``data`` checked to be a mapping with only ``allowed`` keys and every ``required`` one.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.
        allowed : tuple of str
            The keys it may have.
        required : tuple of str, optional
            The keys it must have.

        Returns
        -------
        dict
            ``data``.

        Raises
        ------
        SpecError
            Not a mapping, an unknown key (with a did-you-mean hint) or a missing key.
        """
        if not isinstance(data, dict):
            self.fail(path, data, f"expected a mapping with keys {', '.join(allowed)}")
        for key in data:
            if key not in allowed:
                self.fail(
                    _join(path, key),
                    None,
                    f"unknown key '{short(key)}'{did_you_mean(str(key), allowed)}; allowed: {', '.join(allowed)}",
                )
        for key in required:
            if key not in data:
                self.fail(path, None, f"missing required key '{key}'")
        return data

    def sequence(self, data, path: str) -> list:
        """``data`` checked to be a list.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        list
            ``data``.

        Raises
        ------
        SpecError
            ``data`` is not a list.
        """
        if not isinstance(data, list):
            self.fail(path, data, "expected a list")
        return data

    def name(self, data, path: str) -> str:
        """A joint, link, frame or motor name (see :mod:`modelgen.spec.names`).

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        str
            The name.

        Raises
        ------
        SpecError
            ``data`` is not valid here.
        """
        return self._checked(data, path, names.name_problem(data))

    def identifier(self, data, path: str) -> str:
        """A parameter-like name: an ASCII identifier, not a keyword or reserved word.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        str
            The name.

        Raises
        ------
        SpecError
            ``data`` is not valid here.
        """
        return self._checked(data, path, names.parameter_name_problem(data))

    def model_name(self, data, path: str) -> str:
        """A model name: an ASCII identifier usable as a Python package and a C prefix.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        str
            The name.

        Raises
        ------
        SpecError
            ``data`` is not valid here.
        """
        return self._checked(data, path, names.model_name_problem(data))

    def text(self, data, path: str, limit: int = names.MAX_DESCRIPTION) -> str:
        """Free text (a description): a string, bounded, without control characters but newline and tab.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.
        limit : int, optional
            Maximum length in characters.

        Returns
        -------
        str
            The text.

        Raises
        ------
        SpecError
            ``data`` is not valid here.
        """
        if not isinstance(data, str):
            self.fail(path, data, "expected text (a string)")
        return self._checked(data, path, names.text_problem(data, limit, newlines=True))

    def _checked(self, data, path: str, problem: str | None) -> str:
        if problem is not None:
            self.fail(path, data, problem)
        return data

    def number(self, data, path: str) -> float:
        """A plain finite number (no parameters allowed).

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        float
            The number.

        Raises
        ------
        SpecError
            ``data`` is not valid here.
        """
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
        """A number, a parameter name or a formula of parameters.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.

        Returns
        -------
        float or Expr
            A float, or an :class:`~modelgen.spec.expr.Expr` over the parameters read so far.

        Raises
        ------
        SpecError
            Not a number or a valid formula (finite at the defaults and in every parameter set).
        """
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
        """A list of ``n`` values (see :meth:`value`), or of plain numbers with ``numeric``.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.
        n : int
            Required length.
        numeric : bool, optional
            Allow plain numbers only (see :meth:`number`).

        Returns
        -------
        tuple
            The ``n`` values (floats or formulas).

        Raises
        ------
        SpecError
            Not a list of ``n`` valid entries.
        """
        if not isinstance(data, list) or len(data) != n:
            self.fail(path, data, f"expected a list of {n} numbers")
        read = self.number if numeric else self.value
        return tuple(read(x, f"{path}[{i}]") for i, x in enumerate(data))

    def matrix(self, data, path: str, rows: int, cols: int) -> tuple[tuple[float, ...], ...]:
        """A ``rows`` × ``cols`` matrix of plain numbers, given as a list of rows.

        Parameters
        ----------
        data : object
            The parsed value.
        path : str
            Its key path, e.g. ``joints[1].name``.
        rows : int
            Number of rows.
        cols : int
            Number of columns.

        Returns
        -------
        tuple of tuple of float
            The rows.

        Raises
        ------
        SpecError
            Not a list of ``rows`` lists of ``cols`` finite numbers.
        """
        if not isinstance(data, list) or len(data) != rows:
            self.fail(path, data, f"expected a {rows}x{cols} matrix (list of {rows} rows)")
        return tuple(self.vector(r, f"{path}[{i}]", cols, numeric=True) for i, r in enumerate(data))


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key
