"""The printers' shared shape: a :class:`Printer` maps IR routines to source files, nothing more.

Every printer has one entry point, :meth:`Printer.files` (routines and a :class:`Header` in,
``{file name: text}`` out), and one way to spell a float (:meth:`Printer.literal`: the shortest
repr that parses back to the same double, a negative value in parentheses, NaN and ±inf in the
target language's spelling). Printers never simplify and hold no dynamics; rearranging a body is
an IR pass (:mod:`modelgen.ir_passes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from modelgen.ir import Routine


@dataclass(frozen=True)
class Header:
    """What every generated file states about itself.

    Parameters
    ----------
    name : str
        Model name (the C printer's symbol prefix).
    title : str
        One-line title of the file.
    version : str
        modelgen version that wrote it.
    source : str
        The spec path as shown to the user.
    sha256 : str
        The spec's sha256.
    defines : dict
        Named sizes and defaults (C: ``#define NAME_KEY value``), e.g. ``{"nq": 4, "p0": [...]}``.
    """

    name: str
    title: str
    version: str
    source: str
    sha256: str
    defines: dict = field(default_factory=dict)


class Printer:
    """Base of the printers: literal spelling shared, :meth:`files` per language."""

    name = ""
    NAN = "nan"
    INF = "inf"

    def literal(self, value: float) -> str:
        """A literal that parses back to exactly ``value``.

        Parameters
        ----------
        value : float
            Any double.

        Returns
        -------
        str
            Shortest round-trip repr, a negative value in parentheses, NaN and ±inf spelled
            with :attr:`NAN` and :attr:`INF`.
        """
        value = float(value)
        if math.isnan(value):
            return self.NAN
        if math.isinf(value):
            return self.INF if value > 0 else f"(-{self.INF})"
        text = repr(value)
        return f"({text})" if text.startswith("-") else text

    def files(self, routines: list[Routine], header: Header) -> dict[str, str]:
        """Source files for ``routines``.

        Parameters
        ----------
        routines : list of Routine
            The routines to print, in order.
        header : Header
            Provenance and sizes stated in the files.

        Returns
        -------
        dict
            File name → text.
        """
        raise NotImplementedError
