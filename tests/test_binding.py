"""Single-state calls of the C backend: the CPython extension's fast path, the general path and
the NumPy package agree on every public function of two models (bit for bit between the C
paths, 1e-15 relative to NumPy); inputs the fast path does not take (lists, other dtypes,
shapes, non-contiguous views, subclasses) take the general path with the NumPy package's
results and errors; NaN propagates; the ctypes fallback ($MODELGEN_NO_EXTENSION, missing
headers, a foreign binary) gives the same results; a routine with two outputs and a scalar one."""

from __future__ import annotations

import importlib
import shutil
from pathlib import Path

import numpy as np
import pytest

from modelgen.build import build
from modelgen.codegen import c_runtime
from modelgen.codegen.package import package_files
from modelgen.derive import derive
from modelgen.packages import compile_package, import_staged
from modelgen.spec.load import load_spec
from tests.test_writers import _description

ROOT = Path(__file__).resolve().parents[1]

MODELS = ("seed003_planar_arm", "seed000_finger")
pytestmark = pytest.mark.skipif(c_runtime.find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The two models built and compiled (library and extension in each package folder)."""
    out = tmp_path_factory.mktemp("binding")
    res = build([ROOT / "specs" / f"{m}.yaml" for m in MODELS], out, verify=False, log=lambda m: None, compile_c=True)
    assert not res.failed, res.failed
    return out


def _import(folder, name, monkeypatch=None, disabled=False):
    """The package and its C backend, imported afresh (with the extension disabled if asked)."""
    if monkeypatch is not None:
        if disabled:
            monkeypatch.setenv(c_runtime.NO_EXTENSION_ENV, "1")
        else:
            monkeypatch.delenv(c_runtime.NO_EXTENSION_ENV, raising=False)
    pkg = import_staged(folder, name)
    return pkg, pkg.c_backend


def _calls(name, pkg, rng):
    """(function name, positional inputs, keywords) for every public routine of the model."""
    for r in derive(load_spec(ROOT / "specs" / f"{name}.yaml", f"specs/{name}.yaml")).routines:
        if r.api is None:
            continue
        ins = [rng.uniform(-np.pi, np.pi, a.size) for a in r.inputs if a.name != "p"]
        kw = {"p": pkg.P0 * rng.uniform(0.8, 1.2, pkg.NP)}
        if r.api.frame is not None:
            kw["frame"] = r.api.frame
        yield r.api.name, ins, kw


def _same(a, b, what):
    """Bit-for-bit equality (NaN where NaN), for arrays, scalars and tuples of them."""
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), what
        for x, y in zip(a, b):
            _same(x, y, what)
        return
    assert type(a) is type(b) and np.shape(a) == np.shape(b), (what, type(a), type(b))
    np.testing.assert_array_equal(a, b, err_msg=what, strict=True)


def _close(ours, ref, what, rtol=1e-15):
    if isinstance(ref, tuple):
        for x, y in zip(ours, ref):
            _close(x, y, what, rtol)
        return
    scale = max(float(np.max(np.abs(ref), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(np.asarray(ours) - ref), initial=0.0)) / scale
    assert err <= rtol, f"{what}: relative error {err:.1e} > {rtol:.0e}"


class _Spy:
    """Counts the calls of the C backend's general path (``_eval``)."""

    def __init__(self, c, monkeypatch):
        self.n, self.inner = 0, c._eval
        monkeypatch.setattr(c, "_eval", self)

    def __call__(self, *args):
        self.n += 1
        return self.inner(*args)


@pytest.mark.parametrize("name", MODELS)
def test_fast_general_and_numpy_agree_on_every_function(built, name, monkeypatch):
    pkg, c = _import(built, name, monkeypatch)
    assert c.LIBRARY.extension is not None, "the extension did not load"
    spy = _Spy(c, monkeypatch)
    rng = np.random.default_rng(0)
    count = 0
    for fn, ins, kw in _calls(name, pkg, rng):
        fast = getattr(c, fn)(*ins, **kw)
        assert spy.n == 0, f"{fn}: one float64 state did not take the fast path"
        general = getattr(c, fn)(*[x.tolist() for x in ins], **{**kw, "p": kw["p"].tolist()})
        assert spy.n == 1
        spy.n = 0
        _same(fast, general, f"{name}.{fn} fast vs general")
        _close(fast, getattr(pkg, fn)(*ins, **kw), f"{name}.{fn} C vs NumPy")
        count += 1
    assert count > 10


@pytest.mark.parametrize("name", MODELS)
def test_ctypes_fallback_gives_the_same_results(built, name, monkeypatch):
    """With $MODELGEN_NO_EXTENSION set, single-state calls go through ctypes, bit for bit the same."""
    _, c = _import(built, name, monkeypatch)
    pkg, fb = _import(built, name, monkeypatch, disabled=True)
    assert fb.LIBRARY.extension is None and c.LIBRARY.extension is not None
    spy = _Spy(fb, monkeypatch)
    for fn, ins, kw in _calls(name, pkg, np.random.default_rng(1)):
        spy.n = 0
        ours = getattr(fb, fn)(*ins, **kw)
        assert spy.n == 0, f"{fn}: the ctypes fast path was not taken"
        _same(ours, getattr(c, fn)(*ins, **kw), f"{name}.{fn} ctypes vs extension")
        Q = [np.stack([x, x[::-1]]) for x in ins]
        _same(getattr(fb, fn)(*Q, **kw), getattr(c, fn)(*Q, **kw), f"{name}.{fn} batch")


def _outcome(fn, *args, **kw):
    """The result or the (type, message) of the error of ``fn(*args, **kw)``."""
    try:
        return fn(*args, **kw)
    except Exception as exc:  # compared between backends
        return type(exc), str(exc)


@pytest.mark.parametrize("disabled", [False, True], ids=["extension", "ctypes"])
def test_other_inputs_take_the_general_path_with_numpy_results_and_errors(built, monkeypatch, disabled):
    pkg, c = _import(built, "seed000_finger", monkeypatch, disabled)
    spy = _Spy(c, monkeypatch)
    q = np.random.default_rng(2).uniform(-1, 1, 4)
    big = np.random.default_rng(3).uniform(-1, 1, 8)
    inputs = {
        "list": list(q),
        "tuple": tuple(q),
        "float32": q.astype(np.float32),
        "int": np.array([1, 0, -1, 2]),
        "big-endian": q.astype(">f8"),
        "non-contiguous": big[::2],
        "reversed": q[::-1],
        "2-d (1, 4)": q[None, :],
        "column (4, 1)": q[:, None],
        "matrix subclass": np.asmatrix(q),
        "read-only": np.frombuffer(q.tobytes()),
        "0-d": np.array(1.0),
        "scalar": 1.0,
        "wrong size": np.zeros(3),
        "wrong size list": [0.0] * 5,
        "complex": q.astype(complex),
        "strings": ["a", "b", "c", "d"],
        "object": np.array([1.0, None, 2.0, 3.0], dtype=object),
        "bool": np.array([True, False, True, False]),
        "None": None,
    }
    for what, x in inputs.items():
        for fn, args in (("M", (x,)), ("tau", (q, x, q)), ("kinetic_energy", (x, q)), ("jacobian", (x,))):
            spy.n = 0
            ours, ref = _outcome(getattr(c, fn), *args), _outcome(getattr(pkg, fn), *args)
            if isinstance(ref, tuple) and isinstance(ref[0], type):
                assert ours == ref, f"{fn}({what}): {ours} != NumPy's {ref}"
            else:
                _close(ours, ref, f"{fn}({what})", rtol=1e-13 if what == "float32" else 1e-15)
                assert np.shape(ours) == np.shape(ref) and type(ours) is type(ref), (fn, what)
            if what not in ("read-only",):
                assert spy.n == 1, f"{fn}({what}) did not take the general path"
    for bad_p in (list(pkg.P0), pkg.P0[:-1], pkg.P0.astype(np.float32)):
        spy.n = 0
        _outcome(c.M, q, bad_p)
        assert spy.n == 1
    assert _outcome(c.jacobian, q, frame="nope") == _outcome(pkg.jacobian, q, frame="nope")
    assert _outcome(c.jacobian, q, frame=["tip"]) == _outcome(pkg.jacobian, q, frame=["tip"])
    assert _outcome(c.M, q, pkg.P0, 3) == _outcome(pkg.M, q, pkg.P0, 3)  # too many arguments
    assert _outcome(c.M, q, r=3) == _outcome(pkg.M, q, r=3)


@pytest.mark.parametrize("disabled", [False, True], ids=["extension", "ctypes"])
def test_nan_and_inf_propagate_on_the_fast_path(built, monkeypatch, disabled):
    pkg, c = _import(built, "seed000_finger", monkeypatch, disabled)
    spy = _Spy(c, monkeypatch)
    bad = np.array([np.nan, 0.3, np.inf, -0.2])
    for fn, args in (("M", (bad,)), ("tau", (bad, bad, bad)), ("kinetic_energy", (bad, bad)), ("jacobian", (bad,))):
        ours = getattr(c, fn)(*args)
        with np.errstate(all="ignore"):
            ref = getattr(pkg, fn)(*args)
        assert np.isnan(ours).any()
        np.testing.assert_array_equal(np.isnan(ours), np.isnan(ref))
    p = pkg.P0.copy()
    p[0] = np.nan
    assert np.isnan(c.M(np.zeros(4), p)).any()
    assert spy.n == 0


def test_fast_path_returns_fresh_arrays_and_floats(built, monkeypatch):
    pkg, c = _import(built, "seed000_finger", monkeypatch)
    q = np.full(4, 0.3)
    a, b = c.M(q), c.M(q)
    assert a is not b and not np.shares_memory(a, b) and a.flags.writeable and a.flags.c_contiguous
    assert a.dtype == np.float64 and a.shape == (4, 4) and a.base is None
    e = c.kinetic_energy(q, q)
    assert type(e) is type(pkg.kinetic_energy(q, q)) is np.float64 and e == c.kinetic_energy(q.tolist(), q)
    np.testing.assert_array_equal(q, np.full(4, 0.3))  # inputs are never written


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """tests/test_writers.py's hand-made package (a routine with two outputs and a scalar one)."""
    folder = tmp_path_factory.mktemp("binding-demo")
    (folder / "writer_demo").mkdir()
    for name, text in package_files(_description(), "0.0.test", "f" * 16).items():
        (folder / "writer_demo" / name).write_text(text)
    ok, note = compile_package(folder / "writer_demo", "writer_demo")
    assert ok and "not compiled" not in note, note
    return folder


@pytest.mark.parametrize("disabled", [False, True], ids=["extension", "ctypes"])
def test_two_outputs_and_a_scalar_on_both_paths(demo, monkeypatch, disabled):
    pkg, c = _import(demo, "writer_demo", monkeypatch, disabled)
    assert (c.LIBRARY.extension is None) == disabled
    spy = _Spy(c, monkeypatch)
    q = np.array([0.4, -1.3])
    fast = c.pair(q)
    assert spy.n == 0 and isinstance(fast, tuple) and [x.shape for x in fast] == [(2, 2), (2,)]
    _same(fast, c.pair(q.tolist()), "pair fast vs general")
    _close(fast, pkg.pair(q), "pair C vs NumPy")
    e = c.energy(q)
    assert spy.n == 1 and type(e) is np.float64 and e == pkg.energy(q) == c.energy(list(q))
    Q = np.stack([q, 2 * q])
    _same(c.pair(Q), tuple(np.stack(x) for x in zip(c.pair(q), c.pair(2 * q))), "pair batch")


def test_extension_key_covers_the_python_abi_and_numpy(monkeypatch):
    key = c_runtime.extension_key()
    assert c_runtime.extension_name() == f"_mgcall.{key}.so"
    real = c_runtime.sysconfig.get_config_var
    monkeypatch.setattr(
        c_runtime.sysconfig, "get_config_var", lambda k: ".cpython-399-x.so" if k == "EXT_SUFFIX" else real(k)
    )
    other_python = c_runtime.extension_key()
    monkeypatch.undo()
    monkeypatch.setattr(c_runtime.np, "__version__", "0.0.1")
    other_numpy = c_runtime.extension_key()
    monkeypatch.undo()
    assert len({key, other_python, other_numpy}) == 3 and c_runtime.extension_key() == key


def test_no_headers_or_a_foreign_binary_fall_back_to_ctypes(built, tmp_path, monkeypatch):
    """No Python/NumPy headers: nothing is compiled, calls go through ctypes; a file under the
    extension's name that does not load (another interpreter's, damaged) is not used."""
    name = "seed003_planar_arm"
    copy = tmp_path / "copy"
    shutil.copytree(built / name, copy / name, ignore=shutil.ignore_patterns("_mgcall.*", "__pycache__"))
    monkeypatch.setenv("MODELGEN_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv(c_runtime.NO_EXTENSION_ENV, raising=False)
    pkg = import_staged(copy, name)
    support = importlib.import_module(pkg.__name__ + "._c_support")  # the package's own copy
    monkeypatch.setattr(support, "_ext_includes", lambda: None)
    c = pkg.c_backend  # imported on first use, after the patch
    assert c.LIBRARY.extension is None and not list((tmp_path / "cache").glob("_mgcall.*"))
    q = np.array([0.2, -0.7])
    _close(c.M(q), pkg.M(q), "M without headers", rtol=1e-15)
    (copy / name / c_runtime.extension_name()).write_bytes(b"\x7fELF not really")
    pkg, c = _import(copy, name, monkeypatch)
    assert c.LIBRARY.extension is None
    _close(c.M(q), pkg.M(q), "M with a foreign extension", rtol=1e-15)


def test_kernel_rejects_what_it_cannot_call(built, monkeypatch):
    _, c = _import(built, "seed003_planar_arm", monkeypatch)
    ext, lib = c.LIBRARY.extension, c.LIBRARY
    for args in (
        (lib, 0, (2,), ((2,),), False),  # no address
        (lib, 1, (2,) * c_runtime.MAX_ARGS, ((2,),), False),  # too many arguments
        (lib, 1, (2,), (), False),  # no output
        (lib, 1, (2,), ((2,), (2,)), True),  # a scalar with two outputs
        (lib, 1, (-1,), ((2,),), False),  # negative size
        (lib, 1, (2,), ((1,) * (c_runtime.MAX_DIMS + 1),), False),  # too many dimensions
        (lib, 1, (2,), ([2],), False),  # shape not a tuple
    ):
        with pytest.raises((ValueError, TypeError)):
            ext.kernel(*args)
    f = c._M_f
    assert f(np.zeros(2), c.P0, np.zeros(2)) is None and f(np.zeros(2)) is None  # wrong count: general path
    assert f(np.zeros(2), p=c.P0) is None  # keywords: general path
