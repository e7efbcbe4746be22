"""The package writers on a hand-made description (no spec, no derivation): a routine with two
outputs and a scalar one become public functions of the NumPy package and of its C backend with
the same results, one state and batches, and numpydoc docstrings that list each output."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpydoc.docscrape import FunctionDoc

from modelgen.codegen import c_runtime
from modelgen.codegen.package import package_files
from modelgen.ir import Api, Arg, CoordinateMap, Package, lower
from modelgen.packages import compile_package, import_staged

INF = (float("inf"),) * 2
MINUS_INF = (-float("inf"),) * 2


def _description() -> Package:
    q, p = ca.SX.sym("q", 2), ca.SX.sym("p", 1)
    pair = lower(
        "pair",
        [(Arg("q", (2,), "rad or m"), q), (Arg("p", (1,), "parameters, see PARAM_NAMES"), p)],
        [
            (
                Arg("a", (2, 2), "a 2x2 block"),
                ca.vertcat(ca.horzcat(ca.sin(q[0]) * p, q[1]), ca.horzcat(1, ca.cos(q[0]))),
            ),
            (Arg("b", (2,), "a vector"), ca.vertcat(q[0] * q[1], p)),
        ],
        "two outputs",
        Api("pair", "Two results of q, (..., 2, 2) and (..., 2). q: positions (..., NQ) [rad or m]."),
    )
    energy = lower(
        "energy",
        [(Arg("q", (2,), "rad or m"), q), (Arg("p", (1,), "parameters, see PARAM_NAMES"), p)],
        [(Arg("out", (1,)), ca.dot(q, q) * p)],
        "a scalar",
        Api("energy", "Scalar p q.q, shape (...) [J]. q: positions (..., NQ) [rad or m].", scalar=True),
    )
    limits = {"q_min": MINUS_INF, "q_max": INF, "qd_max": INF, "tau_max": INF}
    return Package(
        name="writer_demo",
        description="Hand-made routines.",
        source="tests/test_writers.py",
        spec_sha256="0" * 64,
        joint_names=("j1", "j2"),
        param_names=("k",),
        p0=(1.5,),
        parameter_sets={},
        frames=(),
        default_frame=None,
        gravity=(0.0, 0.0, -9.81),
        coordinates=(CoordinateMap("joint", "", ("j1", "j2"), limits),),
        constants={},
        routines=(pair, energy),
        manifest={},
    )


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    folder = tmp_path_factory.mktemp("writers")
    (folder / "writer_demo").mkdir()
    for name, text in package_files(_description(), "0.0.test", "f" * 16).items():
        (folder / "writer_demo" / name).write_text(text)
    if c_runtime.find_compiler() is None:
        pytest.skip("no C compiler")
    ok, note = compile_package(folder / "writer_demo", "writer_demo")
    assert ok, note
    return import_staged(folder, "writer_demo")


def test_two_outputs_agree_between_backends_single_and_batch(demo):
    rng = np.random.default_rng(0)
    for q in (rng.uniform(-3, 3, 2), rng.uniform(-3, 3, (5, 3, 2))):
        a, b = demo.pair(q)
        ca_, cb = demo.c_backend.pair(q)
        assert a.shape == q.shape[:-1] + (2, 2) and b.shape == q.shape[:-1] + (2,)
        np.testing.assert_allclose(ca_, a, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(cb, b, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(a[..., 0, 0], np.sin(q[..., 0]) * 1.5, rtol=1e-15)
        np.testing.assert_allclose(b[..., 0], q[..., 0] * q[..., 1], rtol=1e-15)
    e, ce = demo.energy(np.array([1.0, 2.0])), demo.c_backend.energy(np.array([1.0, 2.0]))
    assert isinstance(e, float) and e == ce == 7.5


def test_docstrings_list_each_output(demo):
    for fn in (demo.pair, demo.c_backend.pair):
        returns = FunctionDoc(fn)["Returns"]
        assert [(r.name, r.type) for r in returns] == [
            ("a", "ndarray, shape (..., 2, 2)"),
            ("b", "ndarray, shape (..., 2)"),
        ]
    assert "C backend" in demo.c_backend.pair.__doc__
