"""Printers of :class:`modelgen.ir.Routine`, registered by name.

A printer maps a list of routines to source text; it never simplifies and holds no dynamics.
"""

from __future__ import annotations

from typing import Callable

PRINTERS: dict[str, Callable] = {}


def register(name: str):
    def deco(fn):
        PRINTERS[name] = fn
        return fn
    return deco


def printer(name: str) -> Callable:
    from modelgen.codegen import numpy_printer  # noqa: F401  (registers "numpy")
    try:
        return PRINTERS[name]
    except KeyError:
        raise KeyError(f"unknown printer '{name}'; known: {', '.join(sorted(PRINTERS))}") from None
