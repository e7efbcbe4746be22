"""IR passes keep what a routine computes: trig hoisting and dead-store removal, checked by
evaluating the routines before and after on random inputs (an IR interpreter in NumPy), and on
hand-made bodies where the expected result is known."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modelgen.ir import Arg, Instr, Routine
from modelgen.ir_passes import hoist_input_trig, remove_dead_stores
from tests.chains import chain_yaml

_F = {
    "add": lambda a, b: a + b,
    "sub": lambda a, b: a - b,
    "mul": lambda a, b: a * b,
    "div": lambda a, b: a / b,
    "neg": lambda a: -a,
    "sq": lambda a: a * a,
    "twice": lambda a: a + a,
    "inv": lambda a: 1 / a,
    "pow": lambda a, b: a**b,
    "assign": lambda a: a,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "exp": math.exp,
    "log": math.log,
    "sqrt": math.sqrt,
    "atan2": math.atan2,
    "tanh": math.tanh,
    "fabs": abs,
    "sign": lambda a: float(np.sign(a)),
    "fmin": min,
    "fmax": max,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
}


def run(r: Routine, inputs: list[list[float]]) -> list[list[float]]:
    """Evaluate a routine's body (register semantics, sincos included)."""
    reg: dict[int, float] = {}
    outs = [[0.0] * o.size for o in r.outputs]
    for ins in r.body:
        if ins.op == "input":
            reg[ins.out] = inputs[ins.index[0]][ins.index[1]]
        elif ins.op == "const":
            reg[ins.out] = ins.value
        elif ins.op == "output":
            outs[ins.index[0]][ins.index[1]] = reg[ins.out]
        elif ins.op == "sincos":
            reg[ins.out], reg[ins.out2] = math.sin(reg[ins.args[0]]), math.cos(reg[ins.args[0]])
        else:
            reg[ins.out] = _F[ins.op](*[reg[a] for a in ins.args])
    return outs


def _derived(seed: int, n: int):
    import tempfile
    from pathlib import Path

    from modelgen.derive import derive
    from modelgen.spec.load import load_spec

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "chain.yaml"
        path.write_text(chain_yaml(seed, n, name=f"chain{seed}"))
        return derive(load_spec(path, "chain.yaml")).routines


@pytest.fixture(scope="module")
def routines():
    return _derived(3, 3)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_hoisting_keeps_every_routine_of_a_random_chain(routines, seed):
    rng = np.random.default_rng(seed)
    for r in routines:
        inputs = [list(rng.uniform(-3, 3, a.size)) for a in r.inputs]
        before, after = run(r, inputs), run(hoist_input_trig(r), inputs)
        assert before == after, r.name  # same operations on the same values: bit for bit


def test_hoisting_moves_trig_first_and_pairs_sin_with_cos(routines):
    by_name = {r.name: r for r in routines}
    h = hoist_input_trig(by_name["M"])
    ops = [i.op for i in h.body]
    n_top = next(k for k, op in enumerate(ops) if op not in ("input", "sincos", "sin", "cos"))
    assert "sincos" in ops[:n_top] and "sincos" not in ops[n_top:]
    assert not {"sin", "cos"} & set(ops[n_top:])  # every sin/cos in M is of a joint angle
    assert h.op_count == by_name["M"].op_count  # a sincos counts as its sin and its cos


def test_dead_stores_are_removed():
    a = Arg("x", (2,))
    body = (
        Instr("input", 0, index=(0, 0)),
        Instr("input", 1, index=(0, 1)),  # x[1] overwritten unread
        Instr("const", 1, value=2.0),
        Instr("mul", 2, (0, 1)),
        Instr("sin", 3, (0,)),  # w3 never read
        Instr("output", 2, index=(0, 0)),
    )
    r = Routine("f", (a,), (Arg("out", (1,)),), body, 4)
    kept = remove_dead_stores(r).body
    assert [i.op for i in kept] == ["input", "const", "mul", "output"]
    assert run(remove_dead_stores(r), [[3.0, 5.0]]) == run(r, [[3.0, 5.0]]) == [[6.0]]


def test_a_register_reused_after_its_sin_reads_the_new_value():
    """CasADi reuses registers: after w1 = sin(q0) is hoisted, a later write to w1 must not read
    the hoisted sine."""
    a = Arg("q", (1,))
    body = (
        Instr("input", 0, index=(0, 0)),
        Instr("sin", 1, (0,)),
        Instr("output", 1, index=(0, 0)),
        Instr("const", 1, value=0.5),
        Instr("add", 1, (1, 0)),
        Instr("output", 1, index=(0, 1)),
    )
    r = Routine("f", (a,), (Arg("out", (2,)),), body, 2)
    h = hoist_input_trig(r)
    assert h.body[0].op == "input" and h.body[1].op == "sin"
    assert run(h, [[0.3]]) == run(r, [[0.3]]) == [[math.sin(0.3), 0.8]]
