"""Code writers: printers of IR routines and the writers of a model package's files.

A printer (:class:`~modelgen.codegen.printer.Printer`) maps routines to source files and never
simplifies; :mod:`~modelgen.codegen.package` writes a whole package from a
:class:`modelgen.ir.Package` description. Printers are looked up by name with :func:`printer`.
"""

from __future__ import annotations

import importlib

from modelgen.codegen.printer import Printer

# printer name -> "module:class"; imported on first use, so any name works in a fresh process
PRINTERS: dict[str, str] = {
    "numpy": "modelgen.codegen.numpy_printer:NumpyPrinter",
    "c": "modelgen.codegen.c_printer:CPrinter",
}


def printer(name: str) -> Printer:
    """The printer registered as ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`PRINTERS` ("numpy" or "c").

    Returns
    -------
    Printer
        A printer instance.

    Raises
    ------
    KeyError
        For an unknown name (the known ones are listed).
    """
    try:
        module, cls = PRINTERS[name].split(":")
    except KeyError:
        raise KeyError(f"unknown printer '{name}'; known: {', '.join(sorted(PRINTERS))}") from None
    return getattr(importlib.import_module(module), cls)()
