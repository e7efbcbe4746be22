"""``modelgen show``: the printed M, C, G of the planar arm equal the textbook 2-link equations
(derived here independently by the Lagrangian of point masses plus COM inertias); a large model's
printed entries equal Pinocchio's; base parameters from a manifest are shown."""

from __future__ import annotations

import json
import re

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from conftest import ROOT

from modelgen.cli import main
from modelgen.crosscheck.pinocchio_model import reference_model
from modelgen.spec.load import load_spec

ARM = ROOT / "specs" / "seed003_planar_arm.yaml"


def run_show(capsys, *args) -> str:
    assert main(["show", *map(str, args)]) == 0
    return capsys.readouterr().out


def printed_entries(text: str, names: dict) -> dict:
    """{"M[0, 1]": sympy expr, ...} from the markdown code blocks."""
    out = {}
    for m in re.finditer(r"^([MCG]\[[\d, ]+\]) = (.+)$", text, re.M):
        text = m.group(2)
        skipped = text.endswith(" …") or (text.startswith("(") and "nodes" in text)  # truncated or not printed
        out[m.group(1)] = None if skipped else sp.sympify(text, locals=names)
    return out


def textbook_arm():
    """Planar 2-link arm, gravity g along −y: point mass m_i at distance r_i along link i, inertia
    j_i about that COM. Lagrangian: T = Σ ½ m_i |ṗ_i|² + ½ j1 q̇1² + ½ j2 (q̇1 + q̇2)², P = g Σ m_i y_i."""
    q1, q2, qd1, qd2, r1, r2, m1, m2, j1, j2 = sp.symbols("q1 q2 qd_q1 qd_q2 r1 r2 m1 m2 j1 j2", real=True)
    g = sp.Rational(981, 100)
    q, qd = sp.Matrix([q1, q2]), sp.Matrix([qd1, qd2])
    p1 = sp.Matrix([r1 * sp.cos(q1), r1 * sp.sin(q1)])
    p2 = sp.Matrix([r1 * sp.cos(q1) + r2 * sp.cos(q1 + q2), r1 * sp.sin(q1) + r2 * sp.sin(q1 + q2)])
    v1, v2 = p1.jacobian(q) * qd, p2.jacobian(q) * qd
    T = (m1 * v1.dot(v1) + m2 * v2.dot(v2) + j1 * qd1**2 + j2 * (qd1 + qd2) ** 2) / 2
    P = g * (m1 * p1[1] + m2 * p2[1])
    M = sp.hessian(T, qd).applyfunc(sp.simplify)
    C = sp.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            C[i, j] = sum(
                (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j]) - sp.diff(M[j, k], q[i])) * qd[k] / 2 for k in range(2)
            )
    G = sp.Matrix([sp.diff(P, x) for x in q])
    names = {str(s): s for s in (q1, q2, qd1, qd2, r1, r2, m1, m2, j1, j2)}
    # the familiar closed form, h = −m2 r1 r2 sin q2
    closed = {
        "M[0, 0]": (m1 + m2) * r1**2 + m2 * r2**2 + 2 * m2 * r1 * r2 * sp.cos(q2) + j1 + j2,
        "M[0, 1]": m2 * r2**2 + m2 * r1 * r2 * sp.cos(q2) + j2,
        "M[1, 1]": m2 * r2**2 + j2,
        "C[0, 0]": -m2 * r1 * r2 * sp.sin(q2) * qd2,
        "C[0, 1]": -m2 * r1 * r2 * sp.sin(q2) * (qd1 + qd2),
        "C[1, 0]": m2 * r1 * r2 * sp.sin(q2) * qd1,
        "C[1, 1]": sp.S(0),
        "G[0]": g * ((m1 + m2) * r1 * sp.cos(q1) + m2 * r2 * sp.cos(q1 + q2)),
        "G[1]": g * m2 * r2 * sp.cos(q1 + q2),
    }
    return M, C, G, closed, names


def test_planar_arm_equals_textbook(capsys):
    M, C, G, closed, names = textbook_arm()
    got = printed_entries(run_show(capsys, ARM), names)
    lagrange = {f"M[{i}, {j}]": M[i, j] for i in range(2) for j in range(i, 2)}
    lagrange.update({f"C[{i}, {j}]": C[i, j] for i in range(2) for j in range(2)})
    lagrange.update({f"G[{i}]": G[i] for i in range(2)})
    assert set(got) == set(lagrange) == set(closed)
    for k, e in got.items():
        assert sp.simplify(e - lagrange[k]) == 0, (k, e, lagrange[k])
        assert sp.simplify(e - closed[k]) == 0, (k, e, closed[k])


def test_markdown_lists_symbols_parameters_and_op_counts(capsys):
    text = run_show(capsys, ARM)
    for s in ("## Symbols", "`q1`, `qd_q1`", "## Parameters", "| `j2` | 5 |", "Gravity: (0.0, -9.81, 0.0)"):
        assert s in text
    assert re.search(r"Operations after CSE: M \d+, C \d+, G \d+\.", text)


def test_latex_format(capsys):
    text = run_show(capsys, ARM, "--format", "latex")
    assert text.count(r"\begin{aligned}") == 3
    assert r"M_{11} &= " in text and r"\cos{\left(q_{2} \right)}" in text and r"\dot{q_{1}}" in text


def test_large_model_prints_first_entries_that_match_pinocchio(capsys):
    """seed 000 (4 joints) is printed unsimplified; its M[0, 0..2] evaluated at a random q equal
    Pinocchio's crba (default parameters)."""
    path = ROOT / "specs" / "seed000_finger.yaml"
    spec = load_spec(path)
    text = run_show(capsys, path)
    assert "Large model" in text
    names = {n: sp.Symbol(n, real=True) for n in list(spec.parameters) + [j.name for j in spec.moving_joints]}
    got = printed_entries(text, names)
    assert sum(k.startswith("M[") for k in got) == 3
    ref = reference_model(spec)
    q = np.array([0.3, -0.7, 1.1, 1.1])
    Mref = pin.crba(ref.model, ref.model.createData(), ref.q_pin(q))
    subs = {names[j.name]: v for j, v in zip(spec.moving_joints, q)}
    subs.update({names[k]: float(v) for k, v in spec.parameters.items()})
    compared = 0
    for j in range(3):
        e = got[f"M[0, {j}]"]
        if e is not None:
            assert float(e.subs(subs)) == pytest.approx(Mref[0, j], rel=1e-12, abs=1e-15)
            compared += 1
    assert compared >= 2


def test_base_parameters_from_manifest(capsys, tmp_path):
    folder = tmp_path / "seed003_planar_arm"
    folder.mkdir()
    (folder / "manifest.json").write_text(json.dumps({"base_parameters": ["m1*r1**2 + j1", "m2*r2"]}))
    text = run_show(capsys, ARM, "--generated", tmp_path)
    assert "## Base parameters" in text and "0: m1*r1**2 + j1" in text and "1: m2*r2" in text
    assert "Base parameters" not in run_show(capsys, ARM, "--generated", tmp_path / "none")


def test_base_parameters_from_regressor_manifest(capsys, tmp_path):
    """The regressors family's manifest entry, as a table; the planar arm's grouped Izz of link 1
    is the textbook j1 + (m1 + m2) r1²: compare that entry symbolically."""
    from modelgen.build import build

    build([ARM], tmp_path, verify=False, log=lambda m: None, compile_c=False)
    text = run_show(capsys, ARM, "--generated", tmp_path)
    row = re.search(r"^\| `q1_link.Izz` \| `([^`]+)` \|", text, re.M)
    assert row, text
    j1, m1, m2, r1 = sp.symbols("j1 m1 m2 r1")
    assert sp.simplify(sp.sympify(row.group(1)) - (j1 + (m1 + m2) * r1**2)) == 0


def test_unknown_format_and_missing_spec(capsys):
    with pytest.raises(SystemExit):
        main(["show", str(ARM), "--format", "html"])
    assert main(["show", "no_such.yaml"]) == 2
    assert "no_such.yaml: no such spec file" in capsys.readouterr().err


def test_symbolic_interpreter_evaluates_like_casadi():
    """routine_to_sympy (the one IR → SymPy interpreter) of a lowered expression with every op
    class the models use equals CasADi's own evaluation at random points."""
    import casadi as ca

    from modelgen.ir import Arg, lower
    from modelgen.symbolic import routine_to_sympy, sympy_number

    x = ca.SX.sym("x", 3)
    e = ca.vertcat(
        ca.sin(x[0]) * ca.cos(x[1]) - x[2] ** 2 / (1.5 + x[0] ** 2),
        ca.sqrt(2 + ca.tanh(x[1])) * 9.81,
        ca.sign(x[2]) * 0.1 + ca.atan2(x[0], 2.0) - 1 / (3 + x[1] * x[1]) + ca.exp(-x[2]),
    )
    r = lower("e", [(Arg("x", (3,)), x)], [(Arg("out", (3,)), e)])
    xs = sp.symbols("a b c", real=True)
    for rule in ({}, {"max_den": 100, "digits": 12}):
        mats, _ = routine_to_sympy(
            r, [list(xs)], constant=(lambda v, rule=rule: sympy_number(v, **rule)) if rule else None
        )
        f = sp.lambdify(xs, mats[0], "numpy")
        for point in np.random.default_rng(3).uniform(-2, 2, (5, 3)):
            np.testing.assert_allclose(
                np.asarray(f(*point), dtype=float).ravel(),
                np.asarray(ca.Function("f", [x], [e])(point)).ravel(),
                rtol=1e-11,
            )


def test_rational_rules():
    """rational: fractions p/q (q ≤ max_den) come back exactly, within rel when given; short decimal
    prints are read exactly; anything else is rounded to ``digits`` significant digits."""
    from fractions import Fraction

    from modelgen.symbolic import rational

    rng = np.random.default_rng(5)
    for _ in range(200):
        f = Fraction(int(rng.integers(-500, 500)), int(rng.integers(1, 101)))
        assert rational(float(f), max_den=100) == f
        assert rational(float(f) * (1 + 1e-12), max_den=100, rel=1e-9) == f
        x = float(rng.normal()) * 10 ** int(rng.integers(-3, 3))
        got = rational(x, max_den=100, digits=12)
        assert got == Fraction(x).limit_denominator(100) or got == float(f"{x:.12g}")
        short = len(repr(x)) <= 10 and "e" not in repr(x)
        assert rational(x, short_decimal=10) == (Fraction(repr(x)) if short else x)
        assert rational(round(x, 3), short_decimal=10) == Fraction(repr(round(x, 3)))  # |x| < 1e5
    assert rational(3e-13, max_den=100, zero=1e-12) == 0 and rational(1 / 3, digits=15) == float(f"{1 / 3:.15g}")
