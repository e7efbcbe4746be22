"""Generated C: golden text for a 1-joint pendulum, strict compilation ($CC or cc/gcc/clang,
and clang when present) of every shipped spec and random chains, C == NumPy to 1e-12 on every
kernel, the C backend through the Pinocchio gate, AddressSanitizer/UBSan on 10,000 states,
NaN/inf propagation, deterministic text, the standalone example and first-use compilation."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import STRICT

from modelgen.build import build, default_specs
from modelgen.codegen import c_runtime
from modelgen.codegen.c_printer import print_function, signature
from modelgen.crosscheck.verify import failures, verify_package
from modelgen.derive import derive
from modelgen.ir_passes import hoist_input_trig
from modelgen.packages import import_staged
from modelgen.spec.load import load_spec
from tests.chains import chain_yaml

ROOT = Path(__file__).resolve().parents[1]
SPECS = default_specs(ROOT)
CC = c_runtime.find_compiler()  # a command list ($CC honoured), None without a compiler
CLANG = shutil.which("clang")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")

PENDULUM = """name: pendulum
parameters: {l: 0.5, m: 2.0}
gravity: [0, 0, -9.81]
joints:
  - name: q1
    type: revolute
    axis: [0, 1, 0]
    inertial: {mass: m, com: [l, 0, 0], inertia: {ixx: 0.01, iyy: 0.02, izz: 0.03}}
frames:
  - {name: tip, parent: q1_link, xyz: [l, 0, 0]}
"""

GOLDEN = """void pendulum_M(const double *q, const double *p, double *out)
{
    double w0, w1, w2;
    (void)q;  /* not read */
    w0 = 0.02;
    w1 = p[1];
    w2 = p[0];
    w2 = w2 * w2;
    w1 = w1 * w2;
    w0 = w0 + w1;
    out[0] = w0;
}

void pendulum_M_batch(size_t n, const double *q, size_t q_step, const double *p, size_t p_step, double *out)
{
    size_t i;
    for (i = 0; i < n; ++i) {  /* output size 1 */
        pendulum_M(q + i * q_step, p + i * p_step, out + i * 1);
    }
}

void pendulum_G(const double *q, const double *p, double *out)
{
    double w0, w1, w2, w3, w4, w5;
    w4 = q[0];
    w5 = cos(w4);
    w1 = (-9.81);
    w2 = p[1];
    w3 = p[0];
    w2 = w2 * w3;
    w1 = w1 * w2;
    w0 = w5 * w1;
    out[0] = w0;
}

void pendulum_G_batch(size_t n, const double *q, size_t q_step, const double *p, size_t p_step, double *out)
{
    size_t i;
    for (i = 0; i < n; ++i) {  /* output size 1 */
        pendulum_G(q + i * q_step, p + i * p_step, out + i * 1);
    }
}
"""


def _compile_strict(folder: Path, name: str, compiler: list[str]) -> None:
    """The package's library, compiled with the strict warning flags on top of its own."""
    target = folder / c_runtime.library_name(folder, name)
    c_runtime.compile_library(folder, name, target, compiler, c_runtime.CFLAGS + STRICT[2:])


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """Every shipped spec built once (no gate, no compile), then compiled with -Werror."""
    out = tmp_path_factory.mktemp("cgen") / "generated"
    res = build(SPECS, out, verify=False, log=lambda m: None)
    assert not res.failed, res.failed
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        list(pool.map(lambda name: _compile_strict(out / name, name, CC), res.built))
    return out, res.built


def _agree(ours, ref, what):
    scale = max(float(np.max(np.abs(ref), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(ours - ref), initial=0.0)) / scale
    assert err <= 1e-12, f"{what}: C vs NumPy relative error {err:.2e} > 1e-12"


def test_golden_pendulum_gravity_text():
    """Exact text of one tiny routine (STYLE: generated code tested as text and by compiling)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "pendulum.yaml"
        path.write_text(PENDULUM)
        model = derive(load_spec(path, "pendulum.yaml"))
    by_name = {r.name: r for r in model.routines}
    # M = iyy + m l² (q unused); G = dP/dq = -g m l cos q for a COM at (l, 0, 0) turning about y;
    # printed as the C writer prints them: after the trig-hoisting pass (cos q first, no dead stores)
    M, G = (hoist_input_trig(by_name[n]) for n in ("M", "G"))
    assert print_function("pendulum", M) + "\n" + print_function("pendulum", G) == GOLDEN
    assert signature("pendulum", by_name["G"]) == "void pendulum_G(const double *q, const double *p, double *out)"


def test_every_shipped_model_compiles_strict_and_matches_numpy(shipped):
    """Every routine of every shipped model, single state and a batch of 50, with perturbed p."""
    out, names = shipped
    rng = np.random.default_rng(1)
    for name in names:
        pkg = import_staged(out, name)
        lib, k = pkg.c_backend.LIBRARY, pkg._k
        check = importlib.import_module(pkg.__name__ + "._support").real_array
        for r in derive(load_spec(ROOT / "specs" / f"{name}.yaml", f"specs/{name}.yaml")).routines:
            n_out = len(r.outputs)
            single = lib.single(r.name, len(r.inputs) + n_out)
            batch = lib.batch(r.name, len(r.inputs), n_out)
            shapes, ins = tuple(o.shape for o in r.outputs), [(a.name, a.size) for a in r.inputs]
            p = pkg.P0 * rng.uniform(0.8, 1.2, pkg.NP)
            args = [rng.uniform(-np.pi, np.pi, n) if a != "p" else p for a, n in ins]
            res = [np.empty(shape) for shape in shapes]
            single(*args, *res)
            ref = getattr(k, f"{r.name}_s")(*[a.tolist() for a in args])
            for j, (ours, want) in enumerate(zip(res, ref if n_out > 1 else (ref,))):
                _agree(ours, want, f"{name}.{r.name}[{j}]")
            Q = [rng.uniform(-np.pi, np.pi, (50, n)) if a != "p" else p for a, n in ins]
            res_b = c_runtime.evaluate(single, batch, shapes, [(x, n, a) for x, (a, n) in zip(Q, ins)], check)
            ref_b = getattr(k, f"{r.name}_b")((50,), *Q)
            for j, (ours, want) in enumerate(zip(*((res_b, ref_b) if n_out > 1 else ((res_b,), (ref_b,))))):
                _agree(ours, want, f"{name}.{r.name}[{j}] batch")


def test_c_backend_passes_the_pinocchio_gate(shipped):
    out, names = shipped
    for name in names:
        pkg = import_staged(out, name)
        spec = load_spec(ROOT / "specs" / f"{name}.yaml", f"specs/{name}.yaml")
        errors = verify_package(pkg.c_backend, spec, n_states=4)
        assert errors and not failures(errors), (name, failures(errors))


def test_public_api_is_c_backed_with_numpy_shapes(shipped):
    out, _ = shipped
    f = import_staged(out, "seed000_finger")
    c = f.c_backend
    not_kernels = ("c_backend", "casadi_function")  # the CasADi export is the package's own, not a kernel
    public = [n for n in dir(f) if not n.startswith("_") and callable(getattr(f, n)) and n not in not_kernels]
    for n in public:
        assert getattr(c, n).__module__ == c.__name__, f"{n} is not C-backed"
    rng = np.random.default_rng(2)
    q, qd = rng.normal(size=4), rng.normal(size=4)
    np.testing.assert_allclose(c.M(list(q)), f.M(q), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.C(q, qd, p=list(f.P0)), f.C(q, qd), rtol=1e-12, atol=1e-15)
    Q = rng.normal(size=(3, 2, 4))
    assert c.M(Q).shape == (3, 2, 4, 4) and c.jacobian(Q, frame="tip").shape == (3, 2, 6, 4)
    np.testing.assert_allclose(c.tau(Q, qd, Q[:1]), f.tau(Q, qd, Q[:1]), rtol=1e-12, atol=1e-14)
    P = f.P0 * rng.uniform(0.9, 1.1, (3, 1, f.NP))
    np.testing.assert_allclose(c.G(Q, P), f.G(Q, P), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(c.M(q[::-1]), f.M(q[::-1]), rtol=1e-12, atol=1e-15)  # non-contiguous view
    assert c.M(np.zeros((0, 4))).shape == (0, 4, 4)
    with pytest.raises(ValueError, match="q: expected last dimension 4, got 3"):
        c.M(np.zeros(3))
    with pytest.raises(ValueError, match="unknown frame 'nope'"):
        c.fk(q, frame="nope")


def test_nan_and_inf_propagate(shipped):
    out, _ = shipped
    f = import_staged(out, "seed000_finger")
    bad = np.array([np.nan, 0.3, np.inf, -0.2])
    for fn, args in (("M", (bad,)), ("G", (bad,)), ("tau", (bad, bad, bad))):
        ours = getattr(f.c_backend, fn)(*args)
        with np.errstate(all="ignore"):
            ref = getattr(f, fn)(*args)
        assert np.isnan(ours).any()
        np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))


def _driver(prefix: str, routines, n_states: int) -> str:
    """C program calling every kernel, single and batch, on random, NaN and inf states; every
    buffer is malloc'ed to its exact size so AddressSanitizer sees any out-of-bounds access."""
    lines = [
        "#include <math.h>",
        "#include <stdio.h>",
        "#include <stdlib.h>",
        f'#include "{prefix}.h"',
        "",
        "static double rnd(unsigned long *s) { *s = *s * 6364136223846793005UL + 1442695040888963407UL;"
        " return ((double)(*s >> 11) / 9007199254740992.0 - 0.5) * 6.3; }",
        "static double *buf(size_t n, unsigned long *s, double bad) { size_t i; double *b = malloc(n * sizeof *b);"
        " for (i = 0; i < n; ++i) b[i] = (bad != 0.0 && i % 3 == 0) ? bad : rnd(s); return b; }",
        "",
        "int main(void)",
        "{",
        "    unsigned long s = 1;",
        "    double sum = 0.0;",
        "    int k;",
        "    double bads[3] = {0.0, NAN, INFINITY};",
        f"    size_t N = {n_states};",
        "    for (k = 0; k < 3; ++k) {",
    ]
    for r in routines:
        sizes = [a.size for a in r.inputs]
        ins = [f"i{j}" for j in range(len(sizes))]
        outs = [(f"o{j}", o.size) for j, o in enumerate(r.outputs)]
        lines.append("    {")
        lines += [f"        double *{v} = buf(N * {n}, &s, bads[k]);" for v, n in zip(ins, sizes)]
        lines += [f"        double *{o} = malloc(N * {n} * sizeof *{o});" for o, n in outs]
        o_args = ", ".join(o for o, _ in outs)
        lines.append(
            f"        {prefix}_{r.name}_batch(N, "
            + ", ".join(f"{v}, {n}" for v, n in zip(ins, sizes))
            + f", {o_args});"
        )
        lines.append(f"        {prefix}_{r.name}(" + ", ".join(ins) + f", {o_args});")
        lines += [f"        sum += {o}[N * {n} - 1];" for o, n in outs]
        lines += [f"        free({v});" for v in ins] + [f"        free({o});" for o, _ in outs] + ["    }"]
    lines += ["    }", '    printf("%d\\n", sum == sum || sum != sum);', "    return 0;", "}"]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", ["seed000_finger", "seed003_planar_arm"])
def test_sanitizers_report_nothing_on_10000_states(shipped, tmp_path, name):
    out, _ = shipped
    folder = out / name
    model = derive(load_spec(ROOT / "specs" / f"{name}.yaml", f"specs/{name}.yaml"))
    (tmp_path / "driver.c").write_text(_driver(name, model.routines, 10_000))
    exe = tmp_path / "driver"
    subprocess.run(
        [
            *CC,
            "-std=c99",
            "-O0",
            "-g",
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            f"-I{folder}",
            "-o",
            str(exe),
            str(tmp_path / "driver.c"),
            str(folder / f"{name}.c"),
            "-lm",
        ],
        check=True,
    )
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1")
    res = subprocess.run([str(exe)], capture_output=True, text=True, env=env)
    assert res.returncode == 0 and res.stdout.strip() == "1", res.stderr[-3000:]
    assert "runtime error" not in res.stderr and "ERROR" not in res.stderr, res.stderr[-3000:]


@pytest.mark.parametrize("seed", [3, 11, 29])
def test_random_chains_compile_strict_and_match_numpy(tmp_path, seed):
    spec = tmp_path / f"chain{seed}.yaml"
    spec.write_text(chain_yaml(seed, 2 + seed % 3, name=f"chain{seed}"))
    out = tmp_path / "gen"
    assert not build([spec], out, verify=False, log=lambda m: None).failed
    name = f"chain{seed}"
    for compiler in [CC] + ([[CLANG]] if CLANG else []):
        _compile_strict(out / name, name, compiler)
    pkg = import_staged(out, name)
    rng = np.random.default_rng(seed)
    Q, QD, QDD = (rng.uniform(-np.pi, np.pi, (20, pkg.NQ)) for _ in range(3))
    for fn, args in (
        ("M", (Q,)),
        ("C", (Q, QD)),
        ("G", (Q,)),
        ("tau", (Q, QD, QDD)),
        ("jacobian", (Q,)),
        ("fk", (Q,)),
        ("friction", (QD,)),
    ):
        _agree(getattr(pkg.c_backend, fn)(*args), getattr(pkg, fn)(*args), f"{name}.{fn}")


def test_every_example_compiles_strict(shipped):
    """example.c of every model (including panda, which has no parameters) is strict C99."""
    out, names = shipped
    for name in names:
        subprocess.run([*CC, *STRICT, "-fsyntax-only", f"-I{out / name}", str(out / name / "example.c")], check=True)


@pytest.mark.skipif(CLANG is None, reason="clang not installed")
def test_shipped_models_compile_strict_under_clang(shipped, tmp_path):
    out, names = shipped
    for name in names:
        subprocess.run(
            [CLANG, *STRICT, "-c", "-o", str(tmp_path / f"{name}.o"), str(out / name / f"{name}.c")], check=True
        )


def test_two_builds_give_identical_c(shipped, tmp_path):
    out, _ = shipped
    spec = ROOT / "specs" / "seed000_finger.yaml"
    build([spec], tmp_path, verify=False, log=lambda m: None)
    for f in ("seed000_finger.h", "seed000_finger.c", "example.c", "c_backend.py"):
        assert (tmp_path / "seed000_finger" / f).read_bytes() == (out / "seed000_finger" / f).read_bytes(), f
    assert (tmp_path / "seed000_finger" / "_c_support.py").read_bytes() == (
        out / "seed000_finger" / "_c_support.py"
    ).read_bytes()
    text = (out / "seed000_finger" / "seed000_finger.c").read_text()
    assert "DO NOT EDIT" in text.splitlines()[2] and load_spec(spec).sha256 in text.splitlines()[2]


def test_standalone_example_builds_with_plain_cc(shipped, tmp_path):
    out, _ = shipped
    name = "seed003_planar_arm"
    folder = out / name
    exe = tmp_path / "example"
    subprocess.run(
        [*CC, *STRICT, "-o", str(exe), str(folder / "example.c"), str(folder / f"{name}.c"), "-lm"], check=True
    )
    assert f"cc -std=c99 -O2 -o example example.c {name}.c -lm" in (folder / "example.c").read_text()
    res = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    printed = np.array([[float(x) for x in line.split()] for line in res.stdout.splitlines()[1:]])
    f = import_staged(out, name)
    np.testing.assert_allclose(printed, f.M(0.1 * np.arange(1, f.NQ + 1)), rtol=1e-15, atol=0)


def test_clean_clone_compiles_on_first_use_without_casadi_or_sympy(shipped, tmp_path):
    """No .so in the package (as after git clone), the package folder alone copied into another
    project: it imports as ``from models import X`` and as ``import X``, and its C backend compiles
    into the user cache from wherever the folder lies."""
    out, _ = shipped
    models = tmp_path / "project" / "models"  # a plain folder: no __init__.py, no support modules
    shutil.copytree(
        out / "seed003_planar_arm", models / "seed003_planar_arm", ignore=shutil.ignore_patterns("*.so", "__pycache__")
    )
    check = (
        "import sys; sys.modules['casadi'] = None; sys.modules['sympy'] = None; sys.modules['modelgen'] = None\n"
        "from pathlib import Path\nimport numpy as np\n"
        "{imp}\n"
        "lib, q = a.c_backend.LIBRARY, np.array([0.1, 0.2])\n"
        "print(lib.path.parent.name, float(abs(a.c_backend.M([0.1, 0.2]) - a.M([0.1, 0.2])).max()),"
        " float(abs(a.c_backend.M(q) - a.M(q)).max()), lib.extension and Path(lib.extension.__file__).parent.name)"
    )
    env = dict(os.environ, MODELGEN_CACHE=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path / "project"))
    for imp, path in (
        ("from models import seed003_planar_arm as a", tmp_path / "project"),
        ("import seed003_planar_arm as a", models),
    ):
        env["PYTHONPATH"] = str(path)
        res = subprocess.run(
            [sys.executable, "-c", check.format(imp=imp)], capture_output=True, text=True, env=env, cwd=tmp_path
        )
        assert res.returncode == 0, res.stderr
        assert res.stdout.split() == ["cache", "0.0", "0.0", "cache"]  # the extension compiled into the cache too
    assert len(list((tmp_path / "cache").glob("_seed003_planar_arm.*.so"))) == 1
    assert [p.name for p in (tmp_path / "cache").glob("_mgcall.*.so")] == [c_runtime.extension_name()]
    res = subprocess.run(
        [sys.executable, "-c", check.format(imp="import seed003_planar_arm as a")],
        capture_output=True,
        text=True,
        env=dict(env, MODELGEN_NO_EXTENSION="1", MODELGEN_CACHE=str(tmp_path / "cache2")),
        cwd=tmp_path,
    )
    assert res.returncode == 0 and res.stdout.split() == ["cache2", "0.0", "0.0", "None"], res.stderr
    assert not list((tmp_path / "cache2").glob("_mgcall.*"))  # disabled: not compiled
    env["CC"] = "no-such-compiler-xyz"
    env["MODELGEN_CACHE"] = str(tmp_path / "empty-cache")
    res = subprocess.run(
        [sys.executable, "-c", check.format(imp="import seed003_planar_arm as a")],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert res.returncode != 0 and "no C compiler found" in res.stderr and "NumPy functions" in res.stderr


def test_build_compiles_into_the_package_and_no_c_skips(tmp_path, capsys):
    from modelgen.cli import main

    spec = ROOT / "specs" / "seed003_planar_arm.yaml"
    res = build([spec], tmp_path / "a", verify=True, log=lambda m: None, compile_c=True)
    assert not res.failed, res.failed
    folder = tmp_path / "a" / "seed003_planar_arm"
    assert sorted(p.name for p in folder.glob("*.so")) == sorted(
        [c_runtime.library_name(folder, "seed003_planar_arm"), c_runtime.extension_name()]
    )
    import json

    man = json.loads((folder / "manifest.json").read_text())
    assert man["c"]["cflags"] == list(c_runtime.CFLAGS) and man["c"]["source"] == "seed003_planar_arm.c"
    pkg = import_staged(tmp_path / "a", "seed003_planar_arm")
    assert pkg.c_backend.LIBRARY.path.parent == folder  # the build's library, not a cache copy
    assert Path(pkg.c_backend.LIBRARY.extension.__file__).parent == folder  # and the build's extension
    moved = tmp_path / "elsewhere" / "seed003_planar_arm"  # the built package copied to another folder
    shutil.copytree(folder, moved, ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(
        os.environ, CC="no-such-compiler-xyz", MODELGEN_CACHE=str(tmp_path / "empty"), PYTHONPATH=str(moved.parent)
    )
    script = (
        "import numpy as np, seed003_planar_arm as a; from pathlib import Path; c = a.c_backend\n"
        "print(c.LIBRARY.path.parent.name, Path(c.LIBRARY.extension.__file__).parent.name,"
        " float(abs(c.M(np.array([0.1, 0.2])) - a.M([0.1, 0.2])).max()))"
    )
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert res.returncode == 0 and res.stdout.split() == ["seed003_planar_arm"] * 2 + ["0.0"], res.stderr
    assert main(["build", str(spec), "--out", str(tmp_path / "b"), "--no-c", "--no-verify"]) == 0
    folder_b = tmp_path / "b" / "seed003_planar_arm"
    assert (folder_b / "seed003_planar_arm.c").is_file() and not list(folder_b.glob("*.so"))
    assert (folder_b / "seed003_planar_arm.c").read_bytes() == (folder / "seed003_planar_arm.c").read_bytes()


def test_build_without_a_compiler_still_writes_the_package(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    logs = []
    res = build([ROOT / "specs" / "seed003_planar_arm.yaml"], tmp_path, verify=False, log=logs.append, compile_c=True)
    assert not res.failed and res.built == ["seed003_planar_arm"]
    assert not list((tmp_path / "seed003_planar_arm").glob("*.so"))
    assert any("not compiled" in m and "no C compiler found" in m for m in logs), logs
    pkg = import_staged(tmp_path, "seed003_planar_arm")
    assert pkg.M(np.zeros(2)).shape == (2, 2)
