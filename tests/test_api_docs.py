"""Every public function of every generated package and every controller documents itself:
generated functions document every argument and the result's shape (parsed by numpydoc) and take
p=P0; controllers state their law and name their output space (python-control's sweep of public
functions, in spirit)."""

from __future__ import annotations

import importlib
import inspect
import json
from pathlib import Path

import pytest
from numpydoc.docscrape import FunctionDoc

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted(p.name for p in (ROOT / "generated").iterdir() if (p / "manifest.json").is_file())


@pytest.mark.parametrize("name", MODELS)
def test_generated_functions_are_documented(name):
    pkg = importlib.import_module(f"generated.{name}")
    public = [
        f
        for n, f in vars(pkg).items()
        if inspect.isfunction(f) and not n.startswith("_") and n != "casadi_function"  # a loader, not a kernel
    ]
    assert len(public) >= 10
    for fn in public:
        doc = FunctionDoc(fn)  # numpydoc's parser (tests/test_docstrings.py runs its validator)
        returns = doc["Returns"]
        assert returns and all("ndarray, shape (" in r.type for r in returns), (fn.__name__, returns)
        documented = [p.name for p in doc["Parameters"]]
        params = inspect.signature(fn).parameters
        assert documented == list(params), (fn.__name__, documented)
        assert "p" in params and params["p"].default is pkg.P0, fn.__name__
    kernels = {k["name"] for k in json.loads((ROOT / "generated" / name / "manifest.json").read_text())["kernels"]}
    assert {"M", "C", "G", "tau", "forward_dynamics", "Yd", "jacobian_dot_tip"} <= kernels


def _controllers():
    out = []
    for path in sorted((ROOT / "runtime" / "controllers").glob("*.py")):
        mod = importlib.import_module(f"runtime.controllers.{path.stem}")
        for _name, cls in vars(mod).items():
            if (
                inspect.isclass(cls)
                and cls.__module__ == mod.__name__
                and hasattr(cls, "reset")
                and "ref" in inspect.signature(getattr(cls, "update", lambda: None)).parameters
            ):
                out.append(cls)  # a controller: update(t, y, ref) (observers have other signatures)
    return out


@pytest.mark.parametrize("cls", _controllers(), ids=lambda c: c.__name__)
def test_controllers_document_their_law_and_output(cls):
    doc = inspect.getdoc(cls) or ""
    assert len(doc) > 80, cls.__name__
    assert isinstance(getattr(cls, "output", None), str), f"{cls.__name__} must name its output space"
