"""Shared fixtures and helpers: build a spec into a temporary generated folder and import it,
parameter vectors with named overrides, the strict C flags."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
STRICT = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror")  # strict C99, warnings are errors
_counter = itertools.count()


def params(pkg, **overrides: float) -> np.ndarray:
    """A float copy of ``pkg.P0`` with the named entries replaced, e.g. ``params(tf, g=0.0)``."""
    p = np.array(pkg.P0, dtype=float)
    names = list(pkg.PARAM_NAMES)
    for name, value in overrides.items():
        if name not in names:
            raise KeyError(f"{pkg.NAME}: no parameter {name!r} (has {', '.join(names)})")
        p[names.index(name)] = value
    return p


def build_and_import(spec_path: Path, out: Path, verify: bool = False):
    """Build one spec into ``out`` (no log) and import the generated package."""
    from modelgen.build import build
    from modelgen.packages import import_staged
    from modelgen.spec.load import load_spec

    res = build([spec_path], out, verify=verify, log=lambda m: None)
    assert not res.failed, res.failed
    name = load_spec(spec_path).name
    return import_staged(out, name)


@pytest.fixture
def build_spec(tmp_path):
    """``build_spec(yaml_text) -> module``: write, build (no gate) and import a spec."""

    def _build(text: str, verify: bool = False):
        k = next(_counter)
        spec = tmp_path / f"spec{k}.yaml"
        spec.write_text(text)
        return build_and_import(spec, tmp_path / f"gen{k}", verify=verify), spec

    return _build
