"""Both printers write constants that parse back to exactly the same double, non-finite included."""

import math

import pytest

from modelgen.codegen.c_printer import literal
from modelgen.codegen.numpy_printer import _fmt

VALUES = [0.0, -0.0, 0.1, -1.5, 1e-300, 5e-324, 1.7976931348623157e308, math.inf, -math.inf, math.nan]


@pytest.mark.parametrize("value", VALUES)
def test_numpy_literal_round_trips(value):
    got = eval(_fmt(value), {"_m": math})
    assert (math.isnan(got) and math.isnan(value)) or (got == value and math.copysign(1, got) == math.copysign(1, value))


def test_c_literal_names_non_finite():
    assert (literal(math.nan), literal(math.inf), literal(-math.inf)) == ("NAN", "INFINITY", "(-INFINITY)")
