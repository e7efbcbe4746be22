"""Public docstrings are numpydoc: numpydoc's own validator on every public function, class and
method of the toolchain, the runtime, the experiments and the generated packages.

Checked codes: GL08 (a docstring exists), SS01/SS03 (a one-line summary ending in a period),
PR01/PR02/PR07 (every parameter documented, none invented, each described) and RT01 (a Returns
section where the function returns). Public means: no leading underscore, defined in that module,
in a module whose own name has no leading underscore.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest
from numpydoc import validate as numpydoc_validate

ROOT = Path(__file__).resolve().parents[1]
CODES = {"GL08", "SS01", "SS03", "PR01", "PR02", "PR07", "RT01"}
PACKAGES = ("modelgen", "runtime", "experiments")
MODELS = sorted(p.name for p in (ROOT / "generated").iterdir() if (p / "manifest.json").is_file())
C_MODEL = "seed003_planar_arm"  # importing c_backend may compile the C on a clean clone: one small model


def _modules(root: str) -> list[str]:
    mod = importlib.import_module(root)
    out = [root]
    for info in pkgutil.walk_packages(mod.__path__, root + "."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            out.append(info.name)
    return out


def _public(modname: str) -> list[str]:
    mod = importlib.import_module(modname)
    out = []
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != modname:
            continue
        if inspect.isfunction(obj):
            out.append(f"{modname}.{name}")
        elif inspect.isclass(obj):
            out.append(f"{modname}.{name}")
            out += [
                f"{modname}.{name}.{m}" for m, f in vars(obj).items() if not m.startswith("_") and inspect.isfunction(f)
            ]
    return out


def _errors(modname: str) -> list[str]:
    return [
        f"{path}: {code} {msg}"
        for path in _public(modname)
        for code, msg in numpydoc_validate.validate(path)["errors"]
        if code in CODES
    ]


@pytest.mark.parametrize("modname", [m for root in PACKAGES for m in _modules(root)])
def test_toolchain_runtime_and_experiments_docstrings(modname):
    bad = _errors(modname)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("name", MODELS)
def test_generated_package_docstrings(name):
    mods = [f"generated.{name}"] + ([f"generated.{name}.c_backend"] if name == C_MODEL else [])
    public = [p for m in mods for p in _public(m)]
    assert len(public) >= 10, public
    bad = [e for m in mods for e in _errors(m)]
    assert not bad, "\n".join(bad)
