"""numpydoc docstrings of the public runtime/ and experiments/ API: every public module-level
class and function (defined in that module) and every public method passes
``numpydoc.validate.validate`` without the errors below (missing docstring, summary, parameters,
returns)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

CODES = {"GL08", "SS01", "SS03", "PR01", "PR02", "PR07", "RT01"}
PACKAGES = ("runtime", "experiments")


def _modules():
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        yield pkg_name
        for info in pkgutil.walk_packages(pkg.__path__, pkg_name + "."):
            if not any(part.startswith("_") for part in info.name.split(".")):
                yield info.name


def _public_objects():
    out = []
    for mod_name in _modules():
        mod = importlib.import_module(mod_name)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod_name:
                continue
            if inspect.isfunction(obj):
                out.append(f"{mod_name}.{name}")
            elif inspect.isclass(obj):
                out.append(f"{mod_name}.{name}")
                for meth, val in vars(obj).items():
                    if meth.startswith("_"):
                        continue
                    if inspect.isfunction(val) or isinstance(val, (property, staticmethod, classmethod)):
                        out.append(f"{mod_name}.{name}.{meth}")
    return sorted(out)


OBJECTS = _public_objects()


def test_some_objects_found():
    assert len(OBJECTS) > 50


def _errors(path):
    res = numpydoc_validate.validate(path)
    return [f"{code}: {msg}" for code, msg in res["errors"] if code in CODES]


@pytest.mark.parametrize("path", OBJECTS)
def test_numpydoc(path):
    errors = _errors(path)
    assert not errors, f"{path}: " + "; ".join(errors)
