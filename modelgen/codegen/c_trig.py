"""sin and cos of a joint angle in generated C: one table-driven helper per translation unit.

    x = k h + r,   h = 2π/64,  k = round(x / h),  |r| ≤ h/2 ≈ 0.049 rad
    h = H1 + H2 + H3 (Cody–Waite: H1 and H2 carry 32 significant bits, so k·H1 and k·H2 are exact
    for |k| < 2^21 and r keeps full relative precision next to multiples of π)
    sin x = sin a + (sin a (cos r − 1) + cos a sin r),  cos x = cos a + (cos a (cos r − 1) − sin a sin r)
with a = k h read from a 64-entry table and Taylor polynomials sin r (to r⁹) and cos r − 1 (to r⁸),
whose truncation errors are below 1e-19. |x| ≥ 1e5 rad, ±inf and NaN go to libm's sin and cos.

About 30 flops without a call, against ~7 ns for glibc's sincos: Panda M 99 → 85 ns (compiled
loop, benchmarks/bench_c_vs_pinocchio.py). Error ≤ 2 ulp of the exact value (1.7 measured, also
next to multiples of π/2; tests/test_c_trig.py); the NumPy backend keeps np.sin/np.cos and the two
backends agree to 1.1e-16 absolute. The table and constants are computed once with mpmath at 50
digits and rounded to double (machine independent, so generated files stay byte-identical).
"""

from __future__ import annotations

from functools import lru_cache

N_TABLE = 64
LIMIT = 1.0e5  # rad; beyond it (and for inf/NaN) libm
MAGIC = 6755399441055744.0  # 1.5·2^52: (y + MAGIC) − MAGIC rounds y to an integer (round to nearest)


@lru_cache(maxsize=1)
def constants() -> dict:
    """Table [(sin kh, cos kh)], 1/h and the three parts of h, each a correctly rounded double."""
    import math

    import mpmath as mp

    with mp.workdps(50):
        h = 2 * mp.pi / N_TABLE
        mant, exp = math.frexp(float(h))
        h1 = math.ldexp(math.floor(mant * 2.0**32) / 2.0**32, exp)
        rest = h - mp.mpf(h1)
        mant, exp = math.frexp(float(rest))
        h2 = math.ldexp(math.floor(mant * 2.0**32) / 2.0**32, exp)
        h3 = float(rest - mp.mpf(h2))
        table = [tuple(_snap(float(f(k * h))) for f in (mp.sin, mp.cos)) for k in range(N_TABLE)]
        return {"table": table, "inv_h": float(1 / h), "h": (h1, h2, h3)}


def _snap(v: float) -> float:
    return 0.0 if abs(v) < 1e-40 else v  # cos(π/2) at 50 digits is ~1e-51, not 0


def helper_name(prefix: str) -> str:
    """Name ``<prefix>_sincos`` of the model's sincos helper.

    Parameters
    ----------
    prefix : str
        The model's C identifier.

    Returns
    -------
    str
        The helper's C name.
    """
    return f"{prefix}_sincos"


def helper_source(prefix: str) -> str:
    """C99 text of ``static inline void PREFIX_sincos(double x, double *s, double *c)`` and its table.

    Parameters
    ----------
    prefix : str
        The model's C identifier.

    Returns
    -------
    str
        The table and the helper function (x in rad).
    """
    k = constants()
    tab = f"{prefix}_sincos_table"
    rows = ",\n".join(f"    {{{s!r}, {c!r}}}" for s, c in k["table"])
    h1, h2, h3 = k["h"]
    sin_poly = f"({-1 / 6!r} + z * ({1 / 120!r} + z * ({-1 / 5040!r} + z * {1 / 362880!r})))"
    cos_poly = f"({-0.5!r} + z * ({1 / 24!r} + z * ({-1 / 720!r} + z * {1 / 40320!r})))"
    return f"""/* sin and cos of x [rad]: x = k h + r, h = 2 pi/{N_TABLE}, sin/cos of k h from the table, Taylor
 * polynomials in r (|r| <= h/2); |x| >= {LIMIT:g}, inf and NaN through libm. Within 2 ulp. */
static const double {tab}[{N_TABLE}][2] = {{
{rows}
}};

static inline void {helper_name(prefix)}(double x, double *s, double *c)
{{
    double kd, r, z, sr, cm1, sa, ca;
    unsigned k;
    if (!(fabs(x) < {LIMIT!r})) {{
        *s = sin(x);
        *c = cos(x);
        return;
    }}
    kd = (x * {k["inv_h"]!r} + {MAGIC!r}) - {MAGIC!r};
    k = (unsigned)(int)kd & {N_TABLE - 1}u;
    r = ((x - kd * {h1!r}) - kd * {h2!r}) - kd * {h3!r};
    z = r * r;
    sr = r + (r * z) * {sin_poly};
    cm1 = z * {cos_poly};
    sa = {tab}[k][0];
    ca = {tab}[k][1];
    *s = sa + (sa * cm1 + ca * sr);
    *c = ca + (ca * cm1 - sa * sr);
}}
"""
