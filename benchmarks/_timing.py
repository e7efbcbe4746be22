"""Timing helper shared by the Python-level benchmarks (bench_forward_dynamics, bench_python_call)."""

from __future__ import annotations

import timeit


def per_call(fn, number: int) -> float:
    """Best of 5 repeats of ``number`` calls of ``fn``, seconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number
