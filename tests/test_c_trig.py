"""The generated C's sin/cos helper (modelgen.codegen.c_trig) against mpmath at 40 digits."""

from __future__ import annotations

import ctypes
import subprocess

import mpmath as mp
import numpy as np
import pytest
from conftest import STRICT

from modelgen.codegen import c_runtime, c_trig

CC = c_runtime.find_compiler()  # a command list ($CC honoured), None without a compiler
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")


@pytest.fixture(scope="module")
def sincos(tmp_path_factory):
    """Vectorised helper: x (n,) -> (sin x, cos x) through the compiled C."""
    tmp = tmp_path_factory.mktemp("trig")
    src = tmp / "t.c"
    src.write_text(
        "#include <math.h>\n"
        + c_trig.helper_source("t")
        + "void t_eval(const double *x, double *s, double *c, long n)\n"
        "{\n    long i;\n    for (i = 0; i < n; ++i) t_sincos(x[i], s + i, c + i);\n}\n"
    )
    lib = tmp / "t.so"
    subprocess.run([*CC, *STRICT, "-fPIC", "-shared", str(src), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    ptr = ctypes.POINTER(ctypes.c_double)

    def call(x):
        x = np.ascontiguousarray(x, dtype=float)
        s, c = np.empty_like(x), np.empty_like(x)
        dll.t_eval(x.ctypes.data_as(ptr), s.ctypes.data_as(ptr), c.ctypes.data_as(ptr), ctypes.c_long(x.size))
        return s, c

    return call


def _hard_points() -> np.ndarray:
    """Neighbours of multiples of π/2 (where sin or cos is tiny), table nodes and cell edges,
    tiny and subnormal angles, the libm cut-over."""
    pts = [0.0, 5e-324, 1e-300, -1e-300, 1e-8, -1e-8]
    with mp.workdps(40):
        for k in range(-400, 401, 3):
            b = float(k * mp.pi / 2)
            pts += [np.nextafter(b, -np.inf), b, np.nextafter(b, np.inf)]
    h = 2 * np.pi / c_trig.N_TABLE
    for k in range(-100, 101):
        pts += [k * h, k * h + h / 2, np.nextafter(k * h + h / 2, np.inf)]
    lim = c_trig.LIMIT
    pts += [np.nextafter(lim, 0.0), -np.nextafter(lim, 0.0), lim, -lim, 3e5, 1e22]
    return np.array(pts)


def _ulp_error(x: np.ndarray, got: np.ndarray, f) -> np.ndarray:
    with mp.workdps(40):
        exact = [f(mp.mpf(float(v))) for v in x]
        return np.array([float(abs(mp.mpf(float(g)) - e)) / np.spacing(abs(float(e))) for g, e in zip(got, exact)])


def test_within_two_ulp(sincos):
    rng = np.random.default_rng(7)
    x = np.concatenate(
        [rng.uniform(-10, 10, 3000), rng.uniform(-1e5, 1e5, 1000), rng.uniform(-1e-3, 1e-3, 300), _hard_points()]
    )
    s, c = sincos(x)
    es, ec = _ulp_error(x, s, mp.sin), _ulp_error(x, c, mp.cos)
    assert es.max() <= 2.0, f"sin: {es.max():.2f} ulp at x = {x[es.argmax()]!r}"
    assert ec.max() <= 2.0, f"cos: {ec.max():.2f} ulp at x = {x[ec.argmax()]!r}"
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=2.3e-16)


def test_non_finite_give_nan(sincos):
    s, c = sincos(np.array([np.nan, np.inf, -np.inf]))
    assert np.isnan(s).all() and np.isnan(c).all()


def test_table_is_exact_where_it_must_be():
    k = c_trig.constants()
    tab = k["table"]
    assert tab[0] == (0.0, 1.0) and tab[16] == (1.0, 0.0) and tab[32] == (0.0, -1.0) and tab[48] == (-1.0, 0.0)
    h1, h2, h3 = k["h"]
    for part in (h1, h2):  # 32 significant bits: k·part exact for |k| < 2^21
        mant = np.frexp(part)[0]
        assert mant * 2.0**32 == np.floor(mant * 2.0**32)
    with mp.workdps(50):
        assert (
            abs(mp.mpf(h1) + mp.mpf(h2) + mp.mpf(h3) - 2 * mp.pi / c_trig.N_TABLE) < mp.mpf(2) ** -110
        )  # h3 rounded: ~2^-53 of 2^-64 h
