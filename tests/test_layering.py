"""Dependency direction (docs/developers.md): runtime/ imports only NumPy, SciPy, the standard
library and generated/; generated/ imports only NumPy, the standard library and itself. Nothing
imports modelgen, SymPy, CasADi or Pinocchio at run time."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STDLIB = set(sys.stdlib_module_names)


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


@pytest.mark.parametrize("folder, allowed", [
    ("runtime", {"numpy", "scipy", "generated", "runtime"}),
    ("generated", {"numpy", "generated"}),
])
def test_dependency_direction(folder, allowed):
    bad = {}
    for path in sorted((ROOT / folder).rglob("*.py")):
        extra = _imports(path) - allowed - STDLIB
        if extra:
            bad[path.relative_to(ROOT).as_posix()] = sorted(extra)
    assert not bad, f"forbidden imports: {bad}"
