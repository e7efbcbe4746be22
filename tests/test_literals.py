"""Every printer writes constants that parse back to exactly the same double, non-finite included
(one spelling rule in the printers' base, each language's names for NaN and ±inf)."""

import math

import pytest

from modelgen.codegen import PRINTERS, printer

VALUES = [0.0, -0.0, 0.1, -1.5, 1e-300, 5e-324, 1.7976931348623157e308, math.inf, -math.inf, math.nan]


@pytest.mark.parametrize("value", VALUES)
def test_numpy_literal_round_trips(value):
    got = eval(printer("numpy").literal(value), {"_m": math})
    assert (math.isnan(got) and math.isnan(value)) or (
        got == value and math.copysign(1, got) == math.copysign(1, value)
    )


def test_c_literal_names_non_finite():
    lit = printer("c").literal
    assert (lit(math.nan), lit(math.inf), lit(-math.inf), lit(-1.5)) == ("NAN", "INFINITY", "(-INFINITY)", "(-1.5)")


def test_every_printer_shares_the_spelling_of_finite_values():
    for name in PRINTERS:
        assert [printer(name).literal(v) for v in (0.1, -2.0, 1e-300)] == ["0.1", "(-2.0)", "1e-300"], name
