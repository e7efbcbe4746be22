"""Into CasADi: every package ships its kernels (but the partial derivatives) as serialized
``casadi.Function`` files; each loaded function agrees with the NumPy kernel of the same name on
random states, multi-output routines included; the files are deterministic and
``casadi.Function.load``-able; importing a package needs no CasADi, and ``casadi_function`` then
says it does; the README's multiple-shooting Opti example runs and its solution obeys the NumPy
forward dynamics."""

from __future__ import annotations

import inspect
import json
import re
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from modelgen.build import build
from modelgen.codegen import casadi_writer
from modelgen.codegen.package import casadi_routines, package_files
from modelgen.ir import Api, Arg, CoordinateMap, Package, lower
from modelgen.packages import import_staged

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("seed003_planar_arm", "seed000_finger", "panda")  # 2 joints; frames, reduced, drive; 7 joints


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    folder = tmp_path_factory.mktemp("casadi_out") / "generated"
    res = build([ROOT / "specs" / f"{m}.yaml" for m in MODELS], folder, verify=False, log=lambda m: None)
    assert sorted(res.built) == sorted(MODELS), res.failed
    return folder


def _inputs(pkg, f: ca.Function, rng, n: int) -> list[np.ndarray]:
    """``n`` random values of each input of ``f`` (p near P0, so masses stay positive)."""
    return [
        pkg.P0 * rng.uniform(0.8, 1.2, (n, pkg.NP)) if name == "p" else rng.uniform(-2.0, 2.0, (n, f.size1_in(k)))
        for k, name in enumerate(f.name_in())
    ]


def _assert_agrees(f: ca.Function, batch, args: list[np.ndarray]) -> None:
    """``f`` on each state equals the NumPy batch kernel ``batch`` (1e-12 relative to the result's size)."""
    n = args[0].shape[0]
    expected = batch((n,), *args)
    expected = expected if isinstance(expected, tuple) else (expected,)
    assert f.n_out() == len(expected)
    for s in range(n):
        got = f.call([ca.DM(a[s]) for a in args])
        for k, (g, e) in enumerate(zip(got, expected)):
            e = e[s]
            g = g.full().reshape(e.shape)
            scale = max(1.0, float(np.max(np.abs(e), initial=0.0)))
            np.testing.assert_allclose(g, e, rtol=1e-12, atol=1e-12 * scale, err_msg=f"{f.name()} output {k}")


@pytest.mark.parametrize("model", MODELS)
def test_every_casadi_function_agrees_with_its_numpy_kernel(out, model):
    pkg = import_staged(out, model)
    rng = np.random.default_rng(15)
    manifest = json.loads((out / model / "manifest.json").read_text())
    assert list(pkg.CASADI_KERNELS) == manifest["casadi"]["kernels"]
    assert all("_derivatives" in k for k in manifest["casadi"]["left_out"])
    assert sorted(p.stem for p in (out / model).glob("*.casadi")) == sorted(pkg.CASADI_KERNELS)
    for kernel in pkg.CASADI_KERNELS:
        f = pkg.casadi_function(kernel)
        batch = getattr(pkg._k, f"{kernel}_b")
        assert f.name() == kernel
        assert f.name_in() == list(inspect.signature(batch).parameters)[1:]  # the NumPy kernel's arguments
        _assert_agrees(f, batch, _inputs(pkg, f, rng, 3))


def test_names_frames_and_files(out):
    pkg = import_staged(out, "seed000_finger")
    assert pkg.casadi_function("fk").name() == "fk_tip"  # the NumPy function's default frame
    assert pkg.casadi_function("jacobian", frame="middle_link").name() == "jacobian_middle_link"
    assert pkg.casadi_function("fk_drive", frame="base").name() == "fk_base_drive"
    assert pkg.casadi_function("M_drive").size_out(0) == (pkg.NQ_DRIVE, pkg.NQ_DRIVE)
    assert pkg.casadi_function("kinetic_energy").size_out(0) == (1, 1)
    f = ca.Function.load(str(out / "seed000_finger" / "forward_dynamics.casadi"))  # plain CasADi, no package
    assert f.name_in() == ["q", "qd", "tau", "p"] and f.size_out(0) == (pkg.NQ, 1)
    q, qd, tau = np.full(pkg.NQ, 0.3), np.full(pkg.NQ, -0.2), np.full(pkg.NQ, 0.1)
    np.testing.assert_allclose(
        f(q, qd, tau, pkg.P0).full().ravel(), pkg.forward_dynamics(q, qd, tau), rtol=1e-12, atol=1e-12
    )
    with pytest.raises(ValueError, match="unknown frame 'nowhere'"):
        pkg.casadi_function("fk", frame="nowhere")
    with pytest.raises(ValueError, match="no frame= keyword"):
        pkg.casadi_function("M", frame="tip")
    with pytest.raises(ValueError, match="partial-derivative kernels are left out"):
        pkg.casadi_function("tau_derivatives")
    from numpydoc.validate import validate

    codes = {"GL08", "SS01", "SS03", "PR01", "PR02", "PR07", "RT01"}  # those of tests/test_docstrings.py
    bad = [e for e in validate(f"{pkg.__name__}.casadi_function")["errors"] if e[0] in codes]
    assert not bad, bad


def test_casadi_files_are_deterministic_across_processes(out):
    """The serialization of a fresh process equals the build's (hash seeds differ per process)."""
    code = (
        "import sys, hashlib\n"
        "from pathlib import Path\n"
        "from modelgen.spec.load import load_spec\n"
        "from modelgen.derive import derive\n"
        "from modelgen.derive.describe import describe\n"
        "from modelgen.codegen.casadi_writer import casadi_files\n"
        "from modelgen.codegen.package import casadi_routines\n"
        "pkg = describe(derive(load_spec(Path(sys.argv[1]), sys.argv[2])))\n"
        "for name, text in sorted(casadi_files(casadi_routines(pkg.routines)).items()):\n"
        "    print(name, hashlib.sha256(text.encode()).hexdigest())\n"
    )
    import hashlib

    spec = "specs/seed003_planar_arm.yaml"
    res = subprocess.run(
        [sys.executable, "-c", code, str(ROOT / spec), spec], cwd=ROOT, capture_output=True, text=True, check=True
    )
    fresh = dict(line.split() for line in res.stdout.splitlines())
    built = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in (out / "seed003_planar_arm").glob("*.casadi")}
    assert fresh == built


def _two_output_package() -> Package:
    q, p = ca.SX.sym("q", 2), ca.SX.sym("p", 1)
    pair = lower(
        "pair",
        [(Arg("q", (2,), "rad or m"), q), (Arg("p", (1,), "parameters"), p)],
        [
            (
                Arg("a", (2, 3), "a 2x3 block, one zero"),
                ca.vertcat(ca.horzcat(ca.sin(q[0]) * p, q[1], ca.SX(1, 1)), ca.horzcat(1, ca.cos(q[0]), q[0] / q[1])),
            ),
            (Arg("q", (2,), "named like an input"), ca.vertcat(q[0] * q[1], ca.atan2(q[0], p))),
        ],
        "two outputs",
        Api("pair", "Two results of q. q: positions (..., NQ) [rad or m]."),
    )
    inf = (float("inf"),) * 2
    limits = {"q_min": tuple(-x for x in inf), "q_max": inf, "qd_max": inf, "tau_max": inf}
    return Package(
        "casadi_demo", "Hand-made.", "tests/test_casadi_out.py", "0" * 64, ("j1", "j2"), ("k",), (1.5,), {}, (),
        None, (0.0, 0.0, -9.81), (CoordinateMap("joint", "", ("j1", "j2"), limits),), {}, (pair,), {},
    )  # fmt: skip


def test_a_multi_output_routine(tmp_path):
    desc = _two_output_package()
    (tmp_path / "casadi_demo").mkdir()
    for name, text in package_files(desc, "0.0.test", "f" * 16).items():
        (tmp_path / "casadi_demo" / name).write_text(text)
    pkg = import_staged(tmp_path, "casadi_demo")
    f = pkg.casadi_function("pair")
    assert f.name_out() == ["a", "q_out"] and f.size_out(0) == (2, 3) and f.size_out(1) == (2, 1)
    assert f.sparsity_out(0).nnz() == 5  # the entry never written is a structural zero
    _assert_agrees(f, pkg._k.pair_b, [np.random.default_rng(1).uniform(0.5, 2.0, (4, 2)), np.full((4, 1), 1.5)])
    assert casadi_routines(desc.routines) == list(desc.routines)
    assert casadi_writer.serialize(casadi_writer.routine_function(desc.routines[0])) == (
        (tmp_path / "casadi_demo" / "pair.casadi").read_text()
    )


def test_import_without_casadi(out):
    code = (
        "import sys\n"
        "sys.modules['casadi'] = None  # import casadi now fails\n"
        f"sys.path.insert(0, {str(out)!r})\n"
        "import numpy as np\n"
        "import seed000_finger as f\n"
        "assert f.M(np.zeros(f.NQ)).shape == (f.NQ, f.NQ)\n"
        "try:\n"
        "    f.casadi_function('M')\n"
        "except ImportError as e:\n"
        "    assert 'needs CasADi' in str(e), e\n"
        "else:\n"
        "    raise AssertionError('no ImportError')\n"
        "assert sys.modules['casadi'] is None and 'modelgen' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=out, check=True)


def _readme_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Into CasADi\n", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_mpc_example_runs(out):
    if not ca.has_nlpsol("ipopt"):
        pytest.skip("this CasADi has no IPOPT")
    arm = import_staged(out, "seed003_planar_arm")
    code = _readme_example()
    line = "from generated import seed003_planar_arm as arm\n"
    assert line in code
    scope = {"arm": arm}
    exec(compile(code.replace(line, ""), "README.md", "exec"), scope)
    sol, X, U, n, N, dt = (scope[k] for k in ("sol", "X", "U", "n", "N", "dt"))
    assert sol.stats()["success"]
    u = np.atleast_2d(sol.value(U))
    assert np.max(np.abs(u)) <= 45 + 1e-6
    # the NumPy model, integrated with the same RK4 and the optimal torques, ends at the goal
    x = np.zeros(2 * n)
    for k in range(N):

        def f(x, uk=u[:, k]):
            return np.concatenate([x[n:], arm.forward_dynamics(x[:n], x[n:], uk)])

        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(x, scope["goal"], atol=1e-6)
    np.testing.assert_allclose(x, sol.value(X[:, N]), atol=1e-9)


def test_kernel_names_casadi_refuses_get_a_valid_function_name():
    """Frames like ``iris__base_link`` (example-robot-data's drones) give kernels CasADi would refuse."""
    import casadi

    from modelgen.codegen.casadi_writer import function_name

    assert [function_name(k) for k in ("M", "fk_iris__base_link", "fk_x_", "jac")] == [
        "M",
        "fk_iris_base_link",
        "fk_x",
        "k_jac",
    ]
    x = casadi.SX.sym("x")
    for k in ("fk_iris__base_link", "fk_x_", "jac"):
        assert casadi.Function(function_name(k), [x], [2 * x]).name() == function_name(k)  # accepted
